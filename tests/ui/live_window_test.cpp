// The studio in a real X window driven by a live stream: `facewarp studio --listen` shows the default
// take streamed into it (`facewarp stream`, 60 Hz, over the loopback), and the face on screen at the last
// frame is the face the same take played from its file shows at that frame.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ui/window_studio.h"

namespace facewarp {
namespace {

// Whether something listens on the loopback's UDP `port` (it cannot be bound).
bool port_taken(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_ANY);
  address.sin_port = htons(static_cast<uint16_t>(port));
  const bool taken = ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0;
  ::close(fd);
  return taken;
}

// A UDP port no one listens on now (the system's choice of a free one).
int free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof address;
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size);
  ::close(fd);
  return ntohs(address.sin_port);
}

// Runs the studio in a window with `arguments` (a script that writes `screenshot`, then --exit), and
// `while_running` beside it once it has started; returns once the screenshot is written (or a minute on).
void studio_in_a_window(const std::vector<std::string>& arguments, const std::function<void()>& while_running,
                        const std::filesystem::path& screenshot) {
  test::WindowStudio studio(arguments, screenshot.parent_path() / "probe.json", 1280, 720);
  while_running();
  for (int k = 0; k < 1200 && !std::filesystem::exists(screenshot); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // The studio leaves after its script; give it the time to finish writing.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
}

TEST(LiveWindow, AStreamedTakeShowsTheFaceItsFileShows) {
  FACEWARP_REQUIRE_WINDOW_TOOLS();
  const auto dir = test::temporary_dir();
  const std::string scene = (test::source_dir() / "scenes/default.json").string();
  const int port = free_udp_port();
  ASSERT_TRUE(write_file_atomically(dir / "live.txt", fmt::format("wait_live {{\"frame\": 144, \"seconds\": 60}}\n"
                                                                  "screenshot {{\"path\": \"{}\"}}\n",
                                                                  (dir / "live.png").string()))
                  .ok());
  ASSERT_TRUE(write_file_atomically(dir / "file.txt", fmt::format("set_frame {{\"frame\": 143}}\nplay {{\"playing\": "
                                                                  "false}}\nscreenshot {{\"path\": \"{}\"}}\n",
                                                                  (dir / "file.png").string()))
                  .ok());
  test::Run streamed;
  studio_in_a_window(
      {scene, "--listen", fmt::format("osc.udp://:{}", port), "--script", (dir / "live.txt").string(), "--exit"},
      [&] {
        // The studio listening (however long a loaded machine takes to start it).
        for (int k = 0; k < 600 && !port_taken(port); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        streamed = test::run("stream " + test::quoted(test::source_dir() / "scenes/default_take.trc") +
                             fmt::format(" --to osc.udp://127.0.0.1:{} --rate 60", port));
      },
      dir / "live.png");
  ASSERT_EQ(streamed.exit_code, 0) << streamed.output;
  ASSERT_TRUE(std::filesystem::exists(dir / "live.png")) << "the studio did not show live frame 144";
  studio_in_a_window(
      {scene, "--script", (dir / "file.txt").string(), "--exit"}, [] {}, dir / "file.png");
  ASSERT_TRUE(std::filesystem::exists(dir / "file.png"));
  const cv::Mat live = cv::imread((dir / "live.png").string()), file = cv::imread((dir / "file.png").string());
  ASSERT_EQ(live.size(), file.size());
  // The viewport right of the tools and above the timeline, where the face is.
  const cv::Rect face(live.cols * 45 / 100, live.rows * 12 / 100, live.cols * 50 / 100, live.rows * 66 / 100);
  cv::Mat difference;
  cv::absdiff(live(face), file(face), difference);
  cv::Mat gray;
  cv::extractChannel(difference, gray, 1);
  const double differing = cv::countNonZero(gray > 8) / static_cast<double>(face.area());
  EXPECT_LT(differing, 0.002) << "share of the face's pixels that differ";
  EXPECT_LT(cv::mean(difference)[1], 0.5);
}

}  // namespace
}  // namespace facewarp
