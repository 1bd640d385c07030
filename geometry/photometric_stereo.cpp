#include "geometry/photometric_stereo.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "geometry/parallel.h"

namespace facewarp {

namespace {

// Solves Σ l lᵀ b = Σ l g over the used samples; false when fewer than three or degenerate.
bool solve_pixel(const std::vector<glm::dvec3>& lights, const std::vector<double>& gray,
                 const std::vector<unsigned char>& use, glm::dvec3& b) {
  glm::dmat3 m(0.0);
  glm::dvec3 rhs(0.0);
  int used = 0;
  for (size_t k = 0; k < lights.size(); ++k) {
    if (!use[k]) continue;
    m += glm::outerProduct(lights[k], lights[k]);
    rhs += gray[k] * lights[k];
    ++used;
  }
  if (used < 3) return false;
  double det = glm::determinant(m);
  if (!(std::abs(det) > 1e-9)) return false;
  b = glm::inverse(m) * rhs;
  return glm::length(b) > 0.0;
}

}  // namespace

Expected<PhotometricResult> photometric_stereo(const PhotometricInput& input, const PhotometricOptions& options) {
  const size_t count = input.images.size();
  if (count < 3) return Error{fmt::format("photometric stereo needs at least 3 images, got {}", count)};
  if (input.light_directions.size() != count)
    return Error{fmt::format("{} images but {} light directions", count, input.light_directions.size())};
  if (!input.light_intensities.empty() && input.light_intensities.size() != count)
    return Error{fmt::format("{} images but {} light intensities", count, input.light_intensities.size())};
  const int width = input.images[0].width, height = input.images[0].height;
  const size_t pixels = static_cast<size_t>(width) * static_cast<size_t>(height);
  for (size_t k = 0; k < count; ++k)
    if (input.images[k].width != width || input.images[k].height != height || input.images[k].pixels.size() != pixels)
      return Error{fmt::format("image {} is {}×{}, image 1 is {}×{}", k + 1, input.images[k].width,
                               input.images[k].height, width, height)};
  if (!input.mask.empty() && input.mask.size() != pixels)
    return Error{fmt::format("the mask has {} pixels, the images {}", input.mask.size(), pixels)};
  std::vector<glm::dvec3> lights(count), intensities(count, glm::dvec3(1.0));
  for (size_t k = 0; k < count; ++k) {
    if (glm::length(input.light_directions[k]) == 0.0) return Error{fmt::format("light {} has no direction", k + 1)};
    lights[k] = glm::normalize(input.light_directions[k]);
    if (!input.light_intensities.empty()) {
      intensities[k] = input.light_intensities[k];
      if (!(std::min({intensities[k].x, intensities[k].y, intensities[k].z}) > 0.0))
        return Error{fmt::format("light {} has a non-positive intensity", k + 1)};
    }
  }

  PhotometricResult result;
  result.width = width;
  result.height = height;
  result.normals.assign(pixels, glm::vec3(0.0f));
  result.albedo.assign(pixels, glm::vec3(0.0f));
  result.solved.assign(pixels, 0);
  result.samples_used.assign(pixels, 0);
  ParallelFor parallel(options.threads);
  parallel.run(static_cast<size_t>(height), [&](size_t begin, size_t end) {
    std::vector<double> gray(count);
    std::vector<glm::dvec3> radiance(count);
    std::vector<unsigned char> use(count);
    for (size_t row = begin; row < end; ++row)
      for (size_t i = row * static_cast<size_t>(width); i < (row + 1) * static_cast<size_t>(width); ++i) {
        if (!input.mask.empty() && !input.mask[i]) continue;
        double brightest = 0.0;
        for (size_t k = 0; k < count; ++k) {
          glm::dvec3 value = input.images[k].pixels[i];
          radiance[k] = value / intensities[k];
          gray[k] = (radiance[k].x + radiance[k].y + radiance[k].z) / 3.0;
          bool saturated = std::max({value.x, value.y, value.z}) >= options.saturation;
          use[k] = !saturated;
          if (!saturated) brightest = std::max(brightest, gray[k]);
        }
        for (size_t k = 0; k < count; ++k) use[k] = use[k] && gray[k] >= options.shadow_fraction * brightest;
        glm::dvec3 b;
        if (brightest <= 0.0 || !solve_pixel(lights, gray, use, b)) continue;
        bool dropped = false;
        for (size_t k = 0; k < count; ++k)
          if (use[k] && glm::dot(lights[k], b) <= options.attached_shadow_cosine * glm::length(b)) {
            use[k] = 0;
            dropped = true;
          }
        if (dropped && !solve_pixel(lights, gray, use, b)) continue;
        glm::dvec3 n = glm::normalize(b);
        glm::dvec3 numerator(0.0);
        double denominator = 0.0;
        int used = 0;
        for (size_t k = 0; k < count; ++k) {
          if (!use[k]) continue;
          double shading = glm::dot(lights[k], n);
          numerator += shading * radiance[k];
          denominator += shading * shading;
          ++used;
        }
        result.normals[i] = glm::vec3(n);
        result.albedo[i] = denominator > 0.0 ? glm::vec3(numerator / denominator) : glm::vec3(0.0f);
        result.solved[i] = 1;
        result.samples_used[i] = static_cast<unsigned char>(std::min(used, 255));
      }
  });
  return result;
}

Expected<glm::dvec3> light_from_chrome_sphere(const RgbImage& image, const std::vector<unsigned char>& mask,
                                              double highlight_fraction) {
  const size_t pixels = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  if (mask.size() != pixels) return Error{"the chrome sphere's mask does not match its image"};
  double area = 0.0, cx = 0.0, cy = 0.0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (mask[static_cast<size_t>(y) * static_cast<size_t>(image.width) + static_cast<size_t>(x)]) {
        area += 1.0;
        cx += x;
        cy += y;
      }
  if (area == 0.0) return Error{"the chrome sphere's mask is empty"};
  cx /= area;
  cy /= area;
  const double radius = std::sqrt(area / M_PI);
  auto brightness = [&](size_t i) {
    const glm::vec3& p = image.pixels[i];
    return static_cast<double>(p.x + p.y + p.z) / 3.0;
  };
  double brightest = 0.0;
  for (size_t i = 0; i < pixels; ++i)
    if (mask[i]) brightest = std::max(brightest, brightness(i));
  if (brightest <= 0.0) return Error{"no highlight on the chrome sphere"};
  double weight = 0.0, hx = 0.0, hy = 0.0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      size_t i = static_cast<size_t>(y) * static_cast<size_t>(image.width) + static_cast<size_t>(x);
      if (!mask[i] || brightness(i) < highlight_fraction * brightest) continue;
      weight += 1.0;
      hx += x;
      hy += y;
    }
  // Sphere normal at the highlight (y up), and the light as the mirror image of the view direction.
  glm::dvec3 n((hx / weight - cx) / radius, -(hy / weight - cy) / radius, 0.0);
  n.z = std::sqrt(std::max(0.0, 1.0 - n.x * n.x - n.y * n.y));
  n = glm::normalize(n);
  const glm::dvec3 view(0.0, 0.0, 1.0);
  return glm::normalize(2.0 * glm::dot(n, view) * n - view);
}

double mean_angular_error_degrees(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b,
                                  const std::vector<unsigned char>& mask, int* count) {
  double sum = 0.0;
  int compared = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    double la = glm::length(a[i]), lb = glm::length(b[i]);
    if (la == 0.0 || lb == 0.0) continue;
    double c = std::clamp(static_cast<double>(glm::dot(a[i], b[i])) / (la * lb), -1.0, 1.0);
    sum += std::acos(c) * 180.0 / M_PI;
    ++compared;
  }
  if (count) *count = compared;
  return compared ? sum / compared : 0.0;
}

}  // namespace facewarp
