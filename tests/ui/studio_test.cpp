// The studio as riggers use it: a script drives the panels headless (EGL) and each panel's screenshot
// matches its reference (these are also the user guide's pictures, docs/images/studio), the steps of
// setting up a new face too; in a real X window (Xvfb), xdotool drags an edge-curve handle and a marker
// and saves, and the saved scene has both edits; then it clicks the Binding tab and Bind, and the
// studio comes back bound.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/scene.h"
#include "app/scene_wrinkles.h"
#include "app/studio_session.h"
#include "example_support.h"
#include "geometry/file_io.h"
#include "reference_images.h"
#include "test_support.h"
#include "ui/window_studio.h"

namespace facewarp {
namespace {

using test::run_command;

using test::copy_default_scene;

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
      shot("animation") + "show_panel {\"name\": \"Pieces\"}\n" + shot("pieces") + "save\n";
  ASSERT_TRUE(write_file_atomically(dir / "panels.txt", script).ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + scene.string() +
                            " --headless --size 1280x720 --script " + (dir / "panels.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"markers", "boundaries", "topology", "surface", "binding", "animation", "pieces"}) {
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

// Setting up a new face, the pictures of docs/studio.md's guide: the units prompt of a bare mesh, the
// landmark prompt, the template placed, a mouth loop drawn from nothing, the region inside the mask,
// a take attached with its name table.
TEST(Studio, NewFaceStepsMatchTheirReferenceScreenshots) {
  auto dir = test::temporary_dir();
  std::filesystem::copy_file(test::source_dir() / "scenes/default_head.obj", dir / "head.obj");
  std::filesystem::copy_file(test::source_dir() / "scenes/default_take.trc", dir / "take.trc");
  auto shipped = load_scene(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(shipped.ok()) << shipped.error().message;
  nlohmann::json landmarks = nlohmann::json::array();
  for (const auto& name : template_landmarks(*shipped)) {
    const glm::dvec3& p = *shipped->markers[shipped->marker_index(name)].position;
    landmarks.push_back({p.x, p.y, p.z});
  }
  auto shot = [&](const char* name) {
    return "screenshot {\"path\": \"" + (dir / (std::string(name) + ".png")).string() + "\"}\n";
  };
  std::string script = shot("setup_units") + "set_units {\"units\": \"cm\"}\nplace_landmarks\n" +
                       shot("setup_landmarks") + "place_template " + nlohmann::json({{"landmarks", landmarks}}).dump() +
                       "\nset_view {\"names\": true}\n" + shot("setup_template") +
                       "set_view {\"names\": false}\n"
                       "delete_boundary {\"name\": \"mouth\"}\n"
                       "add_boundary {\"name\": \"mouth\", \"kind\": \"mouth\", \"markers\": []}\n"
                       "draw_boundary {\"name\": \"mouth\"}\n";
  for (const char* marker : {"lip_corner_L", "lip_upper_L", "lip_upper", "lip_upper_R"})
    script += "insert_boundary_marker {\"boundary\": \"mouth\", \"marker\": \"" + std::string(marker) + "\"}\n";
  script += shot("setup_drawing");
  for (const char* marker : {"lip_corner_R", "lip_lower_R", "lip_lower", "lip_lower_L"})
    script += "insert_boundary_marker {\"boundary\": \"mouth\", \"marker\": \"" + std::string(marker) + "\"}\n";
  // A loop that crosses the mouth: the viewport shows the markers and the boundary it names in red.
  script +=
      "draw_boundary\nadd_boundary {\"name\": \"crossing\", \"kind\": \"eye\", \"markers\": "
      "[\"chin\", \"nose_tip\", \"cheek_L\"]}\n" +
      shot("setup_invalid") + "delete_boundary {\"name\": \"crossing\"}\n";
  script += "show_panel {\"name\": \"Setup\"}\nregion_from_mask\nset_view {\"region\": true}\n" + shot("setup_region") +
            "set_view {\"region\": false}\nattach_take {\"path\": \"take.trc\"}\n" +
            "show_panel {\"name\": \"Animation\"}\n" + shot("setup_take");
  ASSERT_TRUE(write_file_atomically(dir / "setup.txt", script).ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + (dir / "head.obj").string() +
                            " --headless --size 1280x720 --script " + (dir / "setup.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"setup_units", "setup_landmarks", "setup_template", "setup_drawing", "setup_invalid",
                           "setup_region", "setup_take"}) {
    SCOPED_TRACE(name);
    test::expect_png_matches_reference(
        dir / (std::string(name) + ".png"), test::source_dir() / "tests/ui/references" / (std::string(name) + ".png"),
        12, 0.01, {test::source_dir() / "docs/images/studio" / (std::string(name) + ".png")});
  }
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
      shot("compression") + "play {\"playing\": false, \"gpu\": false}\n" + shot("compression_cpu") + "save\n";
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
  // The same frame deformed on the CPU and uploaded (the scene's pieces move the mouth's interior).
  cv::Mat on_cpu = cv::imread((dir / "compression_cpu.png").string());
  ASSERT_FALSE(on_cpu.empty());
  cv::inRange(on_cpu, cv::Scalar(0, 0, 180), cv::Scalar(120, 255, 255), warm);
  EXPECT_GT(cv::countNonZero(warm), 200);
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

// A headless run whose script leaves unsaved edits says so and keeps them in the autosave file.
TEST(Studio, AHeadlessRunKeepsUnsavedEdits) {
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  ASSERT_TRUE(
      write_file_atomically(dir / "edit.txt", "rename_marker {\"name\": \"chin\", \"to\": \"chin_tip\"}\n").ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + scene.string() + " --headless --script " +
                            (dir / "edit.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("unsaved changes kept in " + (dir / "default.autosave.json").string()), std::string::npos)
      << r.output;
  auto kept = load_scene(dir / "default.autosave.json");
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_GE(kept->marker_index("chin_tip"), 0);
}

// SIGTERM stops a script between commands: the edits so far are kept, the run says so and fails.
TEST(Studio, ASignalStopsAScriptBetweenCommandsAndKeepsTheEdits) {
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  std::string script = "rename_marker {\"name\": \"chin\", \"to\": \"chin_tip\"}\n";
  for (int k = 0; k < 400; ++k)
    script += "screenshot {\"path\": \"" + (dir / fmt::format("shot_{}.png", k % 4)).string() + "\"}\n";
  ASSERT_TRUE(write_file_atomically(dir / "long.txt", script).ok());
  // The signal once the script is under way (its second screenshot written).
  test::Run r =
      run_command("bash -c '" + std::string(FACEWARP_BINARY) + " studio " + scene.string() + " --headless --script " +
                  (dir / "long.txt").string() + " & pid=$!; for i in $(seq 600); do [ -e " +
                  (dir / "shot_1.png").string() + " ] && break; sleep 0.1; done; kill -TERM $pid; wait $pid'");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stopped by a signal before this command"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unsaved changes kept in"), std::string::npos) << r.output;
  auto kept = load_scene(dir / "default.autosave.json");
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_GE(kept->marker_index("chin_tip"), 0);
}

// Leaving with edits that cannot be kept (the autosave's place taken by a folder) is a failure, said so;
// a bare mesh opened and left with no edit writes nothing beside it.
TEST(Studio, ALostAutosaveFailsAndNoEditWritesNothing) {
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  std::filesystem::create_directories(dir / "default.autosave.json");
  ASSERT_TRUE(
      write_file_atomically(dir / "edit.txt", "rename_marker {\"name\": \"chin\", \"to\": \"chin_tip\"}\n").ok());
  test::Run lost = run_command(std::string(FACEWARP_BINARY) + " studio " + scene.string() + " --headless --script " +
                               (dir / "edit.txt").string());
  EXPECT_NE(lost.exit_code, 0) << lost.output;
  EXPECT_NE(lost.output.find("unsaved changes could not be kept"), std::string::npos) << lost.output;

  auto bare = test::temporary_dir() / "bare";
  std::filesystem::create_directories(bare);
  std::filesystem::copy_file(test::source_dir() / "scenes/default_head.obj", bare / "head.obj");
  ASSERT_TRUE(write_file_atomically(bare / "look.txt", "show_panel {\"name\": \"Setup\"}\n").ok());
  test::Run looked = run_command(std::string(FACEWARP_BINARY) + " studio " + (bare / "head.obj").string() +
                                 " --headless --script " + (bare / "look.txt").string());
  ASSERT_EQ(looked.exit_code, 0) << looked.output;
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(bare)) files.insert(entry.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"head.obj", "look.txt"})) << looked.output;
}

// A scene with example shapes: the Animation panel's switch takes them off and on in the viewport, and
// the panel shows the frame's gate and weights (a panel that binds the scene mid-frame must not leave the
// viewport with a stale GPU scene). Playing the take binds the scene first: there is no bind in the script.
TEST(Studio, ExampleShapesSwitchInTheAnimationPanel) {
  auto dir = test::temporary_dir();
  test::write_example_scene(dir, 3, false);  // the examples are set in the studio
  auto shot = [&](const char* name) {
    return "screenshot {\"path\": \"" + (dir / (std::string(name) + ".png")).string() + "\"}\n";
  };
  const std::string script =
      "show_panel {\"name\": \"Animation\"}\nplay {\"playing\": false}\nset_frame {\"frame\": 6}\n"
      "set_view {\"markers\": false, \"performer\": false}\n" +
      shot("before") +
      "set_examples {\"meshes\": [\"examples\"]}\n"
      "set_view {\"markers\": false, \"performer\": false}\n" +
      shot("warm") + shot("on") + "set_deformer {\"deformer\": \"shell\", \"examples\": false}\n" + shot("off") +
      "set_deformer {\"deformer\": \"shell\", \"examples\": true}\nsave\n";
  ASSERT_TRUE(write_file_atomically(dir / "examples.txt", script).ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + (dir / "scene.json").string() +
                            " --headless --size 1280x720 --script " + (dir / "examples.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  cv::Mat on = cv::imread((dir / "on.png").string()), off = cv::imread((dir / "off.png").string());
  ASSERT_FALSE(on.empty() || off.empty());
  // The viewport (right of the panels): the sculpts' ripples come and go.
  const cv::Rect viewport(600, 100, 600, 500);
  cv::Mat difference, changed;
  cv::absdiff(on(viewport), off(viewport), difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  cv::threshold(difference, changed, 10, 255, cv::THRESH_BINARY);
  EXPECT_GT(cv::countNonZero(changed), 2000);
  // Before the examples were set the viewport was the deformer alone, as with them off.
  cv::Mat before = cv::imread((dir / "before.png").string());
  ASSERT_FALSE(before.empty());
  cv::absdiff(before(viewport), off(viewport), difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  cv::threshold(difference, changed, 10, 255, cv::THRESH_BINARY);
  EXPECT_LT(cv::countNonZero(changed), 50);
  auto saved = load_scene(dir / "scene.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->examples.meshes, std::vector<std::string>{"examples"});
}

// A gate the take never reaches is explained in the Animation panel; in a real window, fixing the gate
// there (starting from what leave-one-out chose) and applying it writes it into the scene.
TEST(Studio, ExampleGatesAreAdvisedAndFixedInTheAnimationPanel) {
  auto dir = test::temporary_dir();
  test::write_example_scene(dir, 3);
  const std::string shown = "play {\"playing\": false}\nset_frame {\"frame\": 6}\n";
  // With a ridge the examples never explain all of a frame, so a gate at 100 % stays shut.
  ASSERT_TRUE(write_file_atomically(dir / "shut.txt",
                                    "show_panel {\"name\": \"Animation\"}\n"
                                    "set_examples {\"meshes\": [\"examples\"], \"ridge\": 0.01, "
                                    "\"gate\": [1.0, 1.0]}\n" +
                                        shown)
                  .ok());
  test::Run r = run_command(std::string(FACEWARP_BINARY) + " studio " + (dir / "scene.json").string() +
                            " --headless --size 1280x720 --script " + (dir / "shut.txt").string() + " --probe " +
                            (dir / "shut.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto text = read_file(dir / "shut.json");
  ASSERT_TRUE(text.ok());
  const nlohmann::json shut = nlohmann::json::parse(*text);
  const std::string advice = shut["example_advice"].get<std::string>();
  EXPECT_NE(advice.find("Not applied on this frame"), std::string::npos) << advice;
  EXPECT_NE(advice.find("the gate opens from 100 %"), std::string::npos) << advice;
  EXPECT_EQ(shut["examples_in_use"]["gate"], nlohmann::json({1.0, 1.0}));

  FACEWARP_REQUIRE_WINDOW_TOOLS();
  std::filesystem::remove(dir / "scene.autosave.json");
  ASSERT_TRUE(write_file_atomically(dir / "open.txt", "show_panel {\"name\": \"Animation\"}\n" + shown).ok());
  test::WindowStudio studio({(dir / "scene.json").string(), "--script", (dir / "open.txt").string()},
                            dir / "probe.json");
  const nlohmann::json chosen =
      studio.wait_for([](const nlohmann::json& s) { return !s["examples_in_use"].is_null(); }, 30);
  ASSERT_FALSE(chosen.is_null()) << "the studio showed no example shapes";
  EXPECT_TRUE(chosen["example_advice"].get<std::string>().empty()) << "the chosen gate opens on a mixture";
  studio.click_button("Example settings");
  studio.click_button("fixed gate");
  studio.click_button("Apply settings");
  studio.key("ctrl+s");
  ASSERT_FALSE(studio.wait_for([](const nlohmann::json& s) { return !s["dirty"].get<bool>(); }).is_null())
      << "not saved: " << studio.probe()["message"];
  studio.stop();
  auto saved = load_scene(dir / "scene.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  ASSERT_TRUE(saved->examples.gate.has_value()) << "the gate was not fixed";
  for (int k = 0; k < 2; ++k)
    EXPECT_NEAR((*saved->examples.gate)[k], chosen["examples_in_use"]["gate"][k].get<double>(), 1e-6);
  EXPECT_FALSE(saved->examples.ridge.has_value());
  EXPECT_FALSE(saved->examples.inside_gate.has_value());
  EXPECT_EQ(saved->examples.meshes, std::vector<std::string>{"examples"});
}

// Real input in a real window: Xvfb, the studio, xdotool.
TEST(Studio, DraggingAMarkerInAWindowAndSavingIt) {
  FACEWARP_REQUIRE_WINDOW_TOOLS();
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  // The Surface panel with one control edge selected, so that its handles are in the viewport.
  auto script = dir / "select.txt";
  ASSERT_TRUE(write_file_atomically(script,
                                    "show_panel {\"name\": \"Surface\"}\n"
                                    "select_edge {\"from\": \"cheek_L\", \"to\": \"cheekbone_L\"}\n")
                  .ok());
  test::WindowStudio studio({scene.string(), "--script", script.string()}, dir / "probe.json");
  nlohmann::json where = studio.wait_for(
      [](const nlohmann::json& s) { return s["markers"].contains("cheek_L") && s["handles"].size() == 2; }, 20);
  ASSERT_FALSE(where.is_null()) << "the studio did not come up in the X window";
  // Drag the edge's first handle 20 pixels sideways: one set_edge_offset step.
  glm::dvec2 handle(where["handles"][0][0].get<double>(), where["handles"][0][1].get<double>());
  studio.drag({handle, handle + glm::dvec2(20.0, 0.0)}, 4);
  // Press on the marker, drag it 25 pixels down, release: one move_marker step.
  glm::dvec2 marker(where["markers"]["cheek_L"][0].get<double>(), where["markers"]["cheek_L"][1].get<double>());
  studio.drag({marker, marker + glm::dvec2(0.0, 25.0)}, 5);
  // Save with the shortcut.
  studio.key("ctrl+s");
  ASSERT_FALSE(studio.wait_for([](const nlohmann::json& s) { return !s["dirty"].get<bool>(); }).is_null())
      << "not saved: " << studio.probe()["message"];
  // The Binding tab, then its Bind button: the binding runs on its own thread behind a progress bar,
  // and the studio comes back bound.
  studio.click_button("tab Binding");
  studio.click_button("Bind");
  EXPECT_FALSE(studio.wait_for([](const nlohmann::json& s) { return s["bound"].get<bool>(); }, 30).is_null())
      << "the studio did not finish binding";
  studio.stop();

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

// SIGTERM to a studio with an unsaved edit (a marker dragged) keeps the edit in the autosave file.
TEST(Studio, SigtermKeepsUnsavedEdits) {
  FACEWARP_REQUIRE_WINDOW_TOOLS();
  auto dir = test::temporary_dir();
  auto scene = copy_default_scene(dir);
  test::WindowStudio studio({scene.string()}, dir / "probe.json");
  nlohmann::json where = studio.wait_for([](const nlohmann::json& s) { return s["markers"].contains("cheek_L"); }, 20);
  ASSERT_FALSE(where.is_null()) << "the studio did not come up in the X window";
  glm::dvec2 marker(where["markers"]["cheek_L"][0].get<double>(), where["markers"]["cheek_L"][1].get<double>());
  studio.drag({marker, marker + glm::dvec2(0.0, 25.0)}, 5);
  ASSERT_FALSE(studio.wait_for([](const nlohmann::json& s) { return s["dirty"].get<bool>(); }).is_null());
  studio.stop();  // SIGTERM
  auto kept = load_scene(dir / "default.autosave.json");
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  auto original = load_scene(scene);
  int m = kept->marker_index("cheek_L");
  EXPECT_LT(kept->markers[m].position->y, original->markers[m].position->y - 0.3);
}

}  // namespace
}  // namespace facewarp
