// `facewarp render` end to end: frames of the requested size, video through ffmpeg, and bad options or
// files rejected with a message and a non-zero exit code.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

namespace facewarp {
namespace {

using test::run;

std::string fmt_frame(int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04d.png", frame);
  return name;
}

std::string scene_path() {
  return (test::source_dir() / "scenes/default.json").string();
}

TEST(RenderCommand, WritesFramesOfTheRequestedSize) {
  auto out = test::temporary_dir();
  test::Run r = run("render " + scene_path() + " --out " + out.string() +
                    " --frames 11:13 --size 200x150 --overlay markers,patches --shading flat");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Frames are the take's frame numbers (from 1), as bake takes them.
  for (int frame = 11; frame <= 13; ++frame) {
    cv::Mat image = cv::imread((out / fmt_frame(frame)).string());
    ASSERT_FALSE(image.empty()) << frame;
    EXPECT_EQ(image.cols, 200);
    EXPECT_EQ(image.rows, 150);
  }
  EXPECT_FALSE(std::filesystem::exists(out / "frame_0010.png"));
  EXPECT_FALSE(std::filesystem::exists(out / "frame_0014.png"));
}

TEST(RenderCommand, EncodesAVideoWithFfmpeg) {
  if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg is not on the PATH";
  auto out = test::temporary_dir();
  test::Run r = run("render " + scene_path() + " --out " + out.string() + " --frames 1:10 --size 160x120 --video " +
                    (out / "take.mp4").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(out / "take.mp4"));
  EXPECT_GT(std::filesystem::file_size(out / "take.mp4"), 1000u);
}

// ffmpeg runs without a shell: a folder whose name a shell would read otherwise is taken as it is.
TEST(RenderCommand, EncodesAVideoIntoAnAwkwardFolder) {
  if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg is not on the PATH";
  auto out = test::temporary_dir() / "it's a $HOME folder";
  std::filesystem::create_directories(out);
  // Quoted for the test's own shell: ' as '\''.
  auto shell_word = [](const std::filesystem::path& path) {
    std::string word = "'";
    for (char c : path.string()) word += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return word + "'";
  };
  test::Run r = run("render " + scene_path() + " --out " + shell_word(out) +
                    " --frames 1:4 --size 64x48 --video=" + shell_word(out / "take.mp4"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(out / "take.mp4")) << r.output;
  EXPECT_GT(std::filesystem::file_size(out / "take.mp4"), 0u);
}

TEST(RenderCommand, BadOptionsAndFilesAreRejected) {
  auto out = test::temporary_dir();
  test::Run size = run("render " + scene_path() + " --out " + out.string() + " --size 12x9000000");
  EXPECT_EQ(size.exit_code, 2);
  EXPECT_NE(size.output.find("--size: takes WIDTHxHEIGHT"), std::string::npos) << size.output;
  test::Run frames = run("render " + scene_path() + " --out " + out.string() + " --frames 100:400");
  EXPECT_EQ(frames.exit_code, 2);
  EXPECT_NE(frames.output.find("outside the take's frames 1:144"), std::string::npos) << frames.output;
  test::Run overlay = run("render " + scene_path() + " --out " + out.string() + " --frames 1:1 --overlay markers,glow");
  EXPECT_EQ(overlay.exit_code, 1);
  EXPECT_NE(overlay.output.find("unknown overlay 'glow'"), std::string::npos) << overlay.output;

  // A texture that is not there: the error names it.
  std::ifstream in(scene_path());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.insert(text.rfind('}'), R"(, "textures": {"diffuse": "missing_skin.png"})");
  std::filesystem::copy(test::source_dir() / "scenes/default_head.obj", out / "default_head.obj");
  std::filesystem::copy(test::source_dir() / "scenes/default_take.trc", out / "default_take.trc");
  std::ofstream(out / "textured.json") << text;
  test::Run texture = run("render " + (out / "textured.json").string() + " --out " + (out / "frames").string());
  EXPECT_EQ(texture.exit_code, 1);
  EXPECT_NE(texture.output.find("missing_skin.png: cannot read the image"), std::string::npos) << texture.output;
  EXPECT_FALSE(std::filesystem::exists(out / "frames"));
}

// In UV space the GPU's compression picture is the CPU's strain map of the same frame (`facewarp
// strain`), except at the charts' borders, which the CPU's maps dilate.
TEST(RenderCommand, TextureSpaceCompressionIsTheStrainCommandsMap) {
  auto out = test::temporary_dir();
  test::Run gpu = run("render " + scene_path() + " --out " + (out / "gpu").string() +
                      " --frames 50:50 --size 256x256 --texture-space --shading compression");
  ASSERT_EQ(gpu.exit_code, 0) << gpu.output;
  test::Run cpu = run("strain " + scene_path() + " --frame 50 --size 256 --out " + (out / "cpu").string());
  ASSERT_EQ(cpu.exit_code, 0) << cpu.output;
  cv::Mat rendered = cv::imread((out / "gpu" / fmt_frame(50)).string());
  cv::Mat map = cv::imread((out / "cpu/compression.png").string());
  ASSERT_EQ(rendered.size(), map.size());
  int face = 0, agreeing = 0;
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) {
      cv::Vec3b expected = map.at<cv::Vec3b>(y, x), actual = rendered.at<cv::Vec3b>(y, x);
      if (expected == cv::Vec3b(0, 0, 0)) continue;  // no face there
      ++face;
      int worst = 0;
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(int{expected[k]} - int{actual[k]}));
      agreeing += worst <= 3;
    }
  EXPECT_GT(face, 10000);
  EXPECT_GE(agreeing, 0.95 * face);

  test::Run both =
      run("render " + scene_path() + " --out " + (out / "both").string() + " --texture-space --overlay markers");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.output.find("does not go with --texture-space"), std::string::npos) << both.output;
}

}  // namespace
}  // namespace facewarp
