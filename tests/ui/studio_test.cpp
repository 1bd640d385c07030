// The studio as riggers use it: a script drives the panels headless (EGL) and each panel's screenshot
// matches its reference (these are also the user guide's pictures, docs/images/studio); in a real X
// window (Xvfb), xdotool drags an edge-curve handle and a marker and saves, and the saved scene has both
// edits; then it clicks the Binding tab and Bind, and the studio comes back bound.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/scene.h"
#include "app/scene_wrinkles.h"
#include "geometry/file_io.h"
#include "reference_images.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::run_command;

std::string fmt_move(int x, int y) {
  return "mousemove " + std::to_string(x) + " " + std::to_string(y);
}

// A copy of the default scene in a fresh folder (so that saving touches nothing of the project's).
std::filesystem::path copy_default_scene(const std::filesystem::path& dir) {
  for (const char* file : {"default.json", "default_head.obj", "default_take.trc"})
    std::filesystem::copy_file(test::source_dir() / "scenes" / file, dir / file);
  return dir / "default.json";
}

TEST(Studio, PanelsMatchTheirReferenceScreenshots) {
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  auto shot = [&](const char* name) {
    return "screenshot {\"path\": \"" + (dir / (std::string(name) + ".png")).string() + "\"}\n";
  };
  std::string script =
      "show_panel {\"name\": \"Markers\"}\nselect_marker {\"name\": \"cheek_L\"}\n" + shot("markers") +
      "show_panel {\"name\": \"Boundaries\"}\nset_view {\"names\": true}\n" + shot("boundaries") +
      "set_view {\"names\": false}\nshow_panel {\"name\": \"Topology\"}\nrebuild_topology\n" + shot("topology") +
      "show_panel {\"name\": \"Surface\"}\n"
      "select_edge {\"from\": \"cheek_L\", \"to\": \"cheekbone_L\"}\n"
      "set_edge_offset {\"from\": \"cheek_L\", \"to\": \"cheekbone_L\", \"along\": 0.08, \"across\": 0.05}\n"
      "set_view {\"edge_points\": true, \"patches\": true}\n" +
      shot("surface") +
      "set_view {\"edge_points\": false, \"patches\": false}\nbind\nshow_panel {\"name\": \"Binding\"}\n"
      "set_view {\"shading\": \"binding\", \"singular\": true}\n" +
      shot("binding") +
      "set_view {\"shading\": \"skin\", \"singular\": false}\nload_animation\n"
      "show_panel {\"name\": \"Animation\"}\nset_frame {\"frame\": 72}\nplay {\"playing\": false}\n" +
      shot("animation") + "save\n";
  ASSERT_TRUE(write_file_atomically(dir / "panels.txt", script).ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + scene.string() +
                            " --headless --size 1280x720 --script " + (dir / "panels.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"markers", "boundaries", "topology", "surface", "binding", "animation"}) {
    SCOPED_TRACE(name);
    // Text that changes from run to run (timings) is small: 1 % of the pixels may differ.
    test::expect_png_matches_reference(
        dir / (std::string(name) + ".png"), test::source_dir() / "tests/ui/references" / (std::string(name) + ".png"),
        12, 0.01, {test::source_dir() / "docs/images/studio" / (std::string(name) + ".png")});
  }
  // The script's edit was saved.
  auto saved = load_scene(scene);
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  ASSERT_EQ(saved->edge_offsets.size(), 1u);
  EXPECT_EQ(saved->edge_offsets[0].from, "cheek_L");
  EXPECT_DOUBLE_EQ(saved->edge_offsets[0].along, 0.08);
}

// The Animation tab's wrinkle model: set as a scene command (saved with the scene), switched on and
// off in the view, and the compression view of a smile.
TEST(Studio, WrinkleModelAndCompressionView) {
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  WrinkleModel model;
  model.width = model.height = 64;
  model.degrees = {1, 1, 1};
  std::mt19937 random(5);
  std::uniform_real_distribution<float> coefficient(-4.0f, 4.0f);
  model.coefficients.resize(64 * 64 * 6);
  for (float& c : model.coefficients) c = coefficient(random);
  std::filesystem::create_directories(dir / "model");
  ASSERT_TRUE(save_wrinkle_model(dir / "model", model, nlohmann::json::object()).ok());
  auto shot = [&](const char* name) {
    return "screenshot {\"path\": \"" + (dir / (std::string(name) + ".png")).string() + "\"}\n";
  };
  std::string script =
      "bind\nset_wrinkle_model {\"path\": \"model\"}\nload_animation\nshow_panel {\"name\": \"Animation\"}\n"
      "set_frame {\"frame\": 50}\nplay {\"playing\": false}\n"
      "set_view {\"markers\": false, \"performer\": false, \"wrinkles\": true}\n" +
      shot("on") + "set_view {\"wrinkles\": false}\n" + shot("off") + "set_view {\"shading\": \"compression\"}\n" +
      shot("compression") + "save\n";
  ASSERT_TRUE(write_file_atomically(dir / "wrinkles.txt", script).ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + scene.string() +
                            " --headless --size 1280x720 --script " + (dir / "wrinkles.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  cv::Mat on = cv::imread((dir / "on.png").string()), off = cv::imread((dir / "off.png").string());
  cv::Mat compression = cv::imread((dir / "compression.png").string());
  ASSERT_FALSE(on.empty() || off.empty() || compression.empty());
  cv::Mat difference, changed, warm;
  cv::absdiff(on, off, difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  cv::threshold(difference, changed, 10, 255, cv::THRESH_BINARY);
  EXPECT_GT(cv::countNonZero(changed), 500);  // the wrinkles tilt the cheeks' shading
  cv::inRange(compression, cv::Scalar(0, 0, 180), cv::Scalar(120, 255, 255), warm);
  EXPECT_GT(cv::countNonZero(warm), 200);  // yellow to red in the smile's cheeks
  auto saved = load_scene(scene);
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->wrinkle_model, "model");
}

TEST(Studio, ScriptErrorsNameTheLine) {
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  ASSERT_TRUE(write_file_atomically(dir / "bad.txt",
                                    "show_panel {\"name\": \"Markers\"}\nselect_marker {\"name\": \"nobody\"}\n")
                  .ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + scene.string() + " --headless --script " +
                            (dir / "bad.txt").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("bad.txt:2: select_marker: no marker named 'nobody'"), std::string::npos) << r.output;
}

// Real input in a real window: Xvfb, the studio, xdotool.
TEST(Studio, DraggingAMarkerInAWindowAndSavingIt) {
  if (run_command("command -v Xvfb && command -v xdotool").exit_code != 0) {
    const char* required = std::getenv("FACEWARP_DATA_REQUIRED");
    if (required && std::string(required) == "1")
      FAIL() << "Xvfb and xdotool are needed (tools/setup.sh installs them)";
    GTEST_SKIP() << "Xvfb or xdotool is not installed";
  }
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  auto probe = dir / "probe.json";
  // The Surface panel with one control edge selected, so that its handles are in the viewport.
  auto script = dir / "select.txt";
  ASSERT_TRUE(write_file_atomically(script,
                                    "show_panel {\"name\": \"Surface\"}\n"
                                    "select_edge {\"from\": \"cheek_L\", \"to\": \"cheekbone_L\"}\n")
                  .ok());
  std::string display = ":" + std::to_string(90 + ::getpid() % 100);
  pid_t xvfb = ::fork();
  if (xvfb == 0) {
    ::execlp("Xvfb", "Xvfb", display.c_str(), "-screen", "0", "1280x720x24", "-nolisten", "tcp", nullptr);
    ::_exit(127);
  }
  ::setenv("DISPLAY", display.c_str(), 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  pid_t studio = ::fork();
  if (studio == 0) {
    ::execl(FACEWARP_BINARY, FACEWARP_BINARY, "studio", scene.c_str(), "--size", "1280x720", "--probe", probe.c_str(),
            "--script", script.c_str(), nullptr);
    ::_exit(127);
  }
  auto cleanup = [&] {
    ::kill(studio, SIGTERM);
    ::waitpid(studio, nullptr, 0);
    ::kill(xvfb, SIGTERM);
    ::waitpid(xvfb, nullptr, 0);
  };
  nlohmann::json where;
  for (int attempt = 0; attempt < 100 && where.is_null(); ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    auto text = read_file(probe);
    if (text) where = nlohmann::json::parse(*text, nullptr, false);
    if (where.is_discarded() ||
        (!where.is_null() && (!where["markers"].contains("cheek_L") || where["handles"].size() != 2)))
      where = nullptr;
  }
  if (where.is_null()) {
    cleanup();
    FAIL() << "the studio did not come up in the X window";
  }
  auto xdotool = [&](const std::string& arguments) {
    ASSERT_EQ(run_command("xdotool " + arguments).exit_code, 0) << arguments;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  };
  // Drag the edge's first handle 20 pixels sideways: one set_edge_offset step.
  int hx = where["handles"][0][0].get<int>(), hy = where["handles"][0][1].get<int>();
  xdotool(fmt_move(hx, hy));
  xdotool("mousedown 1");
  for (int k = 1; k <= 4; ++k) xdotool(fmt_move(hx + 5 * k, hy));
  xdotool("mouseup 1");
  int x = where["markers"]["cheek_L"][0].get<int>(), y = where["markers"]["cheek_L"][1].get<int>();
  // Press on the marker, drag it 25 pixels down, release: one move_marker step.
  xdotool(fmt_move(x, y));
  xdotool("mousedown 1");
  for (int k = 1; k <= 5; ++k) xdotool(fmt_move(x, y + 5 * k));
  xdotool("mouseup 1");
  // Save with the shortcut, held over a few frames as a person's key press is.
  xdotool("keydown ctrl+s");
  xdotool("keyup ctrl+s");
  // The Binding tab, then its Bind button: the binding runs on its own thread behind a progress bar,
  // and the studio comes back bound.
  auto probe_now = [&] {
    auto text = read_file(probe);
    return text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
  };
  auto tab = where["buttons"]["tab Binding"];
  xdotool(fmt_move(tab[0].get<int>(), tab[1].get<int>()));
  xdotool("click 1");
  nlohmann::json state = probe_now();
  for (int attempt = 0; attempt < 20 && !(state.is_object() && state["buttons"].contains("Bind")); ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    state = probe_now();
  }
  ASSERT_TRUE(state.is_object() && state["buttons"].contains("Bind")) << "no Bind button after clicking the tab";
  xdotool(fmt_move(state["buttons"]["Bind"][0].get<int>(), state["buttons"]["Bind"][1].get<int>()));
  xdotool("click 1");
  bool bound = false;
  for (int attempt = 0; attempt < 50 && !bound; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    state = probe_now();
    bound = state.is_object() && state["bound"].get<bool>();
  }
  EXPECT_TRUE(bound) << "the studio did not finish binding";
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  cleanup();

  auto original = load_scene(test::source_dir() / "scenes/default.json");
  auto saved = load_scene(scene);
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  int m = saved->marker_index("cheek_L");
  ASSERT_GE(m, 0);
  ASSERT_TRUE(saved->markers[m].position.has_value());
  glm::dvec3 before = *original->markers[m].position, after = *saved->markers[m].position;
  EXPECT_LT(after.y, before.y - 0.3) << "the marker moved down the face";
  EXPECT_EQ(saved->markers.size(), original->markers.size());
  ASSERT_EQ(saved->edge_offsets.size(), 1u);
  std::set<std::string> ends{saved->edge_offsets[0].from, saved->edge_offsets[0].to};
  EXPECT_EQ(ends, (std::set<std::string>{"cheek_L", "cheekbone_L"}));
  EXPECT_GT(std::abs(saved->edge_offsets[0].along) + std::abs(saved->edge_offsets[0].across), 0.02);
}

}  // namespace
}  // namespace facewarp
