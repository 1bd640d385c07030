// The studio in a real X window for tests: Xvfb on a display of its own, `facewarp studio` in it with
// a probe file (where markers and buttons are on screen, the camera, the studio's state), and
// xdotool for the mouse and keys, counted the way a person's input is: a click or a drag is one click,
// a key or a shortcut one key, typed text so many characters.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp::test {

// Xvfb and xdotool are there, or the test is skipped (a failure where the data and tools are required).
inline bool window_tools_available() {
  return run_command("command -v Xvfb && command -v xdotool").exit_code == 0;
}
#define FACEWARP_REQUIRE_WINDOW_TOOLS()                                         \
  do {                                                                          \
    if (!::facewarp::test::window_tools_available()) {                          \
      const char* required = std::getenv("FACEWARP_DATA_REQUIRED");             \
      if (required && std::string(required) == "1")                             \
        FAIL() << "Xvfb and xdotool are needed (tools/setup.sh installs them)"; \
      GTEST_SKIP() << "Xvfb or xdotool is not installed";                       \
    }                                                                           \
  } while (false)

class WindowStudio {
 public:
  // Starts Xvfb and `facewarp studio ARGUMENTS --size WxH --probe PROBE`.
  WindowStudio(const std::vector<std::string>& arguments, const std::filesystem::path& probe, int width = 1280,
               int height = 720)
      : probe_(probe) {
    // Xvfb picks a free display and writes its number to the pipe (-displayfd): tests that run side by
    // side never share one.
    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) return;
    xvfb_ = ::fork();
    if (xvfb_ == 0) {
      ::close(pipe_fds[0]);
      std::string screen = std::to_string(width) + "x" + std::to_string(height) + "x24";
      std::string fd = std::to_string(pipe_fds[1]);
      ::execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", screen.c_str(), "-nolisten", "tcp", nullptr);
      ::_exit(127);
    }
    ::close(pipe_fds[1]);
    std::string number;
    char c;
    while (::read(pipe_fds[0], &c, 1) == 1 && c != '\n') number += c;
    ::close(pipe_fds[0]);
    if (number.empty()) return;
    std::string display = ":" + number;
    ::setenv("DISPLAY", display.c_str(), 1);
    std::vector<std::string> words = {FACEWARP_BINARY, "studio"};
    words.insert(words.end(), arguments.begin(), arguments.end());
    for (const std::string& word : {std::string("--size"), std::to_string(width) + "x" + std::to_string(height),
                                    std::string("--probe"), probe.string()})
      words.push_back(word);
    studio_ = ::fork();
    if (studio_ == 0) {
      std::vector<char*> argv;
      for (auto& word : words) argv.push_back(word.data());
      argv.push_back(nullptr);
      ::execv(FACEWARP_BINARY, argv.data());
      ::_exit(127);
    }
  }
  ~WindowStudio() { stop(); }

  void stop() {
    if (studio_ > 0) {
      ::kill(studio_, SIGTERM);
      ::waitpid(studio_, nullptr, 0);
      studio_ = -1;
    }
    if (xvfb_ > 0) {
      ::kill(xvfb_, SIGTERM);
      ::waitpid(xvfb_, nullptr, 0);
      xvfb_ = -1;
    }
  }

  nlohmann::json probe() const {
    auto text = read_file(probe_);
    if (!text) return nullptr;
    auto parsed = nlohmann::json::parse(*text, nullptr, false);
    return parsed.is_discarded() ? nlohmann::json() : parsed;
  }

  // The probe once `ready` holds for it (null after `seconds`).
  nlohmann::json wait_for(const std::function<bool(const nlohmann::json&)>& ready, double seconds = 20.0) const {
    auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      nlohmann::json state = probe();
      if (state.is_object() && ready(state)) return state;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return nullptr;
  }
  // The probe once it shows the button (or field) `name`.
  nlohmann::json wait_for_button(const std::string& name, double seconds = 20.0) const {
    return wait_for([&](const nlohmann::json& s) { return s["buttons"].contains(name); }, seconds);
  }

  // Where a point of the scene is on screen, by the probe's camera.
  static std::optional<glm::dvec2> screen(const nlohmann::json& state, const glm::dvec3& p) {
    glm::dmat4 m(1.0);
    for (int column = 0; column < 4; ++column)
      for (int row = 0; row < 4; ++row) m[column][row] = state["view_projection"][4 * column + row].get<double>();
    glm::dvec4 clip = m * glm::dvec4(p, 1.0);
    if (clip.w <= 0.0) return std::nullopt;
    double width = state["size"][0].get<double>(), height = state["size"][1].get<double>();
    return glm::dvec2((clip.x / clip.w + 1.0) / 2.0 * width, (1.0 - clip.y / clip.w) / 2.0 * height);
  }

  // Waits until the studio has drawn `count` more frames (it sees a button or key only in the frames
  // it is down, and a software-rendered frame on a busy machine can take long).
  void wait_frames(int count = 2) const {
    auto drawn = [&] {
      nlohmann::json state = probe();
      return state.is_object() && state.contains("frames_drawn") ? state["frames_drawn"].get<long>() : -1L;
    };
    long start = drawn();
    auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until && drawn() < start + count)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Press, hold for two frames, release (and two frames more, so that the next input is apart).
  void click(double x, double y) {
    xdotool(move_to(x, y));
    wait_frames();
    xdotool("mousedown 1");
    wait_frames();
    xdotool("mouseup 1");
    wait_frames();
    ++clicks_;
  }
  // Clicks the button (or field) once it is on screen and in the same place in two frames (a layout
  // that has just changed settles first).
  void click_button(const std::string& name, double seconds = 20.0) {
    nlohmann::json where;
    auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      nlohmann::json before = probe();
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      nlohmann::json after = probe();
      if (before.is_object() && after.is_object() && before["buttons"].contains(name) &&
          after["buttons"].contains(name) && before["buttons"][name] == after["buttons"][name]) {
        where = after["buttons"][name];
        break;
      }
    }
    ASSERT_FALSE(where.is_null()) << "no '" << name << "' on screen";
    click(where[0].get<double>(), where[1].get<double>());
  }
  // Space starts the take: the probe once it plays past frame 3 (null if it does not within `then` seconds
  // more). On a loaded machine a synthetic key can reach the window while a click's focus change is still
  // pending; if the first press has not started it after `first` seconds, Space is pressed again.
  nlohmann::json play_with_space(double first, double then) {
    auto plays = [](const nlohmann::json& s) { return s["playing"].get<bool>() && s["frame"].get<int>() > 3; };
    key("space");
    nlohmann::json state = wait_for(plays, first);
    if (!state.is_null()) return state;
    if (!probe()["playing"].get<bool>()) {
      std::fprintf(stderr, "space pressed again: the first press did not start the take\n");
      key("space");
    }
    return wait_for(plays, then);
  }
  // Press at the path's first point, move through the others in steps, release (with a modifier
  // held, e.g. "shift").
  void drag(const std::vector<glm::dvec2>& path, int steps = 6, const std::string& modifier = "") {
    if (!modifier.empty()) xdotool("keydown " + modifier);
    xdotool(move_to(path[0].x, path[0].y));
    wait_frames();
    xdotool("mousedown 1");
    wait_frames();
    for (size_t p = 1; p < path.size(); ++p)
      for (int k = 1; k <= steps; ++k) {
        glm::dvec2 at = path[p - 1] + (path[p] - path[p - 1]) * (static_cast<double>(k) / steps);
        xdotool(move_to(at.x, at.y));
        wait_frames(1);
      }
    xdotool("mouseup 1");
    wait_frames();
    if (!modifier.empty()) xdotool("keyup " + modifier);
    ++clicks_;
  }
  // A key or shortcut ("space", "ctrl+s"), held over a few frames as a person's press is.
  void key(const std::string& keys) {
    xdotool("keydown " + keys);
    wait_frames();
    xdotool("keyup " + keys);
    wait_frames();
    ++keys_;
  }
  void type(const std::string& text) {
    xdotool("type --delay 30 '" + text + "'");
    characters_ += static_cast<int>(text.size());
  }

  int clicks() const { return clicks_; }
  int keys() const { return keys_; }
  int characters() const { return characters_; }

 private:
  static std::string move_to(double x, double y) {
    return "mousemove " + std::to_string(static_cast<int>(std::lround(x))) + " " +
           std::to_string(static_cast<int>(std::lround(y)));
  }
  void xdotool(const std::string& arguments) {
    ASSERT_EQ(run_command("xdotool " + arguments).exit_code, 0) << arguments;
    std::this_thread::sleep_for(std::chrono::milliseconds(120));
  }

  std::filesystem::path probe_;
  pid_t xvfb_ = -1, studio_ = -1;
  int clicks_ = 0, keys_ = 0, characters_ = 0;
};

}  // namespace facewarp::test
