// The studio's command layer without any window: every scene command applies, undoes and redoes
// exactly; a drag of previews is one undo step; bad arguments name the command and the problem; a
// script builds the same scene as the same commands from the panels; the session rebuilds only the
// stages an edit invalidates.
#include "app/commands.h"

#include <fstream>
#include <map>
#include <set>

#include <fmt/format.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/studio_session.h"
#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

Scene default_scene() {
  auto scene = load_scene(test::source_dir() / "scenes/default.json");
  if (!scene) throw std::runtime_error(scene.error().message);
  return *scene;
}

// The default scene without its motions and pieces (the mouth interior's).
Scene default_scene_without_pieces() {
  Scene scene = default_scene();
  scene.motions.clear();
  scene.pieces.clear();
  return scene;
}

// One example per scene command, on the default scene.
const std::map<std::string, std::string> examples = {
    {"add_marker", R"({"name": "cheek_extra_L", "position": [4.0, -1.0, 8.0],
                       "mirror": {"name": "cheek_extra_R", "point": [0, 0, 0], "normal": [1, 0, 0]}})"},
    {"add_markers", R"({"markers": [{"name": "Chin_L1", "position": [2.0, -8.5, 8.5], "take": "Actor:Chin_L1"},
                                    {"name": "nose_side", "vertex": 12}]})"},
    {"move_marker", R"({"name": "chin", "position": [0.0, -9.0, 8.5]})"},
    {"rename_marker", R"({"name": "chin", "to": "chin_point"})"},
    {"delete_marker", R"({"name": "nose_tip"})"},
    {"pair_markers", R"({"left": "forehead_top", "right": "forehead_mid"})"},
    {"unpair_marker", R"({"name": "forehead_top"})"},
    {"add_boundary", R"({"name": "extra", "kind": "midline", "markers": ["forehead_top", "forehead_mid"]})"},
    {"delete_boundary", R"({"name": "midline"})"},
    {"set_boundary", R"({"name": "eye_L", "kind": "mouth"})"},
    {"insert_boundary_marker", R"({"boundary": "midline", "marker": "cheek_L", "index": 0})"},
    {"remove_boundary_marker", R"({"boundary": "midline", "marker": "chin"})"},
    {"reverse_boundary", R"({"name": "mouth"})"},
    {"set_projection", R"({"type": "ellipsoidal"})"},
    {"set_topology_mode", R"({"mode": "constrained"})"},
    {"mirror", R"({"enabled": true})"},
    {"set_edge_offset", R"({"from": "cheek_L", "to": "cheekbone_L", "along": 0.05, "across": -0.02})"},
    {"reset_edge_offsets", R"({})"},
    {"set_deformer", R"({"deformer": "rbf"})"},
    {"set_animation", R"({"c3d": "other.c3d", "names": [["Actor:CHIN", "chin"]], "stabilise": true,
                          "retarget": {"neutral_frame": 2}})"},
    {"set_units", R"({"units": "mm"})"},
    {"set_mesh", R"({"path": "other_head.obj"})"},
    {"place_markers", R"({"markers": [{"name": "a", "position": [0, 0, 10]}, {"name": "b", "vertex": 3},
                                      {"name": "c", "position": [1, 0, 10]}],
                          "boundaries": [{"name": "m", "kind": "mouth", "markers": ["a", "b", "c"]}],
                          "pairs": [["a", "c"]]})"},
    {"set_region", R"({"vertices": [5, 3, 4, 10]})"},
    {"paint_region", R"({"add": [4600, 4601, 4602]})"},
    {"set_wrinkle_model", R"({"path": "wrinkles/ict"})"},
    {"set_examples", R"({"meshes": ["expressions"], "gate": [0.5, 0.9]})"},
    {"set_motion", R"({"name": "jaw", "markers": ["chin", "chin_bottom", "mask_jaw_L", "mask_jaw_R"]})"},
    {"remove_motion", R"({"name": "jaw"})"},
    {"set_pieces", R"({"motions": [{"name": "jaw", "markers": ["chin", "chin_bottom", "mask_jaw_L"]}],
                       "pieces": [{"name": "teeth", "vertices": [[0, 9]], "motion": "jaw"}]})"},
    {"set_piece", R"({"name": "lips", "vertices": [[10, 19], 25], "motion": ["jaw", "head"]})"},
    {"remove_piece", R"({"name": "teeth"})"},
    {"set_camera", R"({"yaw": 25, "pitch": 5, "distance": 40})"},
};

TEST(Commands, EveryCommandAppliesUndoesAndRedoesExactly) {
  Scene original = default_scene();
  // unpair_marker needs a pair and reset_edge_offsets an offset: start from a scene that has both. The
  // piece commands start from it without the mouth interior's pieces, and place_markers (whose markers
  // none of those motions names) without its pieces too.
  CommandStack setup(default_scene_without_pieces());
  ASSERT_TRUE(setup.run({"pair_markers", R"({"left": "forehead_top", "right": "forehead_mid"})"}).ok());
  ASSERT_TRUE(
      setup.run({"set_edge_offset", R"({"from": "cheek_L", "to": "cheekbone_L", "along": 0.1, "across": 0})"}).ok());
  // The piece commands need a motion and a piece to change or remove.
  ASSERT_TRUE(setup.run({"set_motion", R"({"name": "jaw", "markers": ["chin", "chin_bottom", "mask_jaw_R"]})"}).ok());
  ASSERT_TRUE(setup.run({"set_piece", R"({"name": "teeth", "vertices": [[0, 9]], "motion": "head"})"}).ok());
  for (const auto& info : scene_commands()) {
    SCOPED_TRACE(info.name);
    auto example = examples.find(info.name);
    ASSERT_NE(example, examples.end()) << "no example for " << info.name;
    static const std::set<std::string> on_setup = {"unpair_marker", "reset_edge_offsets", "remove_motion", "set_piece",
                                                   "remove_piece"};
    Scene start = on_setup.count(info.name)                   ? setup.scene()
                  : info.name == std::string("place_markers") ? default_scene_without_pieces()
                                                              : original;
    CommandStack stack(start);
    auto ran = stack.run({info.name, example->second});
    ASSERT_TRUE(ran.ok()) << ran.error().message;
    std::string after = scene_json(stack.scene());
    EXPECT_NE(after, scene_json(start));
    ASSERT_TRUE(stack.undo());
    EXPECT_EQ(scene_json(stack.scene()), scene_json(start));
    EXPECT_FALSE(stack.undo());
    ASSERT_TRUE(stack.redo());
    EXPECT_EQ(scene_json(stack.scene()), after);
    EXPECT_FALSE(stack.redo());
    // The edited scene is still a valid scene file.
    auto reparsed = parse_scene(after, "scene.json");
    EXPECT_TRUE(reparsed.ok()) << (reparsed.ok() ? "" : reparsed.error().message);
  }
  EXPECT_EQ(examples.size(), scene_commands().size());
}

// The motions name markers: renaming a marker renames it there, deleting one removes it, and an edit
// that leaves a motion without the 3 markers a rigid motion needs is refused with the motion's name.
TEST(Commands, MarkerEditsKeepTheMotionsValid) {
  CommandStack stack(default_scene());
  auto motion = [&](const std::string& name) {
    for (const auto& m : stack.scene().motions)
      if (m.name == name) return m.markers;
    return std::vector<std::string>{};
  };
  ASSERT_FALSE(motion("jaw").empty());
  ASSERT_EQ(motion("jaw")[0], "chin");
  ASSERT_TRUE(stack.run({"rename_marker", R"({"name": "chin", "to": "chin_point"})"}).ok());
  EXPECT_EQ(motion("jaw")[0], "chin_point");
  const size_t had = motion("jaw").size();
  ASSERT_TRUE(stack.run({"delete_marker", R"({"name": "chin_point"})"}).ok());
  EXPECT_EQ(motion("jaw").size(), had - 1);
  EXPECT_TRUE(parse_scene(scene_json(stack.scene()), "scene.json").ok());

  ASSERT_TRUE(
      stack.run({"set_motion", R"({"name": "jaw", "markers": ["chin_bottom", "mask_jaw_L", "mask_jaw_R"]})"}).ok());
  auto refused = stack.run({"delete_marker", R"({"name": "mask_jaw_L"})"});
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("motion 'jaw' would keep 2 of its 3 markers"), std::string::npos)
      << refused.error().message;
  EXPECT_GE(stack.scene().marker_index("mask_jaw_L"), 0);  // nothing changed
  auto placed = stack.run({"place_markers", R"({"markers": [{"name": "a", "position": [0, 0, 10]}]})"});
  ASSERT_FALSE(placed.ok());
  EXPECT_NE(placed.error().message.find("would keep 0 of its"), std::string::npos) << placed.error().message;
}

TEST(Commands, PieceCommandsNameWhatIsWrong) {
  CommandStack stack(default_scene_without_pieces());
  auto error = [&](const char* name, const char* arguments) {
    auto ran = stack.run({name, arguments});
    return ran ? std::string("no error") : ran.error().message;
  };
  EXPECT_NE(error("set_motion", R"({"name": "jaw", "markers": ["chin", "chin_bottom", "nose_tipX"]})")
                .find("motion 'jaw' names unknown marker 'nose_tipX'"),
            std::string::npos);
  EXPECT_NE(error("set_piece", R"({"name": "teeth", "vertices": [[0, 9]], "motion": "jaw"})")
                .find("piece 'teeth' names unknown motion 'jaw'"),
            std::string::npos);
  EXPECT_NE(error("set_piece", R"({"name": "teeth", "motion": "head"})")
                .find("a new piece 'teeth' needs \"vertices\" or \"groups\""),
            std::string::npos);
  EXPECT_NE(error("remove_piece", R"({"name": "teeth"})").find("no piece 'teeth'"), std::string::npos);
  ASSERT_EQ(error("set_motion", R"({"name": "jaw", "markers": ["chin", "chin_bottom", "mask_jaw_R"]})"), "no error");
  ASSERT_EQ(error("set_piece", R"({"name": "teeth", "vertices": [[0, 9]], "motion": "jaw"})"), "no error");
  EXPECT_NE(error("remove_motion", R"({"name": "jaw"})").find("piece 'teeth' moves by 'jaw'"), std::string::npos);
  // Changing a piece's motion keeps its vertices.
  ASSERT_EQ(error("set_piece", R"({"name": "teeth", "motion": "deformer"})"), "no error");
  ASSERT_EQ(stack.scene().pieces.size(), 1u);
  EXPECT_EQ(stack.scene().pieces[0].kind, PieceMotion::Kind::deformer);
  EXPECT_EQ(stack.scene().pieces[0].vertices, (std::vector<std::array<int, 2>>{{0, 9}}));
  // A piece of the mesh file's groups (the Pieces panel's "make a piece"), its groups kept as its motion changes.
  ASSERT_EQ(error("set_piece", R"({"name": "lower_teeth", "groups": ["lower_teeth"], "motion": "head"})"), "no error");
  ASSERT_EQ(error("set_piece", R"({"name": "lower_teeth", "motion": "jaw"})"), "no error");
  ASSERT_EQ(stack.scene().pieces.size(), 2u);
  EXPECT_EQ(stack.scene().pieces[1].groups, std::vector<std::string>{"lower_teeth"});
  EXPECT_EQ(stack.scene().pieces[1].motions, std::vector<std::string>{"jaw"});
  EXPECT_NE(error("set_piece", R"({"name": "gums", "groups": ["gums", "gums"], "motion": "jaw"})")
                .find("piece 'gums' names group 'gums' twice"),
            std::string::npos);
}

TEST(Commands, EveryCommandIsDocumented) {
  auto text = read_file(test::source_dir() / "docs/studio.md");
  ASSERT_TRUE(text.ok());
  for (const auto& info : scene_commands()) {
    EXPECT_NE(text->find("| `" + info.name + "` | `" + info.arguments + "` |"), std::string::npos) << info.name;
  }
  for (const auto& info : session_actions())
    EXPECT_NE(
        text->find("| `" + info.name + "` | " + (info.arguments.empty() ? "" : "`" + info.arguments + "`") + " |"),
        std::string::npos)
        << info.name;
}

TEST(Commands, EditsReachEveryReference) {
  CommandStack stack(default_scene());
  ASSERT_TRUE(stack.run({"rename_marker", R"({"name": "chin", "to": "chin_point"})"}).ok());
  const Scene& renamed = stack.scene();
  for (const auto& boundary : renamed.boundaries)
    EXPECT_EQ(std::count(boundary.markers.begin(), boundary.markers.end(), "chin"), 0) << boundary.name;
  EXPECT_GE(renamed.marker_index("chin_point"), 0);
  ASSERT_TRUE(stack.run({"add_marker", examples.at("add_marker")}).ok());
  const Scene& mirrored = stack.scene();
  const auto& left = *mirrored.markers[mirrored.marker_index("cheek_extra_L")].position;
  const auto& right = *mirrored.markers[mirrored.marker_index("cheek_extra_R")].position;
  EXPECT_EQ(right, glm::dvec3(-left.x, left.y, left.z));
  EXPECT_EQ(mirrored.mirror_pairs.back(), (std::array<std::string, 2>{"cheek_extra_L", "cheek_extra_R"}));
  ASSERT_TRUE(stack.run({"delete_marker", R"({"name": "cheek_extra_R"})"}).ok());
  EXPECT_TRUE(stack.scene().mirror_pairs.empty() || stack.scene().mirror_pairs.back()[1] != "cheek_extra_R");
}

TEST(Commands, ADragIsOneUndoStep) {
  Scene start = default_scene();
  CommandStack stack(start);
  for (int k = 0; k < 10; ++k)
    ASSERT_TRUE(
        stack.preview({"move_marker", fmt::format(R"({{"name": "chin", "position": [0, {}, 8.5]}})", -9.0 - 0.1 * k)})
            .ok());
  stack.commit();
  ASSERT_EQ(stack.history().size(), 1u);
  EXPECT_EQ(stack.scene().markers[start.marker_index("chin")].position, glm::dvec3(0, -9.9, 8.5));
  ASSERT_TRUE(stack.undo());
  EXPECT_EQ(scene_json(stack.scene()), scene_json(start));
  ASSERT_TRUE(stack.preview({"move_marker", R"({"name": "chin", "position": [0, -5, 8.5]})"}).ok());
  stack.cancel_preview();
  EXPECT_EQ(scene_json(stack.scene()), scene_json(start));
  EXPECT_TRUE(stack.can_redo());  // cancelling a preview keeps the redo step
}

TEST(Commands, BadArgumentsNameTheCommandAndTheProblem) {
  Scene scene = default_scene();
  auto error = [&](const std::string& name, const std::string& arguments) {
    auto result = apply_command(scene, {name, arguments});
    EXPECT_FALSE(result.ok()) << name << " " << arguments;
    return result.ok() ? std::string() : result.error().message;
  };
  EXPECT_EQ(error("move_marker", R"({"name": "nobody", "vertex": 3})"), "move_marker: no marker named 'nobody'");
  EXPECT_EQ(error("add_marker", R"({"name": "chin", "vertex": 3})"),
            "add_marker: a marker named 'chin' already exists");
  EXPECT_EQ(error("add_marker", R"({"name": "x"})"), "add_marker: give exactly one of \"vertex\" and \"position\"");
  EXPECT_EQ(error("set_projection", R"({"type": "conical"})"),
            "set_projection: unknown type 'conical' (expected one of auto, cylindrical, ellipsoidal, planar)");
  EXPECT_EQ(error("add_boundary", R"({"name": "mouth", "kind": "mouth"})"),
            "add_boundary: a boundary named 'mouth' already exists");
  EXPECT_EQ(error("fly", "{}"), "unknown command 'fly'");
  // Points far out (their distances overflow) are refused, not placed.
  EXPECT_EQ(error("add_marker", R"({"name": "far", "position": [1e200, 0, 0]})"),
            "add_marker: \"position\" must lie within ±1e9 of the origin");
  EXPECT_EQ(error("set_camera", "{\"target\": " + std::string(5000, '[') + std::string(5000, ']') + "}"),
            "set_camera: the arguments nest more than 64 levels deep");
  // A view stored after orbiting past a full turn (or any yaw) keeps its yaw within one, so that the
  // scene saved with it reads back (the reader takes [-360, 360]); a distance it would refuse is refused.
  auto turned = apply_command(scene, {"set_camera", R"({"yaw": 400, "distance": 40})"});
  ASSERT_TRUE(turned.ok()) << turned.error().message;
  EXPECT_DOUBLE_EQ(turned->camera->yaw, 40.0);
  turned = apply_command(scene, {"set_camera", R"({"yaw": 18888888888888888888888888888888888888888880})"});
  ASSERT_TRUE(turned.ok()) << turned.error().message;
  EXPECT_LE(std::abs(turned->camera->yaw), 180.0);
  EXPECT_TRUE(parse_scene(scene_json(*turned), "scene.json").ok());
  EXPECT_EQ(error("set_camera", R"({"distance": 1e13})"), "set_camera: \"distance\" must be positive, at most 1e12");
  // A misspelt argument is an error, naming what the command takes.
  EXPECT_EQ(error("move_marker", R"({"name": "chin", "postion": [0, 0, 0]})"),
            "move_marker: unknown argument \"postion\" (it takes name, vertex, position)");
  EXPECT_NE(error("mirror", "{not json"), "");
}

// A rigger's set-up replayed: from the default scene's markers alone, a script draws the boundaries,
// picks projection and mode, builds and binds, and saves; the saved scene is the shipped one.
TEST(Commands, AScriptBuildsTheSameSceneAsThePanels) {
  auto dir = test::temporary_dir();
  Scene shipped = default_scene();
  Scene bare = shipped;
  bare.boundaries.clear();
  bare.projection = ProjectionChoice::planar;
  bare.topology_mode = TopologyMode::constrained;
  bare.mesh = std::filesystem::absolute(shipped.resolve(shipped.mesh)).string();
  bare.animation = std::filesystem::absolute(shipped.resolve(shipped.animation)).string();
  ASSERT_TRUE(save_scene(bare, dir / "bare.json").ok());

  std::string script = "# set-up of the default head\n";
  for (const auto& boundary : shipped.boundaries) {
    nlohmann::json arguments = {
        {"name", boundary.name}, {"kind", to_string(boundary.kind)}, {"markers", nlohmann::json::array()}};
    script += "add_boundary " + arguments.dump() + "\n";
    for (const auto& marker : boundary.markers)  // clicked one by one
      script +=
          "insert_boundary_marker " + nlohmann::json({{"boundary", boundary.name}, {"marker", marker}}).dump() + "\n";
  }
  script += "set_projection {\"type\": \"" + std::string(to_string(shipped.projection)) + "\"}\n";
  script += "set_topology_mode {\"mode\": \"" + std::string(to_string(shipped.topology_mode)) + "\"}\n\n";
  script += "rebuild_topology\nbind\nsave {\"path\": \"" + (dir / "built.json").string() + "\"}\n";
  ASSERT_TRUE(write_file_atomically(dir / "setup.txt", script).ok());

  auto session = StudioSession::open(dir / "bare.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  auto ran = (*session)->run_script(dir / "setup.txt");
  ASSERT_TRUE(ran.ok()) << ran.error().message;
  EXPECT_GT(*ran, 40);
  EXPECT_TRUE((*session)->has_binding());
  auto built = load_scene(dir / "built.json");
  ASSERT_TRUE(built.ok()) << built.error().message;
  // Only the mesh and take paths differ (absolute in the bare scene).
  built->mesh = shipped.mesh;
  built->animation = shipped.animation;
  built->path = shipped.path;
  EXPECT_EQ(scene_json(*built), scene_json(shipped));

  // A failing line stops the script and is named.
  ASSERT_TRUE(write_file_atomically(dir / "bad.txt",
                                    "mirror {\"enabled\": false}\n\nmove_marker {\"name\": \"ghost\", \"vertex\": 1}\n")
                  .ok());
  auto failed = (*session)->run_script(dir / "bad.txt");
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().message, (dir / "bad.txt").string() + ":3: move_marker: no marker named 'ghost'");
}

TEST(Commands, TheSessionRebuildsOnlyWhatAnEditInvalidates) {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  s.update(true);
  ASSERT_TRUE(s.has_binding());
  unsigned long bound = s.binding_revision();
  ASSERT_TRUE(s.run({"set_camera", R"({"yaw": 10})"}).ok());
  s.update();
  EXPECT_EQ(s.binding_revision(), bound);  // the camera invalidates nothing
  ASSERT_TRUE(
      s.run({"set_edge_offset", R"({"from": "cheek_L", "to": "cheekbone_L", "along": 0.05, "across": 0})"}).ok());
  s.update();
  EXPECT_EQ(s.binding_revision(), bound + 1);  // surface and binding
  ASSERT_TRUE(s.run({"move_marker", R"({"name": "ghost", "vertex": 1})"}).ok() == false);
  ASSERT_TRUE(
      s.run({"add_boundary", R"({"name": "bad", "kind": "eye", "markers": ["chin", "nose_tip", "cheek_L"]})"}).ok());
  s.update();
  ASSERT_TRUE(s.stage_error().has_value());  // a loop across the mouth: the topology says why
  EXPECT_NE(s.stage_error()->message.find("bad"), std::string::npos) << s.stage_error()->message;
  EXPECT_FALSE(s.has_binding());
  ASSERT_TRUE(s.run({"undo", "{}"}).ok());
  s.update();
  EXPECT_FALSE(s.stage_error().has_value());
  EXPECT_TRUE(s.has_binding());
  EXPECT_TRUE(s.dirty());
}

// Unsaved edits go to SCENE.autosave.json beside the scene (the studio offers to recover it); saving
// removes it.
TEST(Commands, AutosaveKeepsUnsavedEditsUntilSaved) {
  auto dir = test::temporary_dir();
  auto session = StudioSession::open(test::copy_default_scene(dir));
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  EXPECT_EQ(s.autosave_path(), dir / "default.autosave.json");
  EXPECT_FALSE(s.dirty());
  ASSERT_TRUE(s.run({"rename_marker", R"({"name": "chin", "to": "chin_point"})"}).ok());
  EXPECT_TRUE(s.dirty());
  ASSERT_TRUE(s.autosave().ok());
  auto kept = load_scene(s.autosave_path());
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_GE(kept->marker_index("chin_point"), 0);
  auto original = load_scene(dir / "default.json");
  EXPECT_GE(original->marker_index("chin"), 0);  // the scene file itself is untouched
  ASSERT_TRUE(s.run({"save", "{}"}).ok());
  EXPECT_FALSE(s.dirty());
  EXPECT_FALSE(std::filesystem::exists(s.autosave_path()));
  EXPECT_GE(load_scene(dir / "default.json")->marker_index("chin_point"), 0);

  // An autosave that another session left (its edits not recovered here) survives this one's save.
  ASSERT_TRUE(write_file_atomically(s.autosave_path(), scene_json(s.scene())).ok());
  auto other = StudioSession::open(dir / "default.json");
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE((*other)->run({"rename_marker", R"({"name": "chin_point", "to": "chin"})"}).ok());
  ASSERT_TRUE((*other)->run({"save", "{}"}).ok());
  EXPECT_TRUE(std::filesystem::exists(s.autosave_path()));
}

// Dragging a marker rebinds only the neighbourhood whose surface changed, with the same result as
// binding everything again.
TEST(Commands, RebindingAfterAMarkerMoveEqualsAFullBind) {
  auto session = StudioSession::open(test::source_dir() / "scenes/default.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  s.update(true);
  ASSERT_TRUE(s.has_binding());
  int n = static_cast<int>(s.pipeline().mesh.positions.size());
  EXPECT_EQ(s.last_projected_vertices(), s.pipeline().binding->binding.counts[0] +
                                             s.pipeline().binding->binding.counts[1] +
                                             s.pipeline().binding->binding.counts[2]);
  glm::dvec3 p = s.pipeline().topology.markers.positions[s.scene().marker_index("cheek_L")];
  for (int step = 1; step <= 3; ++step) {
    glm::dvec3 moved = p + glm::dvec3(0.0, -0.15 * step, 0.0);
    ASSERT_TRUE(s.stack()
                    .preview({"move_marker",
                              nlohmann::json({{"name", "cheek_L"}, {"position", {moved.x, moved.y, moved.z}}}).dump()})
                    .ok());
    s.update();
    ASSERT_FALSE(s.stage_error().has_value()) << s.stage_error()->message;
    const Binding& incremental = s.pipeline().binding->binding;
    // The first step also refits the projection, which re-triangulates more widely; later steps
    // change only the neighbourhood of the marker.
    if (step > 1) {
      EXPECT_LT(incremental.projected_vertices, n / 2) << "step " << step;
    }
    EXPECT_GT(incremental.projected_vertices, 0) << "step " << step;
    auto full = build_scene_binding(s.scene(), s.pipeline().mesh, s.pipeline().topology, *s.pipeline().surface);
    ASSERT_TRUE(full.ok()) << full.error().message;
    const Binding& reference = full->binding;
    ASSERT_EQ(incremental.vertices.size(), reference.vertices.size());
    int different = 0;
    for (size_t v = 0; v < reference.vertices.size(); ++v) {
      const auto& a = incremental.vertices[v];
      const auto& b = reference.vertices[v];
      different += a.patch != b.patch || a.u != b.u || a.v != b.v || a.offset != b.offset || a.normal != b.normal ||
                   a.weight != b.weight || a.status != b.status;
    }
    EXPECT_EQ(different, 0) << "step " << step;
    EXPECT_EQ(incremental.counts, reference.counts);
    EXPECT_EQ(incremental.folded_triangles, reference.folded_triangles);
  }
  s.stack().commit();
}

}  // namespace
}  // namespace facewarp
