// The wrinkle model: normal maps made from known per-texel polynomials of strain are fitted back, the
// degree selection finds the degrees they were made with, and the coefficient textures decode.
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

}  // namespace
}  // namespace facewarp
