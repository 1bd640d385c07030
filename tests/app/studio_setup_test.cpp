// Setting up a new face in the studio's command layer, without a window: a bare mesh opens as a new
// scene with its units guessed; a template lands on the head from landmark clicks; a boundary drawn
// from nothing never invalidates the scene; the region is painted; a take is attached with its name
// table matched automatically; the title's unsaved mark follows undo back to the saved state.
#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/studio_session.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/procedural_head.h"
#include "geometry/trc.h"
#include "test_support.h"

namespace facewarp {
namespace {

using json = nlohmann::json;

// The default head written alone, in mm (×10), as a scanned head arrives: no scene, other units.
std::filesystem::path bare_head_mm(const std::filesystem::path& dir) {
  auto mesh = load_mesh(test::source_dir() / "scenes/default_head.obj");
  if (!mesh) throw std::runtime_error(mesh.error().message);
  for (auto& p : mesh->positions) p *= 10.0;
  auto path = dir / "scan.obj";
  if (auto saved = save_obj(path, *mesh); !saved) throw std::runtime_error(saved.error().message);
  return path;
}

Scene shipped_scene() {
  auto scene = load_scene(test::source_dir() / "scenes/default.json");
  if (!scene) throw std::runtime_error(scene.error().message);
  return *scene;
}

// Where the shipped scene's markers are on its mesh, ×10.
std::vector<glm::dvec3> shipped_markers_mm() {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  if (!session) throw std::runtime_error(session.error().message);
  (*session)->update();
  std::vector<glm::dvec3> positions = (*session)->marker_positions();
  for (auto& p : positions) p *= 10.0;
  return positions;
}

json landmark_clicks(const Scene& scene, const std::vector<glm::dvec3>& positions, double jitter = 0.0) {
  json points = json::array();
  int k = 0;
  for (const auto& name : template_landmarks(scene)) {
    glm::dvec3 p = positions[scene.marker_index(name)];
    // A person's clicks are a little off: alternate small offsets along the surface.
    p.x += (k % 2 ? jitter : -jitter);
    p.y += (k % 3 == 0 ? jitter : 0.0);
    ++k;
    points.push_back({p.x, p.y, p.z});
  }
  return points;
}

TEST(StudioSetup, ABareMeshOpensAsANewSceneWithItsUnitsGuessed) {
  auto dir = test::temporary_dir();
  auto session = StudioSession::open(bare_head_mm(dir));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  EXPECT_EQ(s.scene().path, dir / "scan.json");
  EXPECT_EQ(s.scene().mesh, "scan.obj");
  EXPECT_EQ(s.scene().units, "mm");
  EXPECT_EQ(s.mesh_check().units.unit, LengthUnit::mm);
  EXPECT_TRUE(s.units_unconfirmed());
  EXPECT_TRUE(s.dirty());  // never saved
  // but no edit made: leaving writes no autosave beside the mesh.
  EXPECT_FALSE(s.has_edits_to_keep());
  ASSERT_TRUE(s.autosave().ok());
  EXPECT_FALSE(std::filesystem::exists(s.autosave_path()));
  EXPECT_TRUE(s.scene().markers.empty());
  // The procedural head is four pieces (the face, the mouth's socket, two dental arches), without UV seams.
  ASSERT_EQ(s.mesh_check().pieces.size(), 4u);
  EXPECT_EQ(s.mesh_check().welded_duplicates, 0);
  s.update();
  EXPECT_FALSE(s.has_topology());
  ASSERT_TRUE(s.stage_error().has_value());
  EXPECT_NE(s.stage_error()->message.find("at least 3"), std::string::npos) << s.stage_error()->message;
  ASSERT_TRUE(s.run({"set_units", R"({"units": "mm"})"}).ok());
  EXPECT_FALSE(s.units_unconfirmed());
  EXPECT_FALSE(s.run({"set_units", R"({"units": "furlong"})"}).ok());
  // Opened with no edit there was nothing to keep; now there is.
  EXPECT_TRUE(s.has_edits_to_keep());
  // Saved, it is an ordinary scene file beside the mesh; what killed saves of it left goes (a live
  // process's temporary file stays: process 1 runs).
  ASSERT_TRUE(write_file_atomically(dir / "scan.json.tmp-999999999", "half").ok());
  ASSERT_TRUE(write_file_atomically(dir / "scan.json.tmp-1", "being written").ok());
  ASSERT_TRUE(s.run({"save", "{}"}).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "scan.json.tmp-999999999"));
  EXPECT_TRUE(std::filesystem::exists(dir / "scan.json.tmp-1"));
  EXPECT_FALSE(s.has_edits_to_keep());
  EXPECT_FALSE(s.dirty());
  auto saved = load_scene(dir / "scan.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->units, "mm");
}

TEST(StudioSetup, TheTemplateLandsOnANewHeadFromLandmarkClicks) {
  auto dir = test::temporary_dir();
  auto session = StudioSession::open(bare_head_mm(dir));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  Scene shipped = shipped_scene();
  std::vector<glm::dvec3> truth = shipped_markers_mm();
  ASSERT_EQ(template_landmarks(shipped).size(), 9u);
  // Clicks 1 mm off: every marker lands within a few mm of where the shipped scene has it, on the surface.
  json arguments = {{"landmarks", landmark_clicks(shipped, truth, 1.0)}};
  auto placed = s.run({"place_template", arguments.dump()});
  ASSERT_TRUE(placed.ok()) << placed.error().message;
  EXPECT_EQ(s.stack().history().size(), 1u);  // one undo step
  ASSERT_EQ(s.scene().markers.size(), shipped.markers.size());
  EXPECT_EQ(s.scene().boundaries, shipped.boundaries);
  // The region is the mesh inside the template's mask, in the same step.
  auto in_region = s.region();
  size_t bound = static_cast<size_t>(std::count(in_region.begin(), in_region.end(), true));
  EXPECT_GT(bound, in_region.size() / 4);
  EXPECT_LT(bound, in_region.size());
  s.update();
  ASSERT_EQ(s.marker_positions().size(), truth.size());
  double worst = 0.0, sum = 0.0;
  for (size_t m = 0; m < truth.size(); ++m) {
    double d = glm::distance(s.marker_positions()[m], truth[m]);
    worst = std::max(worst, d);
    sum += d;
  }
  EXPECT_LT(sum / static_cast<double>(truth.size()), 1.5) << *placed;  // mm; the head is ~250 mm tall
  EXPECT_LT(worst, 4.0) << *placed;
  EXPECT_TRUE(s.has_topology()) << (s.stage_error() ? s.stage_error()->message : "");
  // The markers to review, farthest from the surface (before projection) first.
  const auto& review = s.template_review();
  ASSERT_EQ(review.size(), shipped.markers.size());
  for (size_t k = 1; k < review.size(); ++k) EXPECT_GE(review[k - 1].second, review[k].second);
  EXPECT_GT(review.front().second, 0.0);
  // Exact clicks reproduce the layout exactly (a pure similarity: scale 10).
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  ASSERT_TRUE(s.run({"place_template", json({{"landmarks", landmark_clicks(shipped, truth)}}).dump()}).ok());
  s.update();
  for (size_t m = 0; m < truth.size(); ++m)
    EXPECT_LT(glm::distance(s.marker_positions()[m], truth[m]), 1e-3) << shipped.markers[m].name;
  // Wrong count of clicks: the error lists what is needed.
  auto wrong = s.run({"place_template", R"({"landmarks": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]})"});
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("eye_outer_R"), std::string::npos) << wrong.error().message;
}

// A head modelled at no standard scale (the procedural head ×34.48: 86 units tall, 8.6 cm if mm, 86 cm if
// cm): the Units prompt says no unit fits; the template's landmarks make one mesh unit 0.29 cm, in the
// same undo step, and a take in mm then drives it at the right size.
TEST(StudioSetup, AHeadAtNoStandardScaleGetsItsUnitFromTheLandmarks) {
  auto dir = test::temporary_dir();
  auto mesh = load_mesh(test::source_dir() / "scenes/default_head.obj");
  ASSERT_TRUE(mesh.ok());
  const double per_cm = 1.0 / 0.29;
  for (auto& p : mesh->positions) p *= per_cm;
  ASSERT_TRUE(save_obj(dir / "bust.obj", *mesh).ok());
  auto session = StudioSession::open(dir / "bust.obj");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  EXPECT_FALSE(s.mesh_check().units.plausible) << s.mesh_check().units.explanation;
  ASSERT_TRUE(s.run({"set_units", R"({"units": "cm"})"}).ok());
  Scene shipped = shipped_scene();
  std::vector<glm::dvec3> truth = shipped_markers_mm();
  for (auto& p : truth) p *= per_cm / 10.0;
  auto placed = s.run({"place_template", json({{"landmarks", landmark_clicks(shipped, truth)}}).dump()});
  ASSERT_TRUE(placed.ok()) << placed.error().message;
  EXPECT_EQ(s.scene().units, "0.29 cm") << *placed;
  EXPECT_NE(placed->find("one mesh unit 0.29 cm"), std::string::npos) << *placed;
  EXPECT_EQ(s.stack().history().size(), 2u);  // set_units, then the placement with its unit
  // A take in mm: its markers 2.9 mm apart are one mesh unit apart.
  auto scale = unit_scale("mm", s.scene().units);
  ASSERT_TRUE(scale.ok());
  EXPECT_NEAR(*scale * 2.9, 1.0, 1e-12);
  // Saved and read back, the unit is the scene's.
  ASSERT_TRUE(s.run({"save", "{}"}).ok());
  auto saved = load_scene(dir / "bust.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->units, "0.29 cm");
  // The scale given by hand instead: set_units with a factor, and the head's size left alone after.
  ASSERT_TRUE(s.run({"set_units", R"({"units": "cm", "scale": 0.3})"}).ok());
  EXPECT_EQ(s.scene().units, "0.3 cm");
  EXPECT_FALSE(s.run({"set_units", R"({"units": "cm", "scale": -1})"}).ok());
  EXPECT_FALSE(s.run({"set_units", R"({"units": "0.3 cm", "scale": 2})"}).ok());
  // On a head of a person's size in a confirmed unit, landmarks that disagree are only pointed out.
  auto normal = StudioSession::open(bare_head_mm(dir));
  ASSERT_TRUE(normal.ok());
  ASSERT_TRUE((*normal)->run({"set_units", R"({"units": "cm"})"}).ok());
  std::vector<glm::dvec3> mm = shipped_markers_mm();
  auto told = (*normal)->run({"place_template", json({{"landmarks", landmark_clicks(shipped, mm)}}).dump()});
  ASSERT_TRUE(told.ok()) << told.error().message;
  EXPECT_EQ((*normal)->scene().units, "cm");
  EXPECT_NE(told->find("one mesh unit 0.1 cm, not 1 cm"), std::string::npos) << *told;
}

// A command refuses what the scene reader would refuse with this mesh, with the reader's message, and
// changes nothing: the scene saved after it always opens.
TEST(StudioSetup, CommandsRefuseWhatTheSceneWouldNotOpenWith) {
  auto dir = test::temporary_dir();
  auto session = StudioSession::open(test::copy_default_scene(dir));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  const Scene before = s.scene();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"(move_marker {"name": "chin", "vertex": 99999999})", "vertex 99999999 is out of range (the mesh has"},
      {R"(move_marker {"name": "chin", "position": [1e8, 0, 0]})", "is too far from the mesh"},
      {R"(set_mesh {"path": "missing.obj"})", "missing.obj: cannot open"},
      {R"(set_region {"vertices": [99999999]})", "region: vertex 99999999 is out of range"}};
  for (const auto& [line, message] : cases) {
    const size_t space = line.find(' ');
    auto ran = s.run({line.substr(0, space), line.substr(space + 1)});
    ASSERT_FALSE(ran.ok()) << line;
    EXPECT_NE(ran.error().message.find(message), std::string::npos) << line << ": " << ran.error().message;
    EXPECT_EQ(ran.error().message.rfind(line.substr(0, space) + ": ", 0), 0u) << ran.error().message;
    EXPECT_TRUE(s.scene() == before) << line;
  }
  EXPECT_FALSE(s.stack().can_undo());
  // What is right still runs, and the scene saved opens.
  ASSERT_TRUE(s.run({"move_marker", R"({"name": "chin", "vertex": 10})"}).ok());
  ASSERT_TRUE(s.run({"save", "{}"}).ok());
  EXPECT_TRUE(StudioSession::open(dir / "default.json").ok());
  // The reader's side: a scene file with a region vertex the mesh lacks is refused by name.
  Scene broken = s.scene();
  broken.region = {{0, 99999999}};
  ASSERT_TRUE(save_scene(broken, dir / "broken.json").ok());
  auto reopened = StudioSession::open(dir / "broken.json");
  ASSERT_TRUE(reopened.ok());
  (*reopened)->update();
  ASSERT_TRUE((*reopened)->stage_error().has_value());
  EXPECT_NE((*reopened)->stage_error()->message.find("region: vertex 99999999 is out of range"), std::string::npos)
      << (*reopened)->stage_error()->message;
}

TEST(StudioSetup, ABoundaryDrawnFromNothingNeverInvalidatesTheScene) {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  ASSERT_TRUE(s.run({"delete_boundary", R"({"name": "mouth"})"}).ok());
  ASSERT_TRUE(s.run({"add_boundary", R"({"name": "mouth", "kind": "mouth", "markers": []})"}).ok());
  const char* loop[] = {"lip_corner_L", "lip_upper_L", "lip_upper", "lip_upper_R",
                        "lip_corner_R", "lip_lower_R", "lip_lower", "lip_lower_L"};
  for (int k = 0; k < 8; ++k) {
    s.update();
    // Markers stay placed and the topology stays built while the loop is short.
    EXPECT_EQ(s.marker_positions().size(), s.scene().markers.size());
    if (k < 3) {
      EXPECT_TRUE(s.has_topology()) << k << ": " << (s.stage_error() ? s.stage_error()->message : "");
      ASSERT_EQ(s.notes().size(), 1u);
      EXPECT_NE(s.notes()[0].find("'mouth'"), std::string::npos);
    }
    ASSERT_TRUE(s.run({"insert_boundary_marker", json({{"boundary", "mouth"}, {"marker", loop[k]}}).dump()}).ok());
  }
  s.update();
  EXPECT_TRUE(s.notes().empty());
  EXPECT_TRUE(s.has_topology()) << (s.stage_error() ? s.stage_error()->message : "");
  // Redrawn, the mouth is the shipped one up to where the loop starts.
  Scene shipped = shipped_scene();
  const auto& drawn = s.scene().boundaries.back().markers;
  const auto& original = std::find_if(shipped.boundaries.begin(), shipped.boundaries.end(), [](const BoundarySpec& b) {
                           return b.name == "mouth";
                         })->markers;
  ASSERT_EQ(drawn.size(), original.size());
  auto start = std::find(original.begin(), original.end(), drawn[0]);
  ASSERT_NE(start, original.end());
  std::vector<std::string> rotated(start, original.end());
  rotated.insert(rotated.end(), original.begin(), start);
  std::vector<std::string> reversed(rotated.rbegin(), rotated.rend());
  std::rotate(reversed.begin(), reversed.end() - 1, reversed.end());
  EXPECT_TRUE(drawn == rotated || drawn == reversed);
}

TEST(StudioSetup, TheUnsavedMarkClearsWhenUndoReturnsToTheSavedState) {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  EXPECT_FALSE(s.dirty());
  ASSERT_TRUE(s.run({"rename_marker", R"({"name": "chin", "to": "chin_point"})"}).ok());
  EXPECT_TRUE(s.dirty());
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  EXPECT_FALSE(s.dirty());
  ASSERT_TRUE(s.run({"redo", "{}"}).ok());
  EXPECT_TRUE(s.dirty());
}

TEST(StudioSetup, TheRegionIsPaintedAndDefaultsToTheMask) {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  size_t n = s.pipeline().mesh.positions.size();
  auto count = [&] {
    auto in = s.region();
    return static_cast<size_t>(std::count(in.begin(), in.end(), true));
  };
  size_t face = 0;  // the shipped region: the face, without the mouth's interior
  for (const auto& range : s.scene().region) face += static_cast<size_t>(range[1] - range[0] + 1);
  EXPECT_EQ(count(), face);
  EXPECT_LT(face, n);
  auto masked = s.run({"region_from_mask", "{}"});
  ASSERT_TRUE(masked.ok()) << masked.error().message;
  size_t inside = count();
  EXPECT_GT(inside, n / 4);
  EXPECT_LT(inside, face);
  for (int v = static_cast<int>(face); v < static_cast<int>(n); ++v) EXPECT_FALSE(s.region()[v]) << v;  // interior
  // The chin's vertices are inside the mask; a vertex at the back of the head is not.
  s.update();
  glm::dvec3 chin = s.marker_positions()[s.scene().marker_index("chin")];
  std::vector<int> near_chin = s.vertices_near(chin, 0.5);
  ASSERT_FALSE(near_chin.empty());
  for (int v : near_chin) EXPECT_TRUE(s.region()[v]) << v;
  // A stroke removes vertices around the chin, as one undo step; undo brings them back.
  size_t steps = s.stack().history().size();
  ASSERT_TRUE(
      s.run({"paint", json({{"centre", {chin.x, chin.y, chin.z}}, {"radius", 1.0}, {"remove", true}}).dump()}).ok());
  EXPECT_EQ(s.stack().history().size(), steps + 1);
  for (int v : near_chin) EXPECT_FALSE(s.region()[v]) << v;
  EXPECT_LT(count(), inside);
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  EXPECT_EQ(count(), inside);
  // The painted region is a vertex set in the saved scene (ranges of indices).
  Scene reread = *parse_scene(scene_json(s.scene()), s.scene().path);
  EXPECT_EQ(reread.region, s.scene().region);
  EXPECT_FALSE(s.run({"paint", R"({"centre": [0, 0, 0], "radius": -1})"}).ok());
}

TEST(StudioSetup, ATakeIsAttachedWithItsNameTableMatched) {
  auto dir = test::temporary_dir();
  for (const char* file : {"default.json", "default_head.obj"})
    std::filesystem::copy_file(test::source_dir() / "scenes" / file, dir / file);
  // The default take as a Vicon export names it: subject prefix, upper case.
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok()) << take.error().message;
  MarkerTake renamed = *take;
  for (auto& name : renamed.names) {
    std::string upper = name;
    std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return std::toupper(c); });
    name = "Actor01:" + upper;
  }
  ASSERT_TRUE(write_file_atomically(dir / "vicon.trc", trc_text(renamed)).ok());
  auto session = StudioSession::open(dir / "default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  auto attached = s.run({"attach_take", R"({"path": "vicon.trc"})"});
  ASSERT_TRUE(attached.ok()) << attached.error().message;
  EXPECT_EQ(s.scene().animation, "vicon.trc");
  EXPECT_EQ(s.scene().animation_options.names.size(), take->names.size()) << *attached;
  EXPECT_EQ(attached->find("warning"), std::string::npos) << *attached;
  ASSERT_TRUE(s.animation().has_value());
  // It drives the scene exactly as the original take does.
  s.set_frame(40);
  std::vector<glm::dvec3> driven = s.frame_markers();
  auto reference = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(reference.ok());
  ASSERT_TRUE((*reference)->load_animation().ok());
  (*reference)->set_frame(40);
  std::vector<glm::dvec3> expected = (*reference)->frame_markers();
  ASSERT_EQ(driven.size(), expected.size());
  for (size_t m = 0; m < driven.size(); ++m) EXPECT_LT(glm::distance(driven[m], expected[m]), 1e-4) << m;
  // Stabilisation and retargeting switched on from the same command.
  ASSERT_TRUE(s.run({"attach_take", R"({"path": "vicon.trc", "stabilise": true, "retarget": true})"}).ok());
  EXPECT_TRUE(s.scene().animation_options.stabilise.has_value());
  EXPECT_TRUE(s.scene().animation_options.retarget.has_value());
  // A take whose units disagree with the mesh's (the mesh declared in m) is pointed out.
  ASSERT_TRUE(s.run({"set_units", R"({"units": "m"})"}).ok());
  auto mismatched = s.run({"attach_take", R"({"path": "vicon.trc", "stabilise": false, "retarget": false})"});
  ASSERT_TRUE(mismatched.ok()) << mismatched.error().message;
  EXPECT_NE(mismatched->find("warning"), std::string::npos) << *mismatched;
  EXPECT_FALSE(s.run({"attach_take", R"({"path": "take.mov"})"}).ok());
}

// A take whose markers have names of their own (T01 …) and one marker where the scene has none: paired by
// place with every scene marker it was made from, the stray one listed and then added where it is; the
// table saved to a file of its own, named by the scene, and kept for another take of the same markers.
TEST(StudioSetup, ATakeOfOtherNamesIsPairedByPlaceAndItsStrayMarkerAdded) {
  auto dir = test::temporary_dir();
  for (const char* file : {"default.json", "default_head.obj"})
    std::filesystem::copy_file(test::source_dir() / "scenes" / file, dir / file);
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok()) << take.error().message;
  auto session = StudioSession::open(dir / "default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  s.update();
  // The scene marker farthest from its neighbours leaves the scene; the take keeps it.
  const std::vector<glm::dvec3> rest = s.marker_positions();
  size_t loneliest = 0;
  double farthest = 0.0;
  for (size_t a = 0; a < rest.size(); ++a) {
    double nearest = INFINITY;
    for (size_t b = 0; b < rest.size(); ++b)
      if (a != b) nearest = std::min(nearest, glm::distance(rest[a], rest[b]));
    if (nearest > farthest && s.scene().markers[a].name.rfind("mask_", 0) != 0) {
      farthest = nearest;
      loneliest = a;
    }
  }
  const std::string stray = s.scene().markers[loneliest].name;
  ASSERT_TRUE(s.run({"delete_marker", json({{"name", stray}}).dump()}).ok());
  std::map<std::string, std::string> truth;  // take name → scene marker
  for (size_t m = 0; m < take->names.size(); ++m) {
    const std::string renamed = fmt::format("T{:02}", m + 1);
    truth[renamed] = take->names[m];
    take->names[m] = renamed;
  }
  ASSERT_TRUE(write_file_atomically(dir / "other.trc", trc_text(*take)).ok());
  auto attached = s.run({"attach_take", R"({"path": "other.trc"})"});
  ASSERT_TRUE(attached.ok()) << attached.error().message;
  EXPECT_NE(attached->find("by place"), std::string::npos) << *attached;
  ASSERT_TRUE(s.take_match().has_value());
  std::string stray_take;
  for (const auto& row : s.take_match()->rows) {
    if (truth[row.take] == stray) {
      stray_take = row.take;
      EXPECT_TRUE(row.scene.empty()) << row.take << " paired with " << row.scene;
    } else {
      EXPECT_EQ(row.scene, truth[row.take]) << row.take;
      EXPECT_LT(row.distance, 1e-6) << row.take;  // the same layout: the alignment is exact
    }
  }
  EXPECT_NE(attached->find(stray_take + " ("), std::string::npos) << *attached;  // listed, with its distance
  // The mapping editor's rows are there too, distances and all.
  auto rows = s.take_table();
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  EXPECT_EQ(rows->size(), take->names.size());
  // Added where it is: on the surface, where the deleted marker was.
  auto added = s.run({"add_take_markers", ""});
  ASSERT_TRUE(added.ok()) << added.error().message;
  EXPECT_NE(added->find(stray_take), std::string::npos) << *added;
  s.update();
  const int at = s.scene().marker_index(stray_take);
  ASSERT_GE(at, 0);
  EXPECT_LT(glm::distance(s.marker_positions()[static_cast<size_t>(at)], rest[loneliest]), 1e-3);
  ASSERT_TRUE(s.animation().has_value());
  EXPECT_TRUE(s.animation()->unused.empty());
  // One undo step takes it back out.
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  EXPECT_LT(s.scene().marker_index(stray_take), 0);
  ASSERT_TRUE(s.run({"redo", "{}"}).ok());

  // The table in a file of its own: the scene names it, and reads it back.
  auto saved = s.run({"save_name_table", R"({"path": "default.names.json"})"});
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(s.scene().animation_options.names_file, "default.names.json");
  ASSERT_TRUE(s.run({"save", "{}"}).ok());
  auto reread = load_scene(dir / "default.json");
  ASSERT_TRUE(reread.ok()) << reread.error().message;
  EXPECT_EQ(reread->animation_options.names_file, "default.names.json");
  EXPECT_EQ(reread->animation_options.names, s.scene().animation_options.names);
  // Another take of the same marker set keeps the file's table.
  std::filesystem::copy_file(dir / "other.trc", dir / "other_again.trc");
  ASSERT_TRUE(s.run({"attach_take", R"({"path": "other_again.trc"})"}).ok());
  EXPECT_EQ(s.scene().animation_options.names_file, "default.names.json");
  // A broken table file is refused with its line.
  ASSERT_TRUE(write_file_atomically(dir / "broken.names.json", "{\n  \"T01\": 3\n}\n").ok());
  auto broken = s.run({"set_animation", R"({"trc": "other.trc", "names": "broken.names.json"})"});
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.error().message.find("broken.names.json:2"), std::string::npos) << broken.error().message;
}

// An object and its one material name the same vertices: the Pieces panel lists them on one line
// (MeshCheck::group_sets), while an object over two materials stays a line of its own.
TEST(StudioSetup, NamesOfTheSameVerticesAreListedTogether) {
  auto dir = test::temporary_dir();
  auto mesh = load_mesh(test::source_dir() / "scenes/default_head.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  auto polygons_of = [&](const std::string& name) {
    for (const FaceGroup& group : mesh->face_groups)
      if (group.name == name) return group.polygons;
    ADD_FAILURE() << "no group " << name;
    return std::vector<int>{};
  };
  std::vector<int> teeth = polygons_of("upper_teeth"), lower = polygons_of("lower_teeth");
  teeth.insert(teeth.end(), lower.begin(), lower.end());
  std::sort(teeth.begin(), teeth.end());
  mesh->face_groups.push_back({FaceGroup::Kind::object, "Skin", polygons_of("face")});
  mesh->face_groups.push_back({FaceGroup::Kind::object, "Teeth", teeth});
  ASSERT_TRUE(save_obj(dir / "named.obj", *mesh).ok());
  auto session = StudioSession::open(dir / "named.obj");
  ASSERT_TRUE(session.ok()) << session.error().message;
  const MeshCheck& check = (*session)->mesh_check();
  std::set<std::set<std::string>> sets;
  for (const auto& set : check.group_sets) {
    std::set<std::string> names;
    for (int g : set) names.insert(check.groups[g].name);
    sets.insert(names);
  }
  const std::set<std::set<std::string>> expected = {
      {"Skin", "face"}, {"Teeth"}, {"mouth_socket"}, {"upper_teeth"}, {"lower_teeth"}};
  EXPECT_EQ(sets, expected);
}

// A head split along its midline into two pieces, as UV seams split scanned heads (the vertices on
// the seam duplicated, with other texture coordinates on one side), binds and deforms exactly as the
// whole head: the seam is welded for binding, and the output keeps every file vertex.
TEST(StudioSetup, UvSeamsAreWeldedForBinding) {
  auto dir = test::temporary_dir();
  auto whole = load_mesh(test::source_dir() / "scenes/default_head.obj");
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  Mesh split = *whole;
  Scene scene = shipped_scene();
  const int face = scene.region.at(0)[1] + 1;  // the face's vertices come first, then the mouth's interior
  // The lips' midline vertices stay whole: the socket's rim lies on them with the same texture
  // coordinates, and a seam there would join the socket to the face.
  auto on_rim = [&](const glm::dvec3& p) {
    for (size_t v = static_cast<size_t>(face); v < whole->positions.size(); ++v)
      if (glm::distance(whole->positions[v], p) < 1e-9) return true;
    return false;
  };
  std::map<int, int> copy_of;
  for (size_t t = 0; t < split.triangles.size(); ++t) {
    const auto& corners = split.triangles[t];
    if (std::max({corners[0], corners[1], corners[2]}) >= face) continue;  // the face's seam only
    glm::dvec3 centre(0.0);
    for (int v : split.triangles[t]) centre += split.positions[v] / 3.0;
    if (centre.x >= 0.0) continue;
    for (int k = 0; k < 3; ++k) {
      int& v = split.triangles[t][k];
      if (std::abs(split.positions[v].x) > 1e-9 || on_rim(split.positions[v])) continue;
      auto [found, added] = copy_of.emplace(v, static_cast<int>(split.positions.size()));
      if (added) split.positions.push_back(split.positions[v]);
      v = found->second;
      split.corner_uvs[3 * t + k] += glm::dvec2(0.5, 0.0);
    }
  }
  ASSERT_GT(copy_of.size(), 20u);
  ASSERT_TRUE(save_obj(dir / "split.obj", split).ok());
  ASSERT_TRUE(save_obj(dir / "whole.obj", *whole).ok());
  std::filesystem::copy_file(test::source_dir() / "scenes/default_take.trc", dir / "default_take.trc");
  for (const char* name : {"whole", "split"}) {
    Scene saved = scene;
    saved.mesh = std::string(name) + ".obj";
    if (saved.mesh == "split.obj")  // the seam's copies are face too
      saved.region.push_back({static_cast<int>(whole->positions.size()), static_cast<int>(split.positions.size()) - 1});
    ASSERT_TRUE(save_scene(saved, dir / (std::string(name) + ".json")).ok());
  }
  auto deformed = [&](const char* name) {
    auto session = StudioSession::open(dir / (std::string(name) + ".json"));
    if (!session) throw std::runtime_error(session.error().message);
    if (auto loaded = (*session)->load_animation(); !loaded) throw std::runtime_error(loaded.error().message);
    (*session)->set_frame(36);  // the jaw open
    auto mesh = (*session)->deformed_mesh();
    if (!mesh) throw std::runtime_error(mesh.error().message);
    EXPECT_EQ((*session)->mesh_check().pieces.size(), 4u) << name;
    return *mesh;
  };
  Mesh ours = deformed("split"), theirs = deformed("whole");
  ASSERT_EQ(ours.positions.size(), split.positions.size());
  double worst = 0.0;
  for (size_t v = 0; v < theirs.positions.size(); ++v)
    worst = std::max(worst, glm::distance(ours.positions[v], theirs.positions[v]));
  for (const auto& [original, copy] : copy_of)
    worst = std::max(worst, glm::distance(ours.positions[copy], theirs.positions[original]));
  EXPECT_LT(worst, 1e-9);
}

// A closed mouth is cut open from the command line: the scene then uses MESH_open.obj, whose first
// vertices are the mesh's; a second run finds nothing to cut.
TEST(StudioSetup, CutOpeningsOpensAClosedMouthFromTheCommandLine) {
  auto dir = test::temporary_dir();
  HeadOptions closed_mouth;
  closed_mouth.closed_mouth = true;
  Mesh closed = make_procedural_head(closed_mouth).mesh;
  ASSERT_TRUE(save_obj(dir / "closed.obj", closed).ok());
  Scene scene = shipped_scene();  // its markers and boundaries; the closed head has no mouth interior
  scene.region.clear();
  scene.motions.clear();
  scene.pieces.clear();
  scene.mesh = "closed.obj";
  scene.animation.clear();
  ASSERT_TRUE(save_scene(scene, dir / "closed.json").ok());
  // From the scene's folder, by a relative path, as a user types it.
  test::Run first =
      test::run_command("cd " + test::quoted(dir) + " && " + FACEWARP_BINARY + " cut-openings closed.json");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("cut boundary 'mouth' open"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("boundary 'eye_L': the mesh is open inside"), std::string::npos) << first.output;
  auto saved = load_scene(dir / "closed.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_EQ(saved->mesh, "closed_open.obj");
  auto imported = load_mesh(dir / "closed.obj"), cut = load_mesh(dir / "closed_open.obj");
  ASSERT_TRUE(imported.ok() && cut.ok());
  ASSERT_GT(cut->positions.size(), imported->positions.size());
  for (size_t v = 0; v < imported->positions.size(); ++v) ASSERT_EQ(cut->positions[v], imported->positions[v]) << v;
  // The scene's region (every vertex here) is kept; an explicit region would gain the copies.
  EXPECT_EQ(saved->region, scene.region);
  test::Run second = test::run("cut-openings " + (dir / "closed.json").string());
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("nothing to cut"), std::string::npos) << second.output;
  test::Run missing = test::run("cut-openings " + (dir / "nowhere.json").string());
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("nowhere.json"), std::string::npos) << missing.output;
}

// The mirror plane that mirror placement uses is the mesh's own (x = 0 for the procedural head), and
// a template can be any scene file.
TEST(StudioSetup, TheMirrorPlaneIsTheMeshsAndTheTemplateAnyScene) {
  auto dir = test::temporary_dir();
  auto session = StudioSession::open(bare_head_mm(dir));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  const SymmetryPlane& plane = s.symmetry_plane();
  EXPECT_GT(plane.normal.x, 0.9999);
  EXPECT_LT(std::abs(plane.point.x), 1e-2);  // mm, on a head 250 mm tall
  Scene shipped = shipped_scene();
  json arguments = {{"landmarks", landmark_clicks(shipped, shipped_markers_mm())},
                    {"template", (test::source_dir() / "scenes/default.json").string()}};
  auto placed = s.run({"place_template", arguments.dump()});
  ASSERT_TRUE(placed.ok()) << placed.error().message;
  EXPECT_NE(placed->find("default.json"), std::string::npos) << *placed;
  EXPECT_EQ(s.scene().markers.size(), shipped.markers.size());
}

// A marker far off the mesh in a scene file (distances overflow, no triangle is found) is an error
// naming the marker, in the studio's session and on the command line, never a crash.
TEST(StudioSetup, AMarkerFarOffTheMeshIsAnErrorNamingIt) {
  auto dir = test::temporary_dir();
  std::filesystem::copy_file(test::source_dir() / "scenes/default_head.obj", dir / "default_head.obj");
  Scene scene = shipped_scene();
  scene.animation.clear();
  scene.markers[scene.marker_index("chin")].position = glm::dvec3(1e160, 0.0, 0.0);
  ASSERT_TRUE(save_scene(scene, dir / "far.json").ok());
  auto session = StudioSession::open(dir / "far.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  (*session)->update();
  ASSERT_TRUE((*session)->marker_error().has_value());
  EXPECT_NE((*session)->marker_error()->message.find("marker 'chin'"), std::string::npos)
      << (*session)->marker_error()->message;
  EXPECT_FALSE((*session)->has_topology());
  test::Run topology = test::run("topology " + (dir / "far.json").string());
  EXPECT_EQ(topology.exit_code, 1) << topology.output;
  EXPECT_NE(topology.output.find("marker 'chin'"), std::string::npos) << topology.output;
}

// A take sample of 1e300 is an error naming the frame and the marker, not a position to bake.
TEST(StudioSetup, ATakeValueFarOutIsAnErrorNamingFrameAndMarker) {
  auto dir = test::temporary_dir();
  for (const char* file : {"default.json", "default_head.obj"})
    std::filesystem::copy_file(test::source_dir() / "scenes" / file, dir / file);
  auto take = load_trc(test::source_dir() / "scenes/default_take.trc");
  ASSERT_TRUE(take.ok()) << take.error().message;
  take->frames[9][take->marker_index("chin")].y = 1e300;
  ASSERT_TRUE(write_file_atomically(dir / "default_take.trc", trc_text(*take)).ok());
  test::Run bake = test::run("bake " + (dir / "default.json").string() + " --out " + (dir / "bake").string());
  EXPECT_EQ(bake.exit_code, 1) << bake.output;
  EXPECT_NE(bake.output.find("frame 10, marker 'chin': the value 1e+300 lies beyond"), std::string::npos)
      << bake.output;
}

}  // namespace
}  // namespace facewarp
