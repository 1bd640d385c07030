// Photometric stereo on real photographs (../shared/data/photometric): the DiLiGenT ball against its
// ground-truth normals; the UW sets: light directions recovered from the chrome sphere against
// lights.txt, and the gray sphere's normals against the sphere its mask outlines.
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "app/image_files.h"
#include "geometry/photometric_stereo.h"
#include "test_support.h"

namespace facewarp {
namespace {

std::vector<glm::dvec3> read_lines(const std::filesystem::path& path, bool skip_count) {
  std::ifstream in(path);
  std::vector<glm::dvec3> values;
  if (skip_count) {
    int count = 0;
    in >> count;
  }
  glm::dvec3 v;
  while (in >> v.x >> v.y >> v.z) values.push_back(v);
  return values;
}

TEST(PhotometricRealData, DiligentBallAgainstGroundTruth) {
  FACEWARP_REQUIRE_DATA("photometric/diligent_ballPNG/Normal_gt.png");
  const auto dir = test::data_dir() / "photometric/diligent_ballPNG";
  auto directions = read_lines(dir / "light_directions.txt", false);
  auto intensities = read_lines(dir / "light_intensities.txt", false);
  ASSERT_EQ(directions.size(), 96u);
  PhotometricInput input;
  // The 24 images kept are 001, 005, …, 093: image k is line k of the light files.
  for (int k = 1; k <= 96; k += 4) {
    auto image = load_rgb_image(dir / fmt::format("{:03d}.png", k));
    ASSERT_TRUE(image.ok()) << image.error().message;
    input.images.push_back(std::move(*image));
    input.light_directions.push_back(directions[k - 1]);
    input.light_intensities.push_back(intensities[k - 1]);
  }
  const int width = input.images[0].width, height = input.images[0].height;
  auto mask = load_mask(dir / "mask.png", width, height);
  ASSERT_TRUE(mask.ok()) << mask.error().message;
  input.mask = *mask;
  auto truth_picture = load_rgb_image(dir / "Normal_gt.png");
  ASSERT_TRUE(truth_picture.ok());
  std::vector<glm::vec3> truth(truth_picture->pixels.size());
  for (size_t i = 0; i < truth.size(); ++i) truth[i] = 2.0f * truth_picture->pixels[i] - glm::vec3(1.0f);
  auto result = photometric_stereo(input);
  ASSERT_TRUE(result.ok()) << result.error().message;
  int compared = 0;
  double error = mean_angular_error_degrees(result->normals, truth, input.mask, &compared);
  std::printf("DiLiGenT ball, 24 images: mean angular error %.2f degrees over %d pixels\n", error, compared);
  EXPECT_GT(compared, 15000);
  EXPECT_LT(error, 6.0);
}

TEST(PhotometricRealData, UwChromeSphereGivesTheLights) {
  FACEWARP_REQUIRE_DATA("photometric/uw_psmImages/chrome/chrome.mask.tga");
  const auto dir = test::data_dir() / "photometric/uw_psmImages";
  auto lights = read_lines(dir / "lights.txt", true);
  ASSERT_EQ(lights.size(), 12u);
  auto first = load_rgb_image(dir / "chrome/chrome.0.tga");
  ASSERT_TRUE(first.ok());
  auto mask = load_mask(dir / "chrome/chrome.mask.tga", first->width, first->height);
  ASSERT_TRUE(mask.ok());
  double worst = 0.0, sum = 0.0;
  for (int k = 0; k < 12; ++k) {
    auto image = load_rgb_image(dir / fmt::format("chrome/chrome.{}.tga", k));
    ASSERT_TRUE(image.ok());
    auto light = light_from_chrome_sphere(*image, *mask);
    ASSERT_TRUE(light.ok()) << light.error().message;
    double angle = std::acos(std::clamp(glm::dot(*light, glm::normalize(lights[k])), -1.0, 1.0)) * 180.0 / M_PI;
    std::printf("chrome %2d: found (%.3f %.3f %.3f), lights.txt (%.3f %.3f %.3f): %.2f degrees\n", k, light->x,
                light->y, light->z, lights[k].x, lights[k].y, lights[k].z, angle);
    worst = std::max(worst, angle);
    sum += angle;
  }
  // Most lights agree to 1–2.5°; lights 0, 1 and 8 are 4.5–8.5° off lights.txt, with their highlights
  // compact and well inside the disc (the file's own calibration differs there).
  EXPECT_LT(sum / 12, 3.5);
  EXPECT_LT(worst, 9.0);
}

TEST(PhotometricRealData, UwGraySphereIsASphere) {
  FACEWARP_REQUIRE_DATA("photometric/uw_psmImages/gray/gray.mask.tga");
  const auto dir = test::data_dir() / "photometric/uw_psmImages";
  PhotometricInput input;
  input.light_directions = read_lines(dir / "lights.txt", true);
  for (int k = 0; k < 12; ++k) {
    auto image = load_rgb_image(dir / fmt::format("gray/gray.{}.tga", k));
    ASSERT_TRUE(image.ok());
    input.images.push_back(std::move(*image));
  }
  const int width = input.images[0].width, height = input.images[0].height;
  auto mask = load_mask(dir / "gray/gray.mask.tga", width, height);
  ASSERT_TRUE(mask.ok());
  input.mask = *mask;
  // The sphere the mask outlines: its disc's centroid and radius.
  double area = 0.0, cx = 0.0, cy = 0.0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (input.mask[static_cast<size_t>(y) * width + x]) {
        area += 1.0;
        cx += x;
        cy += y;
      }
  cx /= area;
  cy /= area;
  const double radius = std::sqrt(area / M_PI);
  std::vector<glm::vec3> sphere(input.mask.size(), glm::vec3(0.0f));
  std::vector<unsigned char> inner(input.mask.size(), 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double nx = (x - cx) / radius, ny = -(y - cy) / radius, z2 = 1.0 - nx * nx - ny * ny;
      size_t i = static_cast<size_t>(y) * width + x;
      if (z2 <= 0.0) continue;
      sphere[i] = glm::vec3(glm::dvec3(nx, ny, std::sqrt(z2)));
      inner[i] = input.mask[i] && nx * nx + ny * ny < 0.9 * 0.9;  // away from the outline's rasterisation
    }
  auto result = photometric_stereo(input);
  ASSERT_TRUE(result.ok()) << result.error().message;
  int compared = 0;
  double error = mean_angular_error_degrees(result->normals, sphere, inner, &compared);
  std::printf("UW gray sphere: mean angular error %.2f degrees over %d pixels\n", error, compared);
  EXPECT_GT(compared, 1000);
  EXPECT_LT(error, 8.0);
}

}  // namespace
}  // namespace facewarp
