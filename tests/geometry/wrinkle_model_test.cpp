// The wrinkle model: normal maps made from known per-texel polynomials of strain are fitted back, the
// degree selection finds the degrees they were made with, and the coefficient textures decode. The
// guard: inside its training box a texel is its fit, at rest and beyond the fade it adds nothing,
// texels that never strained and texels whose fit predicts nothing are silenced, and the
// cross-validation asks for more ridge where the data is noise.
#include <random>

#include <gtest/gtest.h>

#include "geometry/wrinkle_model.h"

namespace facewarp {
namespace {

struct Synthetic {
  WrinkleTrainingSet data;
  std::vector<double> coefficients;  // as WrinkleModel::coefficients
};

// Random compressions in [−0.5, 0]³ per texel and pose; normals from random polynomials of `degrees`.
Synthetic make_synthetic(const WrinkleDegrees& degrees, int size, int poses, unsigned seed) {
  Synthetic s{WrinkleTrainingSet(size, size, poses), {}};
  const int terms = degrees.terms();
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> strain(-0.5, 0.0), coefficient(-0.6, 0.6);
  s.coefficients.resize(s.data.texels() * 2 * static_cast<size_t>(terms));
  for (double& c : s.coefficients) c = coefficient(random);
  std::vector<double> features(static_cast<size_t>(terms));
  for (size_t texel = 0; texel < s.data.texels(); ++texel)
    for (int pose = 0; pose < poses; ++pose) {
      // Rounded to float first, as the training set stores it.
      TextureStrain e{static_cast<float>(strain(random)), static_cast<float>(strain(random)),
                      static_cast<float>(strain(random))};
      wrinkle_features(degrees, e, features.data());
      glm::dvec2 n(0.0);
      for (int j = 0; j < terms; ++j) {
        n.x += s.coefficients[(texel * 2) * terms + j] * features[j];
        n.y += s.coefficients[(texel * 2 + 1) * terms + j] * features[j];
      }
      s.data.set(texel, pose, e, n);
    }
  return s;
}

TEST(WrinkleModel, RecoversKnownPolynomials) {
  for (WrinkleDegrees degrees : {WrinkleDegrees{1, 1, 1}, WrinkleDegrees{2, 2, 2}, WrinkleDegrees{3, 2, 1}}) {
    SCOPED_TRACE(testing::Message() << degrees.ss << degrees.tt << degrees.st);
    Synthetic s = make_synthetic(degrees, 16, 16, 3);
    WrinkleFitOptions options;
    options.degrees = degrees;
    options.regularisation = 0.0;
    WrinkleModel model = fit_wrinkle_model(s.data, options);
    double worst_coefficient = 0.0, worst_normal = 0.0;
    for (size_t i = 0; i < s.coefficients.size(); ++i)
      worst_coefficient = std::max(worst_coefficient, std::abs(model.coefficients[i] - s.coefficients[i]));
    for (size_t texel = 0; texel < s.data.texels(); ++texel)
      for (int pose = 0; pose < s.data.poses; ++pose) {
        size_t i = texel * static_cast<size_t>(s.data.poses) + static_cast<size_t>(pose);
        TextureStrain e{s.data.strain[3 * i], s.data.strain[3 * i + 1], s.data.strain[3 * i + 2]};
        glm::dvec3 n = model.normal(texel, e);
        worst_normal =
            std::max({worst_normal, std::abs(n.x - s.data.normal[2 * i]), std::abs(n.y - s.data.normal[2 * i + 1])});
      }
    EXPECT_LT(worst_normal, 1e-6);
    // The training set stores floats; a cubic term amplifies their rounding (≈ 6e-8) into its coefficient.
    EXPECT_LT(worst_coefficient, degrees.ss < 3 ? 1e-6 : 1e-5);
    EXPECT_LT(error_variance_ratio(model, s.data, {0, 1, 2, 3}), 1e-10);
  }
}

TEST(WrinkleModel, PoolingNeighboursOfOnePolynomialRecoversIt) {
  // Every texel with the coefficients of texel 0: a pooled fit sees more samples of the same law.
  Synthetic s = make_synthetic({2, 1, 1}, 8, 6, 17);
  const size_t count = 2 * 4;
  for (size_t texel = 0; texel < s.data.texels(); ++texel)
    for (int pose = 0; pose < s.data.poses; ++pose) {
      size_t i = texel * static_cast<size_t>(s.data.poses) + static_cast<size_t>(pose);
      TextureStrain e{s.data.strain[3 * i], s.data.strain[3 * i + 1], s.data.strain[3 * i + 2]};
      double features[4];
      wrinkle_features({2, 1, 1}, e, features);
      glm::dvec2 n(0.0);
      for (int j = 0; j < 4; ++j) {
        n.x += s.coefficients[j] * features[j];
        n.y += s.coefficients[4 + j] * features[j];
      }
      s.data.set(texel, pose, e, n);
    }
  WrinkleFitOptions options;
  options.degrees = {2, 1, 1};
  options.regularisation = 0.0;
  options.window = 1;
  WrinkleModel model = fit_wrinkle_model(s.data, options);
  for (size_t texel = 0; texel < s.data.texels(); ++texel)
    for (size_t i = 0; i < count; ++i) EXPECT_NEAR(model.coefficients[texel * count + i], s.coefficients[i], 1e-5);
}

TEST(WrinkleModel, RegularisationShrinksTowardsZero) {
  Synthetic s = make_synthetic({1, 1, 1}, 4, 8, 5);
  WrinkleFitOptions options;
  options.regularisation = 1e3;
  WrinkleModel model = fit_wrinkle_model(s.data, options);
  for (size_t i = 0; i < model.coefficients.size(); ++i)
    EXPECT_LT(std::abs(model.coefficients[i]), 0.01 * std::abs(s.coefficients[i]) + 1e-3);
}

TEST(WrinkleModel, DegreeSelectionFindsTheGeneratingDegrees) {
  Synthetic s = make_synthetic({2, 1, 1}, 6, 10, 11);
  WrinkleFitOptions options;
  options.regularisation = 0.0;
  DegreeSelection selection = select_wrinkle_degrees(s.data, 3, options);
  EXPECT_EQ(selection.table.size(), 27u);
  EXPECT_EQ(selection.chosen, (WrinkleDegrees{2, 1, 1}));
  for (const auto& score : selection.table)
    if (score.degrees.ss < 2) {
      EXPECT_GT(score.validation_ratio, 1e-3);
    }
}

TEST(WrinkleModel, CoefficientTexturesDecode) {
  Synthetic s = make_synthetic({2, 2, 1}, 8, 8, 13);  // 5 terms: 10 coefficients in 3 textures
  WrinkleFitOptions options;
  options.degrees = {2, 2, 1};
  options.regularisation = 0.0;
  WrinkleModel model = fit_wrinkle_model(s.data, options);
  CoefficientTextures textures = coefficient_textures(model);
  ASSERT_EQ(textures.rgba.size(), 3u);
  ASSERT_EQ(textures.scales.size(), 12u);
  EXPECT_EQ(textures.scales[10], 0.0f);
  for (size_t texel = 0; texel < s.data.texels(); ++texel)
    for (size_t i = 0; i < 10; ++i) {
      float c = model.coefficients[texel * 10 + i];
      EXPECT_EQ(textures.rgba[i / 4][4 * texel + i % 4], c);
      double decoded = textures.scales[i] * (2.0 * textures.rgba8[i / 4][4 * texel + i % 4] / 255.0 - 1.0);
      EXPECT_NEAR(decoded, c, textures.scales[i] / 255.0 + 1e-7);
    }
}

WrinkleFitOptions exact_fit(const WrinkleDegrees& degrees) {
  WrinkleFitOptions options;
  options.degrees = degrees;
  options.regularisation = 0.0;
  return options;
}

TEST(WrinkleModel, UnguardedFitHasNoBoxes) {
  Synthetic s = make_synthetic({1, 1, 1}, 8, 12, 21);
  WrinkleFitOptions options = exact_fit({1, 1, 1});
  options.fade = 0.0;
  WrinkleModel model = fit_wrinkle_model(s.data, options);
  EXPECT_TRUE(model.ranges.empty());
  // Far beyond the training strains the polynomial extrapolates, as the report's model does.
  TextureStrain far{-5.0, -5.0, -5.0};
  const double* c = &s.coefficients[0];
  EXPECT_NEAR(model.tilt(0, far).x, -5.0 * (c[0] + c[1] + c[2]), 1e-3);
}

TEST(WrinkleModel, GuardIsTheFitInsideItsBoxNothingAtRestAndFadesBeyond) {
  Synthetic s = make_synthetic({1, 1, 1}, 8, 12, 23);
  WrinkleFitOptions options = exact_fit({1, 1, 1});
  options.fade = 0.5;
  WrinkleModel model = fit_wrinkle_model(s.data, options);
  ASSERT_EQ(model.ranges.size(), s.data.texels() * 6);
  EXPECT_EQ(model.modelled_texels(), s.data.texels());
  for (size_t texel = 0; texel < s.data.texels(); ++texel) {
    const float* box = &model.ranges[texel * 6];
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(box[c], -0.2f);     // the strains reach well into [−0.5, 0]
      EXPECT_EQ(box[3 + c], 0.0f);  // the neutral is in every box
    }
    const double* truth = &s.coefficients[texel * 6];
    auto polynomial = [&](const TextureStrain& e, int k) {
      return truth[3 * k] * e.ss + truth[3 * k + 1] * e.tt + truth[3 * k + 2] * e.st;
    };
    // Inside: the fit (exact here, so the left-out calibration keeps it whole).
    TextureStrain inside{0.5 * box[0], 0.25 * box[1], 0.75 * box[2]};
    EXPECT_NEAR(model.tilt(texel, inside).x, polynomial(inside, 0), 1e-4);
    EXPECT_NEAR(model.tilt(texel, inside).y, polynomial(inside, 1), 1e-4);
    // At rest: nothing.
    EXPECT_EQ(model.normal(texel, {}), glm::dvec3(0, 0, 1));
    // Beyond the box in ε_ss by a quarter of the widest side: clamped, at half strength (fade 0.5).
    const double width = std::max({-box[0], -box[1], -box[2]});
    TextureStrain corner{box[0], box[1], box[2]}, beyond = corner;
    beyond.ss -= 0.25 * width;
    EXPECT_NEAR(model.tilt(texel, beyond).x, 0.5 * polynomial(corner, 0), 1e-4);
    // At half a width beyond, and further: nothing.
    beyond.ss = box[0] - 0.5 * width;
    EXPECT_EQ(model.tilt(texel, beyond), glm::dvec2(0.0));
    beyond.ss = -50.0;
    EXPECT_EQ(model.normal(texel, beyond), glm::dvec3(0, 0, 1));
  }
}

TEST(WrinkleModel, TexelsThatNeverStrainedGetNoModel) {
  Synthetic s = make_synthetic({1, 1, 1}, 8, 12, 25);
  // The first row barely strains (under 0.01) but its normals move: noise, not a model.
  std::mt19937 random(3);
  std::uniform_real_distribution<double> small(-0.004, 0.0), tilt(-0.3, 0.3);
  for (size_t texel = 0; texel < 8; ++texel)
    for (int pose = 0; pose < s.data.poses; ++pose)
      s.data.set(texel, pose, {small(random), small(random), small(random)}, {tilt(random), tilt(random)});
  WrinkleModel model = fit_wrinkle_model(s.data, exact_fit({1, 1, 1}));
  EXPECT_EQ(model.modelled_texels(), s.data.texels() - 8);
  for (size_t texel = 0; texel < 8; ++texel) {
    EXPECT_EQ(model.tilt(texel, {-0.003, -0.002, -0.001}), glm::dvec2(0.0));
    EXPECT_EQ(model.tilt(texel, {-0.3, -0.3, 0.2}), glm::dvec2(0.0));
  }
}

// Half the texels' normals are a polynomial of their strain, the other half noise that strain does not
// explain; both at the same size.
Synthetic half_noise(int poses, unsigned seed) {
  Synthetic s = make_synthetic({1, 1, 1}, 16, poses, seed);
  std::mt19937 random(seed + 1);
  std::uniform_real_distribution<double> tilt(-0.15, 0.15);
  for (size_t texel = 0; texel < s.data.texels() / 2; ++texel)
    for (int pose = 0; pose < poses; ++pose) {
      const float* e = &s.data.strain[3 * (texel * static_cast<size_t>(poses) + static_cast<size_t>(pose))];
      s.data.set(texel, pose, {e[0], e[1], e[2]}, {tilt(random), tilt(random)});
    }
  return s;
}

TEST(WrinkleModel, CalibrationSilencesTexelsWhoseFitPredictsNothing) {
  Synthetic s = half_noise(12, 27);
  WrinkleFitOptions options = exact_fit({1, 1, 1});
  options.calibration_window = 0;
  WrinkleModel calibrated = fit_wrinkle_model(s.data, options);
  options.calibrate = false;
  WrinkleModel plain = fit_wrinkle_model(s.data, options);
  const TextureStrain probe{-0.2, -0.1, -0.15};
  double noise_plain = 0.0, noise_calibrated = 0.0, signal_plain = 0.0, signal_calibrated = 0.0;
  const size_t half = s.data.texels() / 2;
  for (size_t texel = 0; texel < s.data.texels(); ++texel) {
    double a = glm::length(plain.tilt(texel, probe)), b = glm::length(calibrated.tilt(texel, probe));
    EXPECT_LE(b, a + 1e-9);  // calibration only shrinks
    (texel < half ? noise_plain : signal_plain) += a;
    (texel < half ? noise_calibrated : signal_calibrated) += b;
  }
  EXPECT_LT(noise_calibrated, 0.5 * noise_plain);
  EXPECT_GT(signal_calibrated, 0.99 * signal_plain);
}

TEST(WrinkleModel, CalibrationLetsNoLeftOutPoseGetMuchWorse) {
  // Every pose follows its texel's polynomial but one, whose normals are the opposite: the fit to the
  // others predicts it backwards.
  Synthetic s = make_synthetic({1, 1, 1}, 8, 12, 33);
  for (size_t texel = 0; texel < s.data.texels(); ++texel) {
    float* n = &s.data.normal[2 * (texel * static_cast<size_t>(s.data.poses) + 3)];
    n[0] = -n[0];
    n[1] = -n[1];
  }
  WrinkleFitOptions options = exact_fit({1, 1, 1});
  options.calibration_window = 1;
  options.calibration_tolerance = 1e6;  // no cap: the least-squares scale
  WrinkleModel loose = fit_wrinkle_model(s.data, options);
  options.calibration_tolerance = 0.01;
  WrinkleModel strict = fit_wrinkle_model(s.data, options);
  const TextureStrain probe{-0.2, -0.1, -0.15};
  double loose_tilt = 0.0, strict_tilt = 0.0;
  for (size_t texel = 0; texel < s.data.texels(); ++texel) {
    loose_tilt += glm::length(loose.tilt(texel, probe));
    strict_tilt += glm::length(strict.tilt(texel, probe));
  }
  // The cap: s ≤ √(1 + τ) − 1 ≈ τ / 2 for a pose predicted exactly backwards.
  EXPECT_GT(loose_tilt, 0.5 * strict_tilt + 1e-9);
  EXPECT_LT(strict_tilt, 0.02 * loose_tilt);
}

TEST(WrinkleModel, CrossValidationAsksForMoreRidgeWhereTheDataIsNoise) {
  const std::vector<double> weights = {0.0, 0.1, 1.0, 10.0, 100.0};
  const std::vector<int> windows = {0, 1};
  WrinkleFitOptions options = exact_fit({1, 1, 1});
  options.calibrate = false;
  Synthetic clean = make_synthetic({1, 1, 1}, 16, 12, 29);
  RegularisationSelection exact = select_regularisation(clean.data, weights, windows, options);
  ASSERT_EQ(exact.table.size(), weights.size() * windows.size());
  // Per-texel polynomials: the exact, per-texel fit predicts left-out poses, but for a pose that strains
  // beyond all the others, which the guard fades.
  EXPECT_EQ(exact.regularisation, 0.0);
  EXPECT_EQ(exact.window, 0);
  EXPECT_LT(exact.table.front().mean_ratio, 0.03);
  // Pure noise: the best is the strongest ridge (close to no change); weak ridge is worse than nothing.
  Synthetic noise = half_noise(12, 31);
  for (size_t texel = noise.data.texels() / 2; texel < noise.data.texels(); ++texel) noise.data.mask[texel] = 0;
  RegularisationSelection noisy = select_regularisation(noise.data, weights, windows, options);
  EXPECT_EQ(noisy.regularisation, 100.0);
  EXPECT_GT(noisy.table.front().mean_ratio, 1.0);
  EXPECT_GT(noisy.table.front().worst_ratio, noisy.table.front().mean_ratio);
}

}  // namespace
}  // namespace facewarp
