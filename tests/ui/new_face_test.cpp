// A new face set up from a bare mesh in a real X window (Xvfb), with only the mouse and keys, as a
// rigger would: import the mesh and confirm its units, place the marker template from landmark
// clicks, fix one marker, draw a boundary from nothing, paint the region, attach a take with its name
// table, bind, play and save. The saved scene deforms the head as the shipped default scene does. A
// second head, with its mouth closed, is cut open from the Setup panel.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/studio_session.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/openings.h"
#include "geometry/procedural_head.h"
#include "geometry/trc.h"
#include "test_support.h"
#include "ui/window_studio.h"

namespace facewarp {
namespace {

using json = nlohmann::json;
using test::WindowStudio;

struct Shipped {
  Scene scene;
  std::vector<glm::dvec3> markers;  // placed on the head
};

Shipped shipped_default() {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  if (!session) throw std::runtime_error(session.error().message);
  (*session)->update();
  return {(*session)->scene(), (*session)->marker_positions()};
}

// The default take as a Vicon export names its markers: a subject prefix and upper case.
std::filesystem::path vicon_take(const std::filesystem::path& dir) {
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  if (!take) throw std::runtime_error(take.error().message);
  for (auto& name : take->names) {
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::toupper(c); });
    name = "Actor01:" + name;
  }
  auto path = dir / "vicon_take.trc";
  if (auto saved = write_file_atomically(path, trc_text(*take)); !saved)
    throw std::runtime_error(saved.error().message);
  return path;
}

// The mesh of `scene` deformed at take frames 0, 36 (jaw open), 72 (smile) and 120 (blink).
std::vector<Mesh> deformed_frames(const std::filesystem::path& scene) {
  auto session = StudioSession::open(scene);
  if (!session) throw std::runtime_error(session.error().message);
  if (auto loaded = (*session)->load_animation(); !loaded) throw std::runtime_error(loaded.error().message);
  std::vector<Mesh> frames;
  for (int frame : {0, 36, 72, 120}) {
    (*session)->set_frame(frame);
    auto mesh = (*session)->deformed_mesh();
    if (!mesh) throw std::runtime_error(mesh.error().message);
    frames.push_back(std::move(*mesh));
  }
  return frames;
}

// Mean, 99.5th percentile and largest of distances.
struct Spread {
  double mean = 0.0, p995 = 0.0, max = 0.0;
};
Spread spread(std::vector<double> distances) {
  Spread result;
  if (distances.empty()) return result;
  std::sort(distances.begin(), distances.end());
  for (double d : distances) result.mean += d / static_cast<double>(distances.size());
  result.p995 = distances[static_cast<size_t>(0.995 * static_cast<double>(distances.size() - 1))];
  result.max = distances.back();
  return result;
}

// Clicks the template's landmarks where the shipped scene has them, one by one as the studio asks.
void click_landmarks(WindowStudio& studio, const Shipped& shipped) {
  json state = studio.wait_for([](const json& s) { return !s["landmark"].get<std::string>().empty(); });
  ASSERT_FALSE(state.is_null()) << "the studio did not ask for landmarks";
  for (int k = 0; k < 20 && !state["landmark"].get<std::string>().empty(); ++k) {
    std::string name = state["landmark"].get<std::string>();
    int m = shipped.scene.marker_index(name);
    ASSERT_GE(m, 0) << name;
    auto pixel = WindowStudio::screen(state, shipped.markers[m]);
    ASSERT_TRUE(pixel.has_value()) << name;
    studio.click(pixel->x, pixel->y);
    state = studio.wait_for([&](const json& s) { return s["landmark"].get<std::string>() != name; });
    ASSERT_FALSE(state.is_null()) << "the click on " << name << " was not taken";
  }
}

// The first steps of every new face: the units prompt confirmed with one click, then the template
// from its landmark clicks (Setup panel, the first tab).
void import_and_place_template(WindowStudio& studio, const Shipped& shipped) {
  ASSERT_FALSE(studio.wait_for_button("cm (guessed)", 30).is_null()) << "no units prompt";
  studio.click_button("cm (guessed)");
  studio.click_button("Place template");
  click_landmarks(studio, shipped);
}

TEST(NewFace, SetUpFromABareMeshWithTheMouseAndKeys) {
  FACEWARP_REQUIRE_WINDOW_TOOLS();
  auto dir = test::temporary_dir();
  std::filesystem::copy_file(test::source_dir() / "scenes/default_head.obj", dir / "head.obj");
  auto take = vicon_take(dir);
  Shipped shipped = shipped_default();
  WindowStudio studio({(dir / "head.obj").string()}, dir / "probe.json");

  // 1. and 2. Import (the units confirmed), the template from 9 landmark clicks.
  import_and_place_template(studio, shipped);
  json state = studio.wait_for([&](const json& s) { return s["markers"].size() == shipped.scene.markers.size(); });
  ASSERT_FALSE(state.is_null()) << "the template's markers did not appear";

  // 3. Fix one marker: the nose tip dragged onto the shipped scene's.
  {
    int m = shipped.scene.marker_index("nose_tip");
    glm::dvec2 from(state["markers"]["nose_tip"][0].get<double>(), state["markers"]["nose_tip"][1].get<double>());
    auto to = WindowStudio::screen(state, shipped.markers[m]);
    ASSERT_TRUE(to.has_value());
    // Through a point 30 pixels below, as a hand that overshoots.
    studio.drag({from, from + glm::dvec2(0.0, 30.0), *to}, 4);
  }

  // 4. The mouth boundary drawn from nothing: delete it, start a new mouth loop, click its markers, close.
  state = studio.wait_for_button("tab Boundaries");
  studio.click_button("tab Boundaries");
  state = studio.wait_for_button("header mouth");
  ASSERT_FALSE(state.is_null());
  studio.click_button("header mouth");
  state = studio.wait_for_button("Delete##mouth");
  ASSERT_FALSE(state.is_null());
  studio.click_button("Delete##mouth");
  state = studio.wait_for([](const json& s) { return !s["buttons"].contains("header mouth"); });
  studio.click_button("+ mouth");
  state = studio.wait_for([](const json& s) { return s["drawing"].get<std::string>() == "mouth"; });
  ASSERT_FALSE(state.is_null()) << "no drawing mode after + mouth";
  const BoundarySpec& mouth = *std::find_if(shipped.scene.boundaries.begin(), shipped.scene.boundaries.end(),
                                            [](const BoundarySpec& b) { return b.name == "mouth"; });
  std::vector<std::string> clicks = mouth.markers;
  clicks.push_back(mouth.markers.front());  // a click on the first marker closes the loop
  for (const auto& name : clicks) {
    state = studio.probe();
    studio.click(state["markers"][name][0].get<double>(), state["markers"][name][1].get<double>());
  }
  state = studio.wait_for([](const json& s) { return s["drawing"].get<std::string>().empty(); });
  ASSERT_FALSE(state.is_null()) << "the loop did not close";

  // 5. The region: the template brought the mesh inside its mask; one brush stroke adds the
  //    forehead's top back (Setup panel).
  studio.click_button("tab Setup");
  studio.click_button("paint");
  {
    int top = shipped.scene.marker_index("forehead_top");
    auto a = WindowStudio::screen(state, shipped.markers[top] + glm::dvec3(-1.5, 0.4, 0.0));
    auto b = WindowStudio::screen(state, shipped.markers[top] + glm::dvec3(1.5, 0.4, 0.0));
    ASSERT_TRUE(a && b);
    studio.drag({*a, *b}, 6);
  }

  // 6. The take: its file typed in the Animation panel, attached; the name table is matched.
  state = studio.wait_for_button("tab Animation");
  studio.click_button("tab Animation");
  state = studio.wait_for_button("take file");
  studio.click_button("take file");
  studio.type(take.string());
  state = studio.wait_for_button("Attach take");
  studio.click_button("Attach take");
  state = studio.wait_for([](const json& s) { return s["message"].get<std::string>().starts_with("take "); });
  ASSERT_FALSE(state.is_null()) << "the take was not attached: " << studio.probe()["message"];

  // 7. Bind, play, save.
  studio.click_button("tab Binding");
  state = studio.wait_for_button("Bind");
  studio.click_button("Bind");
  state = studio.wait_for([](const json& s) { return s["bound"].get<bool>(); }, 60);
  ASSERT_FALSE(state.is_null()) << "the studio did not bind: " << studio.probe()["message"];
  state = studio.play_with_space(5, 20);
  ASSERT_FALSE(state.is_null()) << "the take does not play: " << studio.probe().dump();
  studio.key("ctrl+s");
  state = studio.wait_for([](const json& s) { return !s["dirty"].get<bool>(); });
  ASSERT_FALSE(state.is_null()) << "not saved: " << studio.probe()["message"];
  std::fprintf(stderr, "new face set up with %d clicks, %d keys and %d typed characters (the take's path)\n",
               studio.clicks(), studio.keys(), studio.characters());
  EXPECT_LE(studio.clicks() + studio.keys(), 40);
  studio.stop();

  // The saved scene: the template's markers and boundaries, the region, the take with its name table.
  auto saved = load_scene(dir / "head.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->units, "cm");
  EXPECT_EQ(saved->markers.size(), shipped.scene.markers.size());
  EXPECT_EQ(saved->boundaries.size(), shipped.scene.boundaries.size());
  EXPECT_FALSE(saved->region.empty());
  // The stroke added vertices above the mask's top.
  {
    auto head = load_mesh(dir / "head.obj");
    ASSERT_TRUE(head.ok());
    auto in_region = region_mask(*saved, head->positions.size());
    double top = shipped.markers[shipped.scene.marker_index("forehead_top")].y;
    int above = 0;
    for (size_t v = 0; v < head->positions.size(); ++v) above += in_region[v] && head->positions[v].y > top + 0.2;
    EXPECT_GT(above, 5) << "the brush stroke added nothing";
  }
  EXPECT_EQ(saved->animation, "vicon_take.trc");
  EXPECT_EQ(saved->animation_options.names.size(), shipped.scene.markers.size());

  // It deforms the head as the shipped scene does. Vertices outside the region move rigidly in the
  // new scene and fade to rigid in the shipped one (whose region is every vertex): compared apart.
  auto ours = deformed_frames(dir / "head.json");
  auto theirs = deformed_frames(test::source_dir() / "scenes/default.json");
  auto region = region_mask(*saved, ours[0].positions.size());
  std::vector<double> inside, outside;
  for (size_t f = 0; f < ours.size(); ++f)
    for (size_t v = 0; v < ours[f].positions.size(); ++v)
      (region[v] ? inside : outside).push_back(glm::distance(ours[f].positions[v], theirs[f].positions[v]));
  Spread in = spread(inside), out = spread(outside);
  std::fprintf(stderr,
               "against the shipped scene, inside the region: mean %.4f cm, 99.5 %% within %.4f cm, max %.4f cm; "
               "outside: max %.4f cm\n",
               in.mean, in.p995, in.max, out.max);
  // The landmarks are clicked at whole pixels (about 0.03 cm on this head at this zoom), so the
  // markers, and with them the deformation, differ a little (measured: mean 0.025 cm, 99.5 % within
  // 0.1 cm). A few lip vertices inside the mouth, outside the surface's coverage, take their foot on
  // the other lip for markers this close to the shipped ones (max 0.49 cm): reported, not bounded.
  EXPECT_LT(in.mean, 0.04);  // cm, on a head 22 cm tall
  EXPECT_LT(in.p995, 0.15);
}

// A head whose mouth is closed (its lips one surface) is cut open from the Setup panel: the new mesh
// keeps every vertex in order, appends the copies, and has an opening inside the mouth loop.
TEST(NewFace, AClosedMouthIsCutOpenFromTheSetupPanel) {
  FACEWARP_REQUIRE_WINDOW_TOOLS();
  auto dir = test::temporary_dir();
  HeadOptions options;
  options.closed_mouth = true;
  Mesh closed = make_procedural_head(options).mesh;
  ASSERT_TRUE(save_obj(dir / "closed.obj", closed).ok());
  Shipped shipped = shipped_default();
  WindowStudio studio({(dir / "closed.obj").string()}, dir / "probe.json");
  import_and_place_template(studio, shipped);
  // The Setup panel finds the mouth closed and offers the cut.
  json state = studio.wait_for_button("Cut open mouth");
  ASSERT_FALSE(state.is_null()) << "the closed mouth was not detected";
  EXPECT_FALSE(state["buttons"].contains("Cut open eye_L"));  // the eyes are open
  studio.click_button("Cut open mouth");
  state = studio.wait_for([](const json& s) { return s["message"].get<std::string>().starts_with("cut boundary"); });
  ASSERT_FALSE(state.is_null()) << studio.probe()["message"];
  // The panel now finds the mouth open.
  state = studio.wait_for([](const json& s) { return !s["buttons"].contains("Cut open mouth"); });
  EXPECT_FALSE(state.is_null()) << "the cut mesh is still closed inside the mouth";
  studio.key("ctrl+s");
  state = studio.wait_for([](const json& s) { return !s["dirty"].get<bool>(); });
  ASSERT_FALSE(state.is_null()) << studio.probe()["message"];
  studio.stop();

  auto saved = load_scene(dir / "closed.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->mesh, "closed_open.obj");
  auto cut = load_mesh(dir / "closed_open.obj");
  auto imported = load_mesh(dir / "closed.obj");
  ASSERT_TRUE(cut.ok()) << cut.error().message;
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  ASSERT_GT(cut->positions.size(), imported->positions.size());
  for (size_t v = 0; v < imported->positions.size(); ++v) ASSERT_EQ(cut->positions[v], imported->positions[v]) << v;
  std::vector<glm::dvec3> loop;
  const BoundarySpec& mouth = *std::find_if(saved->boundaries.begin(), saved->boundaries.end(),
                                            [](const BoundarySpec& b) { return b.name == "mouth"; });
  for (const auto& name : mouth.markers) loop.push_back(shipped.markers[shipped.scene.marker_index(name)]);
  EXPECT_TRUE(opening_inside(*cut, loop).has_value());
  // The copies are in the region where their originals are.
  auto in_region = region_mask(*saved, cut->positions.size());
  int copies_bound = 0;
  for (size_t v = imported->positions.size(); v < cut->positions.size(); ++v) copies_bound += in_region[v];
  EXPECT_EQ(copies_bound, static_cast<int>(cut->positions.size() - imported->positions.size()));

  // Driven by the default take, the cut head opens its jaw as the shipped (open) head does: the lips
  // part (frame 36). Every face of the open head (the cut head's first faces; the fill follows them)
  // moves as there, corner by corner: a corner on the cut names the copy on one side.
  saved->animation = std::filesystem::absolute(test::source_dir() / "scenes/default_take.trc").string();
  ASSERT_TRUE(save_scene(*saved, dir / "closed_take.json").ok());
  auto ours = deformed_frames(dir / "closed_take.json");
  auto theirs = deformed_frames(test::source_dir() / "scenes/default.json");
  // The shipped head's face triangles come first, then its mouth interior's (which the closed head has not).
  const int face_vertices = shipped.scene.region.at(0)[1] + 1;
  size_t face_triangles = 0;
  while (face_triangles < theirs[1].triangles.size() &&
         std::max({theirs[1].triangles[face_triangles][0], theirs[1].triangles[face_triangles][1],
                   theirs[1].triangles[face_triangles][2]}) < face_vertices)
    ++face_triangles;
  ASSERT_GT(ours[1].triangles.size(), face_triangles);
  // Faces inside the region (the template's mask; the shipped scene fades to rigid beyond it).
  std::vector<double> corners;
  auto region = region_mask(*saved, ours[1].positions.size());
  for (size_t t = 0; t < face_triangles; ++t) {
    const auto& face = ours[1].triangles[t];
    if (!region[face[0]] || !region[face[1]] || !region[face[2]]) continue;
    for (int k = 0; k < 3; ++k)
      corners.push_back(
          glm::distance(ours[1].positions[ours[1].triangles[t][k]], theirs[1].positions[theirs[1].triangles[t][k]]));
  }
  Spread error = spread(corners);
  std::fprintf(stderr,
               "cut head against the shipped head, jaw open: mean %.4f cm, 99.5 %% within %.4f cm, max %.4f cm\n",
               error.mean, error.p995, error.max);
  // As above (measured: mean 0.03 cm, 99.5 % within 0.1 cm); a lip that stayed joined would be off by
  // the jaw's opening (0.5 cm and more) along the whole mouth.
  EXPECT_LT(error.mean, 0.05);
  EXPECT_LT(error.p995, 0.2);
}

}  // namespace
}  // namespace facewarp
