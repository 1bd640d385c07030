// Pictures and float maps as files, through OpenCV (and a TGA reader of its own, for the UW sets):
// photographs of any depth read as RGB floats (1 = the format's full scale, values taken as linear),
// masks, float maps written as OpenEXR (32-bit float, channels in the order given: R, G, B, A) and
// 8-bit pictures as PNG. Writes are atomic; errors name the file.
#pragma once

#include <filesystem>
#include <vector>

#include "geometry/expected.h"
#include "geometry/photometric_stereo.h"

namespace cv {
class Mat;
}

namespace facewarp {

Expected<RgbImage> load_rgb_image(const std::filesystem::path& path);
// Non-zero where any channel is non-zero; the picture must be width × height.
Expected<std::vector<unsigned char>> load_mask(const std::filesystem::path& path, int width, int height);

// Row-major, `channels` (1, 3 or 4) values per pixel.
struct FloatImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> values;
};
Expected<FloatImage> load_float_image(const std::filesystem::path& path);
Expected<bool> save_float_image(const std::filesystem::path& path, const FloatImage& image);
// Row-major bytes, `channels` (1, 3 or 4) per pixel, in R, G, B(, A) order.
Expected<bool> save_png(const std::filesystem::path& path, int width, int height, int channels,
                        const std::vector<unsigned char>& bytes);
// A picture drawn with OpenCV (8-bit, BGR order) as PNG.
Expected<bool> save_bgr_png(const std::filesystem::path& path, const cv::Mat& picture);

}  // namespace facewarp
