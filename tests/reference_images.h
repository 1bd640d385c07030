// Rendered images against stored references: a pixel differs when a channel is off by more than
// `channel_tolerance`; an image passes when at most `max_differing_share` of its pixels differ. With
// FACEWARP_UPDATE_REFERENCES=1 the references are rewritten instead (look at them before committing),
// and so are the copies the documentation shows.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace facewarp::test {

inline bool updating_references() {
  const char* update = std::getenv("FACEWARP_UPDATE_REFERENCES");
  return update && std::string(update) == "1";
}

// `image`: a PNG file just rendered. `copies`: where else the reference goes when it is rewritten.
inline void expect_png_matches_reference(const std::filesystem::path& image, const std::filesystem::path& reference,
                                         int channel_tolerance, double max_differing_share,
                                         const std::vector<std::filesystem::path>& copies = {}) {
  if (updating_references()) {
    std::filesystem::create_directories(reference.parent_path());
    std::filesystem::copy_file(image, reference, std::filesystem::copy_options::overwrite_existing);
    for (const auto& copy : copies) {
      std::filesystem::create_directories(copy.parent_path());
      std::filesystem::copy_file(image, copy, std::filesystem::copy_options::overwrite_existing);
    }
    GTEST_SKIP() << "rewrote " << reference;
  }
  cv::Mat rendered = cv::imread(image.string(), cv::IMREAD_COLOR);
  cv::Mat stored = cv::imread(reference.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(rendered.empty()) << "cannot read " << image;
  ASSERT_FALSE(stored.empty()) << "missing reference " << reference << " (FACEWARP_UPDATE_REFERENCES=1 writes it)";
  ASSERT_EQ(stored.size(), rendered.size()) << reference;
  int differing = 0, worst = 0;
  for (int y = 0; y < rendered.rows; ++y)
    for (int x = 0; x < rendered.cols; ++x) {
      cv::Vec3b a = rendered.at<cv::Vec3b>(y, x), b = stored.at<cv::Vec3b>(y, x);
      int off = std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
      worst = std::max(worst, off);
      differing += off > channel_tolerance;
    }
  double share = static_cast<double>(differing) / (static_cast<double>(rendered.cols) * rendered.rows);
  EXPECT_LE(share, max_differing_share) << image << ": " << differing << " pixels differ from " << reference
                                        << " by more than " << channel_tolerance << " (largest difference " << worst
                                        << "); the rendered image is kept at " << image;
}

}  // namespace facewarp::test
