// Photometric stereo on a rendered Lambertian sphere (with shadows, saturated highlights and varying
// albedo), and light directions from a rendered chrome sphere.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "geometry/photometric_stereo.h"

namespace facewarp {
namespace {

constexpr int size = 96;
constexpr double radius = 40.0, centre = 47.5;

glm::dvec3 sphere_normal(int x, int y) {
  double nx = (x - centre) / radius, ny = -(y - centre) / radius;
  double z2 = 1.0 - nx * nx - ny * ny;
  return z2 > 0.0 ? glm::dvec3(nx, ny, std::sqrt(z2)) : glm::dvec3(0.0);
}

TEST(PhotometricStereo, RecoversASphere) {
  std::mt19937 random(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  PhotometricInput input;
  for (int k = 0; k < 10; ++k) {
    double polar = 0.7 * unit(random), azimuth = 6.28 * unit(random);
    input.light_directions.push_back(
        {std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth), std::cos(polar)});
    input.light_intensities.push_back({0.8 + 0.6 * unit(random), 0.8 + 0.6 * unit(random), 0.8 + 0.6 * unit(random)});
  }
  std::vector<glm::vec3> truth(size * size, glm::vec3(0.0f)), albedo(size * size, glm::vec3(0.0f));
  input.mask.assign(size * size, 0);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      glm::dvec3 n = sphere_normal(x, y);
      if (n.z < 0.1) continue;
      truth[y * size + x] = glm::vec3(n);
      albedo[y * size + x] = glm::vec3(0.3 + 0.4 * x / size, 0.5, 0.7 - 0.3 * y / size);
      input.mask[y * size + x] = 1;
    }
  for (size_t k = 0; k < input.light_directions.size(); ++k) {
    RgbImage image{size, size, std::vector<glm::vec3>(size * size, glm::vec3(0.0f))};
    for (size_t i = 0; i < truth.size(); ++i) {
      double shading = std::max(0.0, glm::dot(glm::dvec3(truth[i]), input.light_directions[k]));
      // Saturation clips the brightest samples, as a camera does.
      glm::dvec3 value = glm::min(glm::dvec3(albedo[i]) * input.light_intensities[k] * shading, glm::dvec3(1.0));
      image.pixels[i] = glm::vec3(value);
    }
    input.images.push_back(std::move(image));
  }
  auto result = photometric_stereo(input);
  ASSERT_TRUE(result.ok()) << result.error().message;
  int compared = 0;
  double error = mean_angular_error_degrees(result->normals, truth, input.mask, &compared);
  int masked = 0;
  for (unsigned char m : input.mask) masked += m;
  EXPECT_GT(compared, 0.97 * masked);
  EXPECT_LT(error, 1e-3);
  for (size_t i = 0; i < truth.size(); ++i)
    if (result->solved[i]) {
      EXPECT_LT(glm::length(result->albedo[i] - albedo[i]), 1e-4);
    }
}

TEST(PhotometricStereo, RejectsBadInput) {
  PhotometricInput input;
  input.images.assign(2, RgbImage{2, 2, std::vector<glm::vec3>(4)});
  input.light_directions.assign(2, {0, 0, 1});
  EXPECT_FALSE(photometric_stereo(input).ok());
  input.images.push_back(RgbImage{3, 2, std::vector<glm::vec3>(6)});
  input.light_directions.push_back({0, 1, 1});
  auto result = photometric_stereo(input);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("image 3"), std::string::npos);
}

TEST(PhotometricStereo, LightFromAChromeSphere) {
  const glm::dvec3 light = glm::normalize(glm::dvec3(0.4, 0.5, 0.77));
  const glm::dvec3 half = glm::normalize(light + glm::dvec3(0, 0, 1));  // the normal that mirrors it
  RgbImage image{size, size, std::vector<glm::vec3>(size * size, glm::vec3(0.0f))};
  std::vector<unsigned char> mask(size * size, 0);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      glm::dvec3 n = sphere_normal(x, y);
      if (n.z <= 0.0) continue;
      mask[y * size + x] = 1;
      image.pixels[y * size + x] = glm::vec3(static_cast<float>(std::pow(std::max(0.0, glm::dot(n, half)), 2000.0)));
    }
  auto found = light_from_chrome_sphere(image, mask);
  ASSERT_TRUE(found.ok());
  EXPECT_LT(std::acos(std::min(1.0, glm::dot(*found, light))) * 180.0 / M_PI, 1.5);
}

}  // namespace
}  // namespace facewarp
