#include "geometry/wrinkle_model.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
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

namespace {

// The guarded tilt of one texel's polynomials (WrinkleModel::tilt); `box` null: unguarded.
glm::dvec2 guarded_tilt(const WrinkleDegrees& degrees, const float* coefficients, const float* box, double fade,
                        const TextureStrain& strain) {
  TextureStrain s = strain;
  double factor = 1.0;
  if (box) {
    double* values[3] = {&s.ss, &s.tt, &s.st};
    double width = 0.0, outside = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double low = box[c], high = box[3 + c];
      width = std::max(width, high - low);
      outside = std::max({outside, low - *values[c], *values[c] - high});
      *values[c] = std::clamp(*values[c], low, high);
    }
    if (!(width > 0.0)) return glm::dvec2(0.0);
    factor = std::clamp(1.0 - outside / (fade * width), 0.0, 1.0);
    if (factor == 0.0) return glm::dvec2(0.0);
  }
  const int terms = degrees.terms();
  double features[max_wrinkle_terms];
  wrinkle_features(degrees, s, features);
  glm::dvec2 xy(0.0);
  for (int j = 0; j < terms; ++j) {
    xy.x += coefficients[j] * features[j];
    xy.y += coefficients[terms + j] * features[j];
  }
  return factor * xy;
}

glm::dvec2 into_unit_disc(glm::dvec2 xy) {
  double length = std::hypot(xy.x, xy.y);
  return length > 1.0 ? xy / length : xy;
}

}  // namespace

glm::dvec2 WrinkleModel::tilt(size_t texel, const TextureStrain& strain) const {
  const size_t terms = static_cast<size_t>(degrees.terms());
  return guarded_tilt(degrees, &coefficients[texel * 2 * terms], ranges.empty() ? nullptr : &ranges[texel * 6], fade,
                      strain);
}

glm::dvec3 WrinkleModel::normal(size_t texel, const TextureStrain& strain) const {
  glm::dvec2 xy = into_unit_disc(tilt(texel, strain));
  return {xy.x, xy.y, std::sqrt(std::max(0.0, 1.0 - xy.x * xy.x - xy.y * xy.y))};
}

size_t WrinkleModel::modelled_texels() const {
  const size_t texels = static_cast<size_t>(width) * static_cast<size_t>(height), count = 2 * degrees.terms();
  size_t modelled = 0;
  for (size_t texel = 0; texel < texels; ++texel) {
    if (!ranges.empty()) {
      const float* box = &ranges[texel * 6];
      modelled += box[3] > box[0] || box[4] > box[1] || box[5] > box[2];
    } else {
      const float* c = &coefficients[texel * count];
      modelled += std::any_of(c, c + count, [](float x) { return x != 0.0f; });
    }
  }
  return modelled;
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

using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_wrinkle_terms, max_wrinkle_terms>;
using Rhs = Eigen::Matrix<double, Eigen::Dynamic, 2, 0, max_wrinkle_terms, 2>;
using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_wrinkle_terms, 1>;

// Calls visit(neighbour) for every masked texel within `window` texels of `texel` (a square), the
// texel itself included when masked: the samples a texel's fit pools.
template <typename Visit>
void for_each_pooled_texel(const WrinkleTrainingSet& data, size_t texel, int window, Visit&& visit) {
  const int tx = static_cast<int>(texel % static_cast<size_t>(data.width));
  const int ty = static_cast<int>(texel / static_cast<size_t>(data.width));
  for (int y = std::max(0, ty - window); y <= std::min(data.height - 1, ty + window); ++y)
    for (int x = std::max(0, tx - window); x <= std::min(data.width - 1, tx + window); ++x) {
      const size_t neighbour = static_cast<size_t>(y) * static_cast<size_t>(data.width) + static_cast<size_t>(x);
      if (data.mask[neighbour]) visit(neighbour);
    }
}

// One texel's normal equations, pose by pose, with the samples of the masked texels within `window`
// texels (a square) pooled in, so that leaving a pose out is a subtraction: pose q's share is
// matrices[q], rhs[q] (poses in the order given); their sums are `matrix`, `rhs_sum`.
struct PooledEquations {
  std::vector<Matrix> matrices;
  std::vector<Rhs> rhs;
  Matrix matrix;
  Rhs rhs_sum;
};

void pool_equations(const WrinkleTrainingSet& data, size_t texel, const std::vector<int>& poses,
                    const WrinkleDegrees& degrees, int window, PooledEquations& equations) {
  const int terms = degrees.terms();
  const size_t count = poses.size();
  equations.matrices.resize(count);
  equations.rhs.resize(count);
  for (size_t q = 0; q < count; ++q) {
    equations.matrices[q] = Matrix::Zero(terms, terms);
    equations.rhs[q] = Rhs::Zero(terms, 2);
  }
  Vector x(terms);
  for_each_pooled_texel(data, texel, window, [&](size_t neighbour) {
    for (size_t q = 0; q < count; ++q) {
      wrinkle_features(degrees, strain_at(data, neighbour, poses[q]), x.data());
      equations.matrices[q].noalias() += x * x.transpose();
      glm::dvec2 n = normal_at(data, neighbour, poses[q]);
      equations.rhs[q].col(0) += n.x * x;
      equations.rhs[q].col(1) += n.y * x;
    }
  });
  equations.matrix = Matrix::Zero(terms, terms);
  equations.rhs_sum = Rhs::Zero(terms, 2);
  for (size_t q = 0; q < count; ++q) {
    equations.matrix += equations.matrices[q];
    equations.rhs_sum += equations.rhs[q];
  }
}

// (A + λ·d̄·I) c = b, d̄ the mean diagonal of A; c as 2·terms coefficients (k·terms + j). False (and
// zeros) where A is zero: no pooled texel ever strained.
bool solve_equations(const Matrix& a, const Rhs& b, double regularisation, float* out) {
  const int terms = static_cast<int>(a.rows());
  const double mean_diagonal = a.trace() / terms;
  if (!(mean_diagonal > 1e-300)) {
    std::fill(out, out + 2 * terms, 0.0f);
    return false;
  }
  Matrix regularised = a;
  regularised.diagonal().array() += regularisation * mean_diagonal;
  Rhs c = regularised.ldlt().solve(b);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < terms; ++j) out[k * terms + j] = static_cast<float>(c(j, k));
  return true;
}

// Eq. 8 at one texel over `poses`, with the samples of the masked texels within `window` texels
// (a square) pooled in: (XᵀX + λ I) c_k = Xᵀ n_k for both components; writes 2·terms coefficients
// (zero where no pooled texel ever strains). Fixed-capacity matrices: no allocation per texel.
void fit_texel(const WrinkleTrainingSet& data, size_t texel, const std::vector<int>& poses,
               const WrinkleDegrees& degrees, double regularisation, int window, float* out) {
  const int terms = degrees.terms();
  Matrix normal_matrix = Matrix::Zero(terms, terms);
  Rhs rhs = Rhs::Zero(terms, 2);
  Vector x(terms);
  for_each_pooled_texel(data, texel, window, [&](size_t neighbour) {
    for (int pose : poses) {
      wrinkle_features(degrees, strain_at(data, neighbour, pose), x.data());
      normal_matrix.selfadjointView<Eigen::Lower>().rankUpdate(x);
      glm::dvec2 n = normal_at(data, neighbour, pose);
      rhs.col(0) += n.x * x;
      rhs.col(1) += n.y * x;
    }
  });
  normal_matrix = normal_matrix.selfadjointView<Eigen::Lower>();
  solve_equations(normal_matrix, rhs, regularisation, out);
}

std::vector<int> all_poses(const WrinkleTrainingSet& data) {
  std::vector<int> poses(static_cast<size_t>(data.poses));
  std::iota(poses.begin(), poses.end(), 0);
  return poses;
}

// The texel's box of strains over `poses` and the neutral (strain 0, where the warp is exact and the
// model must add nothing), leaving out pose `skip` (or none: -1): lowest at box[c], highest at
// box[3 + c]. Returns the widest side.
double strain_box(const WrinkleTrainingSet& data, size_t texel, const std::vector<int>& poses, int skip, float* box) {
  std::fill(box, box + 6, 0.0f);
  for (int pose : poses) {
    if (pose == skip) continue;
    TextureStrain s = strain_at(data, texel, pose);
    const double values[3] = {s.ss, s.tt, s.st};
    for (int c = 0; c < 3; ++c) {
      box[c] = std::min(box[c], static_cast<float>(values[c]));
      box[3 + c] = std::max(box[3 + c], static_cast<float>(values[c]));
    }
  }
  return std::max({box[3] - box[0], box[4] - box[1], box[5] - box[2]});
}

}  // namespace

WrinkleModel fit_wrinkle_model(const WrinkleTrainingSet& data, const WrinkleFitOptions& options) {
  WrinkleModel model;
  model.width = data.width;
  model.height = data.height;
  model.degrees = options.degrees;
  const bool guarded = options.fade > 0.0;
  model.fade = guarded ? static_cast<float>(options.fade) : 1.0f;
  const size_t terms = static_cast<size_t>(options.degrees.terms());
  model.coefficients.assign(data.texels() * 2 * terms, 0.0f);
  if (guarded) model.ranges.assign(data.texels() * 6, 0.0f);
  const std::vector<int> poses = options.poses.empty() ? all_poses(data) : options.poses;
  // For the calibration, per masked texel and pose: n·p, |p|² and |n|² of the pose's normal n and its
  // left-out prediction p.
  const bool calibrate = guarded && options.calibrate;
  const size_t pose_count = poses.size();
  std::vector<int64_t> slot(calibrate ? data.texels() : 0, -1);
  size_t slots = 0;
  for (size_t texel = 0; texel < slot.size(); ++texel)
    if (data.mask[texel]) slot[texel] = static_cast<int64_t>(slots++);
  std::vector<float> left_out_sums(slots * pose_count * 3, 0.0f);
  ParallelFor parallel(options.threads);
  parallel.run(data.texels(), [&](size_t begin, size_t end) {
    PooledEquations equations;
    std::vector<float> left_out(2 * terms);
    for (size_t texel = begin; texel < end; ++texel) {
      if (!data.mask[texel]) continue;
      float* coefficients = &model.coefficients[texel * 2 * terms];
      if (!guarded) {
        fit_texel(data, texel, poses, options.degrees, options.regularisation, options.window, coefficients);
        continue;
      }
      float* box = &model.ranges[texel * 6];
      if (strain_box(data, texel, poses, -1, box) < options.min_strain_range) {
        std::fill(box, box + 6, 0.0f);  // no model
        continue;
      }
      pool_equations(data, texel, poses, options.degrees, options.window, equations);
      solve_equations(equations.matrix, equations.rhs_sum, options.regularisation, coefficients);
      if (!calibrate) continue;
      float* sums = &left_out_sums[static_cast<size_t>(slot[texel]) * pose_count * 3];
      for (size_t q = 0; q < pose_count; ++q) {
        const glm::dvec2 n = normal_at(data, texel, poses[q]);
        sums[3 * q + 2] = static_cast<float>(glm::dot(n, n));
        float rest_box[6];
        if (strain_box(data, texel, poses, poses[q], rest_box) < options.min_strain_range) continue;
        if (!solve_equations(equations.matrix - equations.matrices[q], equations.rhs_sum - equations.rhs[q],
                             options.regularisation, left_out.data()))
          continue;
        const glm::dvec2 p = into_unit_disc(
            guarded_tilt(options.degrees, left_out.data(), rest_box, options.fade, strain_at(data, texel, poses[q])));
        sums[3 * q] = static_cast<float>(glm::dot(n, p));
        sums[3 * q + 1] = static_cast<float>(glm::dot(p, p));
      }
    }
  });
  if (calibrate) {
    // Each texel's tilt scaled, from its neighbourhood's left-out predictions (the sums pooled over the
    // calibration window), by the least-squares scale Σ n·p / Σ |p|², capped so that no pose left out
    // gets worse there by more than the tolerance: |n − s p|² ≤ (1 + τ)|n|² for each pose.
    const int r = options.calibration_window;
    const double tolerance = options.calibration_tolerance;
    std::vector<float> scale(data.texels(), 0.0f);
    parallel.run(data.texels(), [&](size_t begin, size_t end) {
      std::vector<double> pooled(pose_count * 3);
      for (size_t texel = begin; texel < end; ++texel) {
        if (!data.mask[texel]) continue;
        std::fill(pooled.begin(), pooled.end(), 0.0);
        for_each_pooled_texel(data, texel, r, [&](size_t neighbour) {
          const float* sums = &left_out_sums[static_cast<size_t>(slot[neighbour]) * pose_count * 3];
          for (size_t k = 0; k < pooled.size(); ++k) pooled[k] += sums[k];
        });
        double agreement = 0.0, energy = 0.0, cap = 1.0;
        for (size_t q = 0; q < pose_count; ++q) {
          const double a = pooled[3 * q], e = pooled[3 * q + 1], b = pooled[3 * q + 2];
          agreement += a;
          energy += e;
          if (e > 0.0) cap = std::min(cap, (a + std::sqrt(std::max(0.0, a * a + tolerance * b * e))) / e);
        }
        scale[texel] =
            energy > 0.0 ? static_cast<float>(std::clamp(std::min(agreement / energy, cap), 0.0, 1.0)) : 0.0f;
      }
    });
    for (size_t texel = 0; texel < data.texels(); ++texel)
      for (size_t i = 0; i < 2 * terms; ++i) model.coefficients[texel * 2 * terms + i] *= scale[texel];
  }
  return model;
}

RegularisationSelection select_regularisation(const WrinkleTrainingSet& data, const std::vector<double>& weights,
                                              const std::vector<int>& windows, const WrinkleFitOptions& options,
                                              size_t texel_stride, const std::vector<std::string>& pose_names) {
  const std::vector<int> poses = options.poses.empty() ? all_poses(data) : options.poses;
  const size_t pose_count = poses.size(), combinations = weights.size() * windows.size();
  const WrinkleDegrees& degrees = options.degrees;
  const int terms = degrees.terms();
  const bool guarded = options.fade > 0.0;
  std::vector<size_t> sample;
  for (size_t texel = 0, masked = 0; texel < data.texels(); ++texel)
    if (data.mask[texel] && masked++ % std::max<size_t>(texel_stride, 1) == 0) sample.push_back(texel);
  // Per combination and pose the squared error of the left-out prediction; per pose that of no change.
  std::vector<double> error(combinations * pose_count, 0.0), baseline(pose_count, 0.0);
  std::mutex merge;
  ParallelFor parallel(options.threads);
  parallel.run(sample.size(), [&](size_t begin, size_t end) {
    std::vector<double> local_error(error.size(), 0.0), local_baseline(pose_count, 0.0);
    PooledEquations equations;
    std::vector<float> coefficients(2 * static_cast<size_t>(terms));
    for (size_t i = begin; i < end; ++i) {
      const size_t texel = sample[i];
      for (size_t q = 0; q < pose_count; ++q) {
        glm::dvec2 n = normal_at(data, texel, poses[q]);
        local_baseline[q] += n.x * n.x + n.y * n.y;
      }
      for (size_t w = 0; w < windows.size(); ++w) {
        pool_equations(data, texel, poses, degrees, windows[w], equations);
        for (size_t q = 0; q < pose_count; ++q) {
          const glm::dvec2 n = normal_at(data, texel, poses[q]);
          float box[6];
          const bool modelled = !guarded || strain_box(data, texel, poses, poses[q], box) >= options.min_strain_range;
          const Matrix rest = equations.matrix - equations.matrices[q];
          const Rhs rest_rhs = equations.rhs_sum - equations.rhs[q];
          for (size_t l = 0; l < weights.size(); ++l) {
            glm::dvec2 predicted(0.0);
            if (modelled && solve_equations(rest, rest_rhs, weights[l], coefficients.data()))
              predicted = into_unit_disc(guarded_tilt(degrees, coefficients.data(), guarded ? box : nullptr,
                                                      options.fade, strain_at(data, texel, poses[q])));
            const glm::dvec2 miss = n - predicted;
            local_error[(l * windows.size() + w) * pose_count + q] += miss.x * miss.x + miss.y * miss.y;
          }
        }
      }
    }
    std::lock_guard lock(merge);
    for (size_t k = 0; k < error.size(); ++k) error[k] += local_error[k];
    for (size_t q = 0; q < pose_count; ++q) baseline[q] += local_baseline[q];
  });
  RegularisationSelection selection;
  double best = std::numeric_limits<double>::infinity();
  for (size_t l = 0; l < weights.size(); ++l)
    for (size_t w = 0; w < windows.size(); ++w) {
      RegularisationScore score;
      score.regularisation = weights[l];
      score.window = windows[w];
      size_t counted = 0;
      for (size_t q = 0; q < pose_count; ++q) {
        if (!(baseline[q] > 0.0)) continue;
        const double ratio = error[(l * windows.size() + w) * pose_count + q] / baseline[q];
        score.mean_ratio += ratio;
        score.loss += ratio + std::max(0.0, ratio - 1.0);
        ++counted;
        if (ratio > score.worst_ratio) {
          score.worst_ratio = ratio;
          const size_t index = static_cast<size_t>(poses[q]);
          score.worst_pose = index < pose_names.size() ? pose_names[index] : std::to_string(index);
        }
      }
      if (counted > 0) {
        score.mean_ratio /= static_cast<double>(counted);
        score.loss /= static_cast<double>(counted);
      }
      if (score.loss < best) {
        best = score.loss;
        selection.regularisation = score.regularisation;
        selection.window = score.window;
      }
      selection.table.push_back(score);
    }
  return selection;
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
  if (!model.ranges.empty()) {
    textures.ranges.assign(2, std::vector<float>(4 * texels, 0.0f));
    for (size_t texel = 0; texel < texels; ++texel)
      for (int side = 0; side < 2; ++side)
        for (int c = 0; c < 3; ++c) textures.ranges[side][4 * texel + c] = model.ranges[texel * 6 + 3 * side + c];
  }
  return textures;
}

}  // namespace facewarp
