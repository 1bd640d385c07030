#include "geometry/wrinkle_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "geometry/parallel.h"

namespace facewarp {

void wrinkle_features(const WrinkleDegrees& degrees, const TextureStrain& strain, double* features) {
  const double values[3] = {strain.ss, strain.tt, strain.st};
  const int powers[3] = {degrees.ss, degrees.tt, degrees.st};
  int j = 0;
  for (int c = 0; c < 3; ++c) {
    double power = 1.0;
    for (int d = 0; d < powers[c]; ++d) features[j++] = power *= values[c];
  }
}

WrinkleTrainingSet::WrinkleTrainingSet(int w, int h, int pose_count)
    : width(w),
      height(h),
      poses(pose_count),
      strain(texels() * static_cast<size_t>(pose_count) * 3, 0.0f),
      normal(texels() * static_cast<size_t>(pose_count) * 2, 0.0f),
      mask(texels(), 1) {}

void WrinkleTrainingSet::set(size_t texel, int pose, const TextureStrain& s, const glm::dvec2& n) {
  size_t i = texel * static_cast<size_t>(poses) + static_cast<size_t>(pose);
  strain[3 * i] = static_cast<float>(s.ss);
  strain[3 * i + 1] = static_cast<float>(s.tt);
  strain[3 * i + 2] = static_cast<float>(s.st);
  normal[2 * i] = static_cast<float>(n.x);
  normal[2 * i + 1] = static_cast<float>(n.y);
}

glm::dvec3 WrinkleModel::normal(size_t texel, const TextureStrain& strain) const {
  const int terms = degrees.terms();
  double features[max_wrinkle_terms];
  wrinkle_features(degrees, strain, features);
  glm::dvec2 xy(0.0);
  const float* c = &coefficients[texel * 2 * static_cast<size_t>(terms)];
  for (int j = 0; j < terms; ++j) {
    xy.x += c[j] * features[j];
    xy.y += c[terms + j] * features[j];
  }
  double length = std::hypot(xy.x, xy.y);
  if (length > 1.0) xy /= length;
  return {xy.x, xy.y, std::sqrt(std::max(0.0, 1.0 - xy.x * xy.x - xy.y * xy.y))};
}

namespace {

TextureStrain strain_at(const WrinkleTrainingSet& data, size_t texel, int pose) {
  const float* s = &data.strain[3 * (texel * static_cast<size_t>(data.poses) + static_cast<size_t>(pose))];
  return {s[0], s[1], s[2]};
}

glm::dvec2 normal_at(const WrinkleTrainingSet& data, size_t texel, int pose) {
  const float* n = &data.normal[2 * (texel * static_cast<size_t>(data.poses) + static_cast<size_t>(pose))];
  return {n[0], n[1]};
}

// Eq. 8 at one texel over `poses`, with the samples of the masked texels within `window` texels
// (a square) pooled in: (XᵀX + λ I) c_k = Xᵀ n_k for both components; writes 2·terms coefficients
// (zero where no pooled texel ever strains). Fixed-capacity matrices: no allocation per texel.
void fit_texel(const WrinkleTrainingSet& data, size_t texel, const std::vector<int>& poses,
               const WrinkleDegrees& degrees, double regularisation, int window, float* out) {
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_wrinkle_terms, max_wrinkle_terms>;
  using Rhs = Eigen::Matrix<double, Eigen::Dynamic, 2, 0, max_wrinkle_terms, 2>;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_wrinkle_terms, 1>;
  const int terms = degrees.terms();
  Matrix normal_matrix = Matrix::Zero(terms, terms);
  Rhs rhs = Rhs::Zero(terms, 2);
  Vector x(terms);
  const int tx = static_cast<int>(texel % static_cast<size_t>(data.width));
  const int ty = static_cast<int>(texel / static_cast<size_t>(data.width));
  for (int y = std::max(0, ty - window); y <= std::min(data.height - 1, ty + window); ++y)
    for (int xx = std::max(0, tx - window); xx <= std::min(data.width - 1, tx + window); ++xx) {
      size_t neighbour = static_cast<size_t>(y) * static_cast<size_t>(data.width) + static_cast<size_t>(xx);
      if (!data.mask[neighbour]) continue;
      for (int pose : poses) {
        wrinkle_features(degrees, strain_at(data, neighbour, pose), x.data());
        normal_matrix.selfadjointView<Eigen::Lower>().rankUpdate(x);
        glm::dvec2 n = normal_at(data, neighbour, pose);
        rhs.col(0) += n.x * x;
        rhs.col(1) += n.y * x;
      }
    }
  normal_matrix = normal_matrix.selfadjointView<Eigen::Lower>();
  double mean_diagonal = normal_matrix.trace() / terms;
  if (!(mean_diagonal > 1e-300)) {
    std::fill(out, out + 2 * terms, 0.0f);
    return;
  }
  normal_matrix.diagonal().array() += regularisation * mean_diagonal;
  Rhs c = normal_matrix.ldlt().solve(rhs);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < terms; ++j) out[k * terms + j] = static_cast<float>(c(j, k));
}

std::vector<int> all_poses(const WrinkleTrainingSet& data) {
  std::vector<int> poses(static_cast<size_t>(data.poses));
  std::iota(poses.begin(), poses.end(), 0);
  return poses;
}

}  // namespace

WrinkleModel fit_wrinkle_model(const WrinkleTrainingSet& data, const WrinkleFitOptions& options) {
  WrinkleModel model;
  model.width = data.width;
  model.height = data.height;
  model.degrees = options.degrees;
  const size_t terms = static_cast<size_t>(options.degrees.terms());
  model.coefficients.assign(data.texels() * 2 * terms, 0.0f);
  const std::vector<int> poses = options.poses.empty() ? all_poses(data) : options.poses;
  ParallelFor parallel(options.threads);
  parallel.run(data.texels(), [&](size_t begin, size_t end) {
    for (size_t texel = begin; texel < end; ++texel)
      if (data.mask[texel])
        fit_texel(data, texel, poses, options.degrees, options.regularisation, options.window,
                  &model.coefficients[texel * 2 * terms]);
  });
  return model;
}

namespace {

// Sums of squared residuals and of squared deviations from the texel's mean over `poses`.
void accumulate_ratio(const WrinkleModel& model, const WrinkleTrainingSet& data, size_t texel,
                      const std::vector<int>& poses, double& error, double& variance) {
  glm::dvec2 mean(0.0);
  for (int pose : poses) mean += normal_at(data, texel, pose);
  mean /= static_cast<double>(poses.size());
  for (int pose : poses) {
    glm::dvec2 n = normal_at(data, texel, pose);
    glm::dvec3 predicted = model.normal(texel, strain_at(data, texel, pose));
    error += (n.x - predicted.x) * (n.x - predicted.x) + (n.y - predicted.y) * (n.y - predicted.y);
    variance += (n.x - mean.x) * (n.x - mean.x) + (n.y - mean.y) * (n.y - mean.y);
  }
}

}  // namespace

double error_variance_ratio(const WrinkleModel& model, const WrinkleTrainingSet& data, const std::vector<int>& poses) {
  const std::vector<int> used = poses.empty() ? all_poses(data) : poses;
  double error = 0.0, variance = 0.0;
  for (size_t texel = 0; texel < data.texels(); ++texel)
    if (data.mask[texel]) accumulate_ratio(model, data, texel, used, error, variance);
  return variance > 0.0 ? error / variance : 0.0;
}

DegreeSelection select_wrinkle_degrees(const WrinkleTrainingSet& data, int max_degree, const WrinkleFitOptions& options,
                                       size_t texel_stride) {
  const std::vector<int> poses = options.poses.empty() ? all_poses(data) : options.poses;
  std::vector<size_t> sample;
  for (size_t texel = 0, masked = 0; texel < data.texels(); ++texel)
    if (data.mask[texel] && masked++ % std::max<size_t>(texel_stride, 1) == 0) sample.push_back(texel);
  DegreeSelection selection;
  for (int l = 1; l <= max_degree; ++l)
    for (int m = 1; m <= max_degree; ++m)
      for (int n = 1; n <= max_degree; ++n) selection.table.push_back({{l, m, n}, 0.0, 0.0});
  ParallelFor parallel(options.threads);
  parallel.run(selection.table.size(), [&](size_t begin, size_t end) {
    for (size_t entry = begin; entry < end; ++entry) {
      DegreeScore& score = selection.table[entry];
      const size_t terms = static_cast<size_t>(score.degrees.terms());
      WrinkleModel model;
      model.width = data.width;
      model.height = data.height;
      model.degrees = score.degrees;
      model.coefficients.assign(data.texels() * 2 * terms, 0.0f);
      double train_error = 0.0, train_variance = 0.0, validation_error = 0.0, validation_variance = 0.0;
      for (size_t texel : sample) {
        float* c = &model.coefficients[texel * 2 * terms];
        fit_texel(data, texel, poses, score.degrees, options.regularisation, options.window, c);
        accumulate_ratio(model, data, texel, poses, train_error, train_variance);
        // Leave one pose out: its residual under a fit to the others, against the variance of all.
        double unused = 0.0;
        accumulate_ratio(model, data, texel, poses, unused, validation_variance);
        for (size_t left_out = 0; left_out < poses.size(); ++left_out) {
          std::vector<int> rest;
          for (size_t p = 0; p < poses.size(); ++p)
            if (p != left_out) rest.push_back(poses[p]);
          fit_texel(data, texel, rest, score.degrees, options.regularisation, options.window, c);
          glm::dvec2 n = normal_at(data, texel, poses[left_out]);
          glm::dvec3 predicted = model.normal(texel, strain_at(data, texel, poses[left_out]));
          validation_error += (n.x - predicted.x) * (n.x - predicted.x) + (n.y - predicted.y) * (n.y - predicted.y);
        }
      }
      score.training_ratio = train_variance > 0.0 ? train_error / train_variance : 0.0;
      score.validation_ratio = validation_variance > 0.0 ? validation_error / validation_variance : 0.0;
    }
  });
  double best = selection.table.front().validation_ratio;
  for (const auto& score : selection.table) best = std::min(best, score.validation_ratio);
  int fewest = 1 << 30;
  for (const auto& score : selection.table)
    if (score.validation_ratio <= best * 1.01 + 1e-6 && score.degrees.terms() < fewest) {
      fewest = score.degrees.terms();
      selection.chosen = score.degrees;
    }
  return selection;
}

CoefficientTextures coefficient_textures(const WrinkleModel& model) {
  CoefficientTextures textures;
  textures.width = model.width;
  textures.height = model.height;
  const size_t terms = static_cast<size_t>(model.degrees.terms()), count = 2 * terms;
  const size_t texture_count = (count + 3) / 4, texels = static_cast<size_t>(model.width) * model.height;
  textures.scales.assign(4 * texture_count, 0.0f);
  for (size_t texel = 0; texel < texels; ++texel)
    for (size_t i = 0; i < count; ++i)
      textures.scales[i] = std::max(textures.scales[i], std::abs(model.coefficients[texel * count + i]));
  textures.rgba.assign(texture_count, std::vector<float>(4 * texels, 0.0f));
  textures.rgba8.assign(texture_count, std::vector<unsigned char>(4 * texels, 128));
  for (size_t texel = 0; texel < texels; ++texel)
    for (size_t i = 0; i < count; ++i) {
      float c = model.coefficients[texel * count + i];
      textures.rgba[i / 4][4 * texel + i % 4] = c;
      float scale = textures.scales[i];
      double unit = scale > 0.0f ? (static_cast<double>(c) / scale + 1.0) / 2.0 : 0.5;
      textures.rgba8[i / 4][4 * texel + i % 4] = static_cast<unsigned char>(std::lround(255.0 * unit));
    }
  return textures;
}

}  // namespace facewarp
