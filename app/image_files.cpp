#include "app/image_files.h"

#include <algorithm>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/file_io.h"

namespace facewarp {

namespace {

// OpenCV keeps colour channels as B, G, R(, A).
cv::Mat swap_red_blue(const cv::Mat& image) {
  cv::Mat out;
  if (image.channels() == 3)
    cv::cvtColor(image, out, cv::COLOR_RGB2BGR);
  else if (image.channels() == 4)
    cv::cvtColor(image, out, cv::COLOR_RGBA2BGRA);
  else
    out = image;
  return out;
}

Expected<bool> save_encoded(const std::filesystem::path& path, const cv::Mat& image, const char* extension) {
  std::vector<unsigned char> encoded;
  bool ok = false;
  try {
    ok = cv::imencode(extension, image, encoded);
  } catch (const cv::Exception& e) {
    return Error{fmt::format("{}: {}", path.string(), e.what())};
  }
  if (!ok) return Error{fmt::format("{}: {} encoding failed", path.string(), extension)};
  return write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size()));
}

// Truevision TGA, which OpenCV does not read (the UW photometric sets use it): true-colour or grey,
// uncompressed or run-length encoded, 8, 24 or 32 bits, either origin. Returns 8-bit BGR(A) or grey.
Expected<cv::Mat> read_tga(const std::filesystem::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  const std::string& data = *bytes;
  auto byte = [&](size_t i) { return static_cast<unsigned char>(data[i]); };
  if (data.size() < 18) return Error{fmt::format("{}: too short for a TGA header", path.string())};
  const int type = byte(2), width = byte(12) | byte(13) << 8, height = byte(14) | byte(15) << 8, bits = byte(16);
  const bool top_first = (byte(17) & 0x20) != 0, run_length = type == 10 || type == 11;
  if (byte(1) != 0 || (type != 2 && type != 3 && type != 10 && type != 11) || (bits != 8 && bits != 24 && bits != 32))
    return Error{fmt::format("{}: unsupported TGA (type {}, {} bits)", path.string(), type, bits)};
  const int channels = bits / 8;
  const size_t pixels = static_cast<size_t>(width) * height, size = pixels * channels;
  std::vector<unsigned char> values;
  values.reserve(size);
  size_t at = 18 + byte(0);
  while (values.size() < size) {
    size_t count = 1;
    bool repeat = false;
    if (run_length) {
      if (at >= data.size()) break;
      count = (byte(at) & 0x7f) + 1;
      repeat = (byte(at) & 0x80) != 0;
      ++at;
    } else {
      count = pixels;
    }
    size_t read_bytes = (repeat ? 1 : count) * channels;
    if (at + read_bytes > data.size()) break;
    for (size_t k = 0; k < count && values.size() < size; ++k)
      for (int c = 0; c < channels; ++c) values.push_back(byte(at + (repeat ? 0 : k * channels) + c));
    at += read_bytes;
  }
  if (values.size() < size) return Error{fmt::format("{}: the TGA's pixel data is truncated", path.string())};
  cv::Mat image(height, width, CV_MAKETYPE(CV_8U, channels));
  for (int y = 0; y < height; ++y)
    std::copy_n(values.data() + static_cast<size_t>(top_first ? y : height - 1 - y) * width * channels,
                static_cast<size_t>(width) * channels, image.ptr<unsigned char>(y));
  return image;
}

Expected<cv::Mat> read(const std::filesystem::path& path, int flags) {
  if (!std::filesystem::exists(path)) return Error{fmt::format("{}: no such file", path.string())};
  std::string extension = path.extension().string();
  if (extension == ".tga" || extension == ".TGA") {
    auto tga = read_tga(path);
    if (!tga) return tga;
    cv::Mat converted;
    if ((flags & cv::IMREAD_COLOR) && tga->channels() == 1)
      cv::cvtColor(*tga, converted, cv::COLOR_GRAY2BGR);
    else if ((flags & cv::IMREAD_COLOR) && tga->channels() == 4)
      cv::cvtColor(*tga, converted, cv::COLOR_BGRA2BGR);
    else if (flags == cv::IMREAD_GRAYSCALE && tga->channels() > 1)
      cv::cvtColor(*tga, converted, tga->channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    else
      converted = *tga;
    return converted;
  }
  cv::Mat image;
  try {
    image = cv::imread(path.string(), flags);
  } catch (const cv::Exception& e) {
    return Error{fmt::format("{}: {}", path.string(), e.what())};
  }
  if (image.empty()) return Error{fmt::format("{}: not a picture OpenCV can read", path.string())};
  return image;
}

}  // namespace

Expected<RgbImage> load_rgb_image(const std::filesystem::path& path) {
  auto image = read(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_COLOR);
  if (!image) return image.error();
  double scale = image->depth() == CV_16U ? 1.0 / 65535.0 : image->depth() == CV_8U ? 1.0 / 255.0 : 1.0;
  cv::Mat rgb;
  cv::cvtColor(*image, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(rgb, CV_32FC3, scale);
  RgbImage result{rgb.cols, rgb.rows, std::vector<glm::vec3>(static_cast<size_t>(rgb.cols) * rgb.rows)};
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) {
      const cv::Vec3f& p = rgb.at<cv::Vec3f>(y, x);
      result.pixels[static_cast<size_t>(y) * rgb.cols + x] = {p[0], p[1], p[2]};
    }
  return result;
}

Expected<std::vector<unsigned char>> load_mask(const std::filesystem::path& path, int width, int height) {
  auto image = read(path, cv::IMREAD_GRAYSCALE);
  if (!image) return image.error();
  if (image->cols != width || image->rows != height)
    return Error{
        fmt::format("{}: the mask is {}×{}, the images {}×{}", path.string(), image->cols, image->rows, width, height)};
  std::vector<unsigned char> mask(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) mask[static_cast<size_t>(y) * width + x] = image->at<unsigned char>(y, x) ? 1 : 0;
  return mask;
}

Expected<FloatImage> load_float_image(const std::filesystem::path& path) {
  auto image = read(path, cv::IMREAD_UNCHANGED);
  if (!image) return image.error();
  cv::Mat values = swap_red_blue(*image);
  values.convertTo(values, CV_MAKETYPE(CV_32F, values.channels()));
  FloatImage result{values.cols, values.rows, values.channels(), {}};
  result.values.assign(values.ptr<float>(0), values.ptr<float>(0) + values.total() * values.channels());
  return result;
}

Expected<bool> save_float_image(const std::filesystem::path& path, const FloatImage& image) {
  cv::Mat values(image.height, image.width, CV_MAKETYPE(CV_32F, image.channels),
                 const_cast<float*>(image.values.data()));
  return save_encoded(path, swap_red_blue(values), ".exr");
}

Expected<bool> save_png(const std::filesystem::path& path, int width, int height, int channels,
                        const std::vector<unsigned char>& bytes) {
  cv::Mat values(height, width, CV_MAKETYPE(CV_8U, channels), const_cast<unsigned char*>(bytes.data()));
  return save_encoded(path, swap_red_blue(values), ".png");
}

Expected<bool> save_bgr_png(const std::filesystem::path& path, const cv::Mat& picture) {
  return save_encoded(path, picture, ".png");
}

}  // namespace facewarp
