// Lambertian photometric stereo (Sect. 3.1, Eq. 4): from k ≥ 3 pictures of a still object under
// distant lights of known directions (and intensities), per pixel the least-squares albedo·normal,
// leaving out shadowed (dark) and saturated samples. Also the light directions from pictures of a
// chrome sphere (the mirror reflection of each light in its highlight). Images are plain float data;
// reading and writing files is the app's job.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "geometry/expected.h"

namespace facewarp {

// Row-major RGB floats, linear, 1 = full scale (saturation); row 0 is the top of the picture.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<glm::vec3> pixels;
};

// Camera frame: x to the right of the picture, y up, z towards the camera.
struct PhotometricInput {
  std::vector<RgbImage> images;               // all the same size
  std::vector<glm::dvec3> light_directions;   // one per image, towards the light; normalised here
  std::vector<glm::dvec3> light_intensities;  // one RGB per image, or empty (all 1)
  std::vector<unsigned char> mask;            // per pixel, non-zero = solve; empty = every pixel
};

struct PhotometricOptions {
  // A sample is saturated when any channel reaches this share of full scale.
  double saturation = 0.99;
  // A sample is shadowed when its intensity (over the light's) is below this share of the pixel's
  // brightest sample; shadows and dark noise bias the least squares towards the viewer.
  double shadow_fraction = 0.05;
  // After the first solve, samples whose light is behind the surface (l·n ≤ this) are dropped and the
  // pixel solved again: attached shadows that survived the threshold.
  double attached_shadow_cosine = 0.0;
  int threads = 0;  // 0: one per hardware thread
};

struct PhotometricResult {
  int width = 0, height = 0;
  std::vector<glm::vec3> normals;  // unit; zero where not solved
  std::vector<glm::vec3> albedo;   // RGB reflectance; zero where not solved
  std::vector<unsigned char> solved;
  std::vector<unsigned char> samples_used;  // per pixel
};

// Fails on fewer than three images, mismatched sizes or counts, or a zero light direction.
Expected<PhotometricResult> photometric_stereo(const PhotometricInput& input, const PhotometricOptions& options = {});

// The direction towards the light that makes the highlight on a mirror sphere, seen by an
// orthographic camera looking down −z: the sphere is the mask's disc (centre and radius from its
// area and centroid), the highlight the centroid of the pixels within `highlight_fraction` of the
// brightest inside the disc. Fails on an empty mask or an image without a highlight.
Expected<glm::dvec3> light_from_chrome_sphere(const RgbImage& image, const std::vector<unsigned char>& mask,
                                              double highlight_fraction = 0.9);

// Mean angle (degrees) between corresponding unit normals where both are non-zero and the mask (if
// not empty) is set; `count` receives the number of pixels compared.
double mean_angular_error_degrees(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b,
                                  const std::vector<unsigned char>& mask, int* count = nullptr);

}  // namespace facewarp
