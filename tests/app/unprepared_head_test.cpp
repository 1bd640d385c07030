// A head nobody prepared, driven by takes whose markers have their own names and places, set up as a new
// user would in the studio's command layer: the bare mesh opened, the template placed from 9 landmark
// clicks, the take attached (no name typed: pairs by place, their distances reported), its unpaired
// markers added, bound and played. Against ground truth (ICT identity000 with the ICT expressions'
// deltas, a take of 41 other surface points named M01…), beside the hand-made scene of the same head and
// poses (scenes/ict_neutral.json's 100 markers, driven by their own truth): the figures docs/ACCURACY.md
// gives. And the real AnimFace JawMoCap take on the same bare heads: every take marker paired or added,
// no skin folded over away from the lips and eyelids, no edge stretched past 3×.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/mesh_picture.h"
#include "app/name_table.h"
#include "app/scene_deformer.h"
#include "app/studio_session.h"
#include "geometry/file_io.h"
#include "geometry/head_stabilisation.h"
#include "geometry/mesh_io.h"
#include "geometry/rigid_transform.h"
#include "geometry/trc.h"
#include "test_support.h"

namespace facewarp {
namespace {

using json = nlohmann::json;

// The ICT vertices a rigger clicks for the template's landmarks (those of scenes/ict_neutral.json's markers).
const std::map<std::string, int> ict_landmarks = {{"eye_outer_R", 1507},  {"eye_inner_R", 1528}, {"eye_inner_L", 3742},
                                                  {"eye_outer_L", 3721},  {"nose_tip", 4857},    {"lip_corner_R", 5708},
                                                  {"lip_corner_L", 6213}, {"chin", 968},         {"forehead_mid", 973}};
const int ict_face_area = 9409;  // vertices 0..9408 (../shared/data/ict/README.md)

Mesh load(const std::filesystem::path& path) {
  auto mesh = load_mesh(path);
  if (!mesh) throw std::runtime_error(mesh.error().message);
  return std::move(*mesh);
}

// The MediaPipe canonical face's (scenes/mediapipe.json's markers of those names).
const std::map<std::string, int> mediapipe_landmarks = {
    {"eye_outer_R", 33},  {"eye_inner_R", 133},  {"eye_inner_L", 362}, {"eye_outer_L", 263}, {"nose_tip", 4},
    {"lip_corner_R", 61}, {"lip_corner_L", 291}, {"chin", 200},        {"forehead_mid", 151}};

json landmark_clicks(const Mesh& head, const std::map<std::string, int>& landmarks = ict_landmarks) {
  json points = json::array();
  for (const auto& name : template_landmarks(default_template().scene)) {
    const glm::dvec3 p = head.positions[static_cast<size_t>(landmarks.at(name))];
    points.push_back({p.x, p.y, p.z});
  }
  return points;
}

// The poses: the neutral, each development expression, and pairs of them (a jaw pose with a brow pose and a
// blink), as absolute vertex positions of `head`: head + (expression − generic neutral).
struct Poses {
  std::vector<std::string> names;
  std::vector<std::vector<glm::dvec3>> positions;
};
Poses ict_poses(const Mesh& head) {
  const Mesh generic = load(test::data_dir() / "ict/generic_neutral_mesh.obj");
  std::map<std::string, std::vector<glm::dvec3>> delta;
  for (const auto& entry : std::filesystem::directory_iterator(test::data_dir() / "ict/expressions")) {
    std::string name = entry.path().filename().string();
    name = name.substr(0, name.find('.'));
    const Mesh expression = load(entry.path());
    std::vector<glm::dvec3> d(head.positions.size());
    for (size_t v = 0; v < d.size(); ++v) d[v] = expression.positions[v] - generic.positions[v];
    delta[name] = std::move(d);
  }
  Poses poses;
  auto add = [&](const std::string& name, const std::vector<std::pair<std::string, double>>& weights) {
    std::vector<glm::dvec3> p = head.positions;
    for (const auto& [expression, w] : weights)
      for (size_t v = 0; v < p.size(); ++v) p[v] += w * delta.at(expression)[v];
    poses.names.push_back(name);
    poses.positions.push_back(std::move(p));
  };
  add("neutral", {});
  for (const auto& [name, d] : delta) add(name, {{name, 1.0}});
  add("jawOpen + browInnerUp_L + eyeBlink_L", {{"jawOpen", 1.0}, {"browInnerUp_L", 0.6}, {"eyeBlink_L", 0.8}});
  add("mouthSmile_L + jawOpen 0.5 + browOuterUp_L", {{"mouthSmile_L", 1.0}, {"jawOpen", 0.5}, {"browOuterUp_L", 0.7}});
  add("jawOpen 0.7 + mouthFunnel + eyeWide_L", {{"jawOpen", 0.7}, {"mouthFunnel", 0.6}, {"eyeWide_L", 0.5}});
  add("mouthStretch_L + cheekRaiser_L 0.4 + browDown_L 0.3",
      {{"mouthStretch_L", 1.0}, {"cheekRaiser_L", 0.4}, {"browDown_L", 0.3}});
  return poses;
}

// A take of the poses at `vertices` (one marker each, named `names`), in cm at 30 Hz.
void write_take(const std::filesystem::path& path, const Poses& poses, const std::vector<int>& vertices,
                const std::vector<std::string>& names) {
  MarkerTake take;
  take.names = names;
  take.rate = 30.0;
  take.units = "cm";
  for (const auto& pose : poses.positions) {
    std::vector<glm::dvec3> frame;
    for (int v : vertices) frame.push_back(pose[static_cast<size_t>(v)]);
    take.frames.push_back(std::move(frame));
  }
  if (auto written = write_file_atomically(path, trc_text(take)); !written)
    throw std::runtime_error(written.error().message);
}

// A capture layout that is not the template's: the places of `originals` (vertices) each moved 3–5 mm
// along the skin.
std::vector<int> moved_layout(const Mesh& head, const std::vector<int>& originals) {
  std::vector<int> vertices;
  int k = 0;
  for (int original : originals) {
    const glm::dvec3 at = head.positions[static_cast<size_t>(original)];
    // The face-area vertex nearest 0.4 cm away in a direction that turns from marker to marker.
    const double angle = 2.4 * k++;
    const glm::dvec3 towards(std::cos(angle), std::sin(angle), 0.0);
    int best = original;
    double best_score = INFINITY;
    for (int v = 0; v < ict_face_area; ++v) {
      const glm::dvec3 d = head.positions[static_cast<size_t>(v)] - at;
      const double length = glm::length(d);
      if (length < 0.3 || length > 0.5) continue;
      const double score = -glm::dot(d / length, towards);
      if (score < best_score) {
        best_score = score;
        best = v;
      }
    }
    vertices.push_back(best);
  }
  return vertices;
}

// The vertices of a shipped scene's markers, by the order of `names` (all its markers when empty).
std::vector<int> scene_vertices(const std::string& file, const std::vector<std::string>& names = {}) {
  auto scene = load_scene(test::source_dir() / "scenes" / file);
  if (!scene) throw std::runtime_error(scene.error().message);
  std::vector<int> vertices;
  if (names.empty())
    for (const auto& marker : scene->markers) vertices.push_back(marker.vertex);
  for (const auto& name : names)
    vertices.push_back(scene->markers[static_cast<size_t>(scene->marker_index(name))].vertex);
  return vertices;
}

// The scene markers scenes/ict_jawmocap.json's name table drives (the AnimFace layout on ICT), in its order.
std::vector<std::string> animface_places() {
  auto scene = load_scene(test::source_dir() / "scenes/ict_jawmocap.json");
  if (!scene) throw std::runtime_error(scene.error().message);
  std::vector<std::string> names;
  for (const auto& [take_name, scene_name] : scene->animation_options.names) names.push_back(scene_name);
  return names;
}

// Per pose, the deformed mesh of a session that has its take.
std::vector<std::vector<glm::dvec3>> played(StudioSession& s, size_t frames) {
  std::vector<std::vector<glm::dvec3>> out;
  for (size_t f = 0; f < frames; ++f) {
    s.set_frame(static_cast<int>(f));
    auto mesh = s.deformed_mesh();
    if (!mesh) throw std::runtime_error(mesh.error().message);
    out.push_back(mesh->positions);
  }
  return out;
}

struct Accuracy {
  double scored_mean = 0.0;  // over the scored face, mm, mean over the poses
  double area_mean = 0.0;    // over the face area with the jaw line and neck, mm
  double area_max = 0.0;
  long stretched_edges = 0;  // edge-pose instances whose length is off the truth's by more than 2×
};

Accuracy score(const Mesh& head, const std::vector<std::vector<glm::dvec3>>& deformed, const Poses& poses,
               const std::vector<bool>& scored) {
  Accuracy a;
  std::set<std::pair<int, int>> edges;
  for (const auto& t : head.triangles)
    for (int k = 0; k < 3; ++k) {
      auto [u, v] = std::minmax(t[k], t[(k + 1) % 3]);
      if (v < ict_face_area) edges.insert({u, v});
    }
  for (size_t f = 1; f < poses.positions.size(); ++f) {
    double scored_sum = 0.0, area_sum = 0.0;
    int scored_count = 0;
    for (int v = 0; v < ict_face_area; ++v) {
      const double e =
          10.0 * glm::distance(deformed[f][static_cast<size_t>(v)], poses.positions[f][static_cast<size_t>(v)]);
      area_sum += e;
      a.area_max = std::max(a.area_max, e);
      if (scored[static_cast<size_t>(v)]) {
        scored_sum += e;
        ++scored_count;
      }
    }
    a.scored_mean += scored_sum / scored_count;
    a.area_mean += area_sum / ict_face_area;
    for (const auto& [u, v] : edges) {
      const double ratio =
          glm::distance(deformed[f][static_cast<size_t>(u)], deformed[f][static_cast<size_t>(v)]) /
          glm::distance(poses.positions[f][static_cast<size_t>(u)], poses.positions[f][static_cast<size_t>(v)]);
      if (ratio > 2.0 || ratio < 0.5) ++a.stretched_edges;
    }
  }
  a.scored_mean /= static_cast<double>(poses.positions.size() - 1);
  a.area_mean /= static_cast<double>(poses.positions.size() - 1);
  return a;
}

// identity000 written alone as an OBJ, as a new head arrives.
std::filesystem::path bare_identity(const std::filesystem::path& dir) {
  const Mesh head = load(test::data_dir() / "ict/identities/identity000.obj.gz");
  const auto path = dir / "identity000.obj";
  if (auto saved = save_obj(path, head); !saved) throw std::runtime_error(saved.error().message);
  return path;
}

// The new user's set-up, counting the actions (a click, a typed path, a button): open the bare mesh,
// confirm cm, click the 9 landmarks, type the take's path, attach it, make the markers the take's own,
// bind. Returns the attach message.
std::string set_up(StudioSession& s, const Mesh& head, const std::string& take, int& actions,
                   const std::map<std::string, int>& landmarks = ict_landmarks, std::string* layout = nullptr) {
  auto run = [&](const std::string& name, const json& arguments) {
    auto ran = s.run({name, arguments.is_null() ? std::string() : arguments.dump()});
    if (!ran) throw std::runtime_error(name + ": " + ran.error().message);
    ++actions;
    return *ran;
  };
  actions = 1;  // opening the mesh
  run("set_units", {{"units", "cm"}});
  actions += 8;  // the landmark clicks before the last, which places the template
  run("place_template", {{"landmarks", landmark_clicks(head, landmarks)}});
  actions += 1;  // typing the take's path
  const std::string attached = run("attach_take", {{"path", take}});
  const std::string placed = run("markers_from_take", nullptr);
  if (layout) *layout = placed;
  run("bind", nullptr);
  return attached;
}

// A shipped scene's markers (by vertex, which the ICT heads share) on the bare head, written beside it and
// driven by `take` through `names` (empty: the take's own names), retargeted when asked; played.
std::vector<std::vector<glm::dvec3>> play_shipped(const std::filesystem::path& dir, const std::string& file,
                                                  const std::filesystem::path& bare, const std::string& take,
                                                  const std::vector<std::array<std::string, 2>>& names, bool retarget,
                                                  size_t frames) {
  auto shipped = load_scene(test::source_dir() / "scenes" / file);
  if (!shipped) throw std::runtime_error(shipped.error().message);
  Scene scene = *shipped;
  scene.path = dir / ("shipped_" + file);
  scene.mesh = bare.filename().string();
  scene.animation = take;
  scene.animation_format = "trc";
  scene.animation_options = {};
  scene.animation_options.names = names;
  if (retarget) scene.animation_options.retarget = AnimationSpec::Retarget{};
  scene.examples = {};
  scene.deformer.examples = false;
  if (auto written = write_file_atomically(scene.path, scene_json(scene)); !written)
    throw std::runtime_error(written.error().message);
  auto session = StudioSession::open(scene.path);
  if (!session) throw std::runtime_error(session.error().message);
  if (auto bound = (*session)->run({"bind", ""}); !bound) throw std::runtime_error(bound.error().message);
  if (auto loaded = (*session)->load_animation(); !loaded) throw std::runtime_error(loaded.error().message);
  return played(**session, frames);
}

std::string line(const std::string& what, size_t markers, const Accuracy& a) {
  return fmt::format("{} ({} markers): scored face {:.3f} mm, face area {:.3f} mm (max {:.2f}), {} edge-poses 2x off\n",
                     what, markers, a.scored_mean, a.area_mean, a.area_max, a.stretched_edges);
}

// identity000 bare, its poses, and a take of `originals` moved 3-5 mm and named `prefix`001…, set up from
// nothing and played against the truth.
struct Trial {
  std::filesystem::path dir, bare;
  Mesh head;
  Poses poses;
  std::vector<std::string> names;
  std::string attached, layout;
  int actions = 0;
  size_t markers = 0;
  std::vector<bool> region;
  Accuracy accuracy;
};
// `other_performer`: the take is captured on another face (ICT's generic neutral making the same
// expressions), retargeted onto identity000.
Trial set_up_trial(const std::vector<int>& originals, const std::string& prefix, bool other_performer = false) {
  Trial trial;
  trial.dir = test::temporary_dir();
  trial.bare = bare_identity(trial.dir);
  trial.head = load(trial.bare);
  trial.poses = ict_poses(trial.head);
  const std::vector<int> layout = moved_layout(trial.head, originals);
  for (size_t k = 0; k < layout.size(); ++k) trial.names.push_back(fmt::format("{}{:03}", prefix, k + 1));
  write_take(trial.dir / "other_markers.trc",
             other_performer ? ict_poses(load(test::data_dir() / "ict/generic_neutral_mesh.obj")) : trial.poses, layout,
             trial.names);
  auto session = StudioSession::open(trial.bare);
  if (!session) throw std::runtime_error(session.error().message);
  StudioSession& s = **session;
  trial.attached = set_up(s, trial.head, "other_markers.trc", trial.actions, ict_landmarks, &trial.layout);
  trial.markers = s.scene().markers.size();
  trial.region = s.region();
  trial.accuracy = score(trial.head, played(s, trial.poses.positions.size()), trial.poses, trial.region);
  return trial;
}

// The hand-made scene of the trial's head (scenes/ict_neutral.json's 100 markers), driven by its own
// markers' truth and scored like the trial.
Accuracy hand_made_scene(const Trial& trial) {
  auto hand = load_scene(test::source_dir() / "scenes/ict_neutral.json");
  if (!hand) throw std::runtime_error(hand.error().message);
  std::vector<std::string> names;
  for (const auto& marker : hand->markers) names.push_back(marker.name);
  write_take(trial.dir / "hand_made.trc", trial.poses, scene_vertices("ict_neutral.json"), names);
  return score(
      trial.head,
      play_shipped(trial.dir, "ict_neutral.json", trial.bare, "hand_made.trc", {}, false, trial.poses.positions.size()),
      trial.poses, trial.region);
}

class UnpreparedHead : public ::testing::Test {
 protected:
  void SetUp() override {
    FACEWARP_REQUIRE_DATA("ict/identities/identity000.obj.gz");
    FACEWARP_REQUIRE_DATA("ict/expressions");
    FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  }
};

// A take of 100 other places with other names (scenes/ict_neutral.json's places each 3-5 mm off, P001…):
// the set-up from the template beside the hand-made scene with its own 100 markers.
TEST_F(UnpreparedHead, ATakeOfOtherMarkersComesCloseToTheHandMadeScene) {
  const Trial trial = set_up_trial(scene_vertices("ict_neutral.json"), "P");
  std::cout << trial.attached << "\n" << trial.layout << "\n";
  EXPECT_NE(trial.layout.find("a capture of this face"), std::string::npos) << trial.layout;
  EXPECT_LE(trial.actions, 20);
  EXPECT_NE(trial.attached.find("by place"), std::string::npos) << trial.attached;
  const Accuracy hand_made = hand_made_scene(trial);
  std::cout << line("unprepared head, a take of 100 other places", trial.markers, trial.accuracy)
            << line("hand-made scene, its own 100 markers", 100, hand_made);
  // The scored face within 1.4× of the hand-made scene's (1.23× when this was written). Over the face area
  // with the jaw line and neck, and in edges stretched 2× off the truth's, it is not yet as good (1.17× and
  // 1.25×): bounds that keep it from getting worse.
  EXPECT_LE(trial.accuracy.scored_mean, 1.4 * hand_made.scored_mean);
  EXPECT_LE(trial.accuracy.area_mean, 1.22 * hand_made.area_mean);
  EXPECT_LE(trial.accuracy.stretched_edges, 1.3 * static_cast<double>(hand_made.stretched_edges));
}

// The same 100 other places captured on another performer (ICT's generic face, whose shape a similarity
// fits to under a millimetre: its layout is kept), the motion retargeted onto identity000.
TEST_F(UnpreparedHead, AnotherPerformersTakeOfOtherMarkersIsRetargetedOntoTheHead) {
  const Trial trial = set_up_trial(scene_vertices("ict_neutral.json"), "P", true);
  std::cout << trial.attached << "\n" << trial.layout << "\n";
  const Accuracy hand_made = hand_made_scene(trial);
  std::cout << line("unprepared head, another performer's take of 100 other places", trial.markers, trial.accuracy)
            << line("hand-made scene, its own 100 markers on this face", 100, hand_made);
  EXPECT_LE(trial.accuracy.scored_mean, 1.5 * hand_made.scored_mean);  // 1.39× when this was written
}

// A take of the AnimFace layout's 41 places, each 3-5 mm off, named M001…: the set-up from the template
// beside the hand-made scene for that layout (scenes/ict_jawmocap.json: its name table written by hand,
// the other 59 markers completed by retargeting).
TEST_F(UnpreparedHead, ATakeOfTheAnimFaceLayoutDoesBetterThanItsHandMadeTable) {
  const std::vector<std::string> places = animface_places();
  const Trial trial = set_up_trial(scene_vertices("ict_jawmocap.json", places), "M");
  std::cout << trial.attached << "\n";
  EXPECT_NE(trial.attached.find("41 of 41 take markers paired"), std::string::npos) << trial.attached;
  std::vector<std::array<std::string, 2>> table;
  for (size_t k = 0; k < places.size(); ++k) table.push_back({trial.names[k], places[k]});
  const Accuracy by_hand = score(trial.head,
                                 play_shipped(trial.dir, "ict_jawmocap.json", trial.bare, "other_markers.trc", table,
                                              true, trial.poses.positions.size()),
                                 trial.poses, trial.region);
  std::cout << line("unprepared head, a take of the AnimFace layout", trial.markers, trial.accuracy)
            << line("hand-made table for that layout", 100, by_hand);
  EXPECT_LE(trial.accuracy.scored_mean, by_hand.scored_mean);
  EXPECT_LE(trial.accuracy.area_mean, by_hand.area_mean);
  EXPECT_LE(trial.accuracy.stretched_edges, by_hand.stretched_edges);
}

// How a real take plays on a head set up from nothing, away from the lips and eyelids (vertices within
// 6 % and 3.5 % of the markers' extent of a mouth or an eye loop's markers): the frames with a triangle
// folded over (its normal turned past 90° from the rest, the head's motion removed) and the largest edge
// stretch; and the widest jaw frame (the chin farthest from its neutral place in the head's frame).
struct TakeFigures {
  int frames = 0, folded_frames = 0, most_folded = 0;
  double worst_stretch = 0.0;
  int widest_frame = 0;
};
TakeFigures play_real_take(StudioSession& s, const std::string& chin_marker, std::vector<glm::dvec3>* widest) {
  const Mesh& mesh = s.pipeline().mesh;
  const std::vector<glm::dvec3>& markers = s.marker_positions();
  glm::dvec3 low(INFINITY), high(-INFINITY);
  for (const auto& p : markers) {
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  const double extent = glm::distance(low, high);
  std::vector<char> kept(mesh.positions.size(), 1);
  for (const auto& boundary : s.scene().boundaries) {
    if (boundary.kind != BoundaryKind::mouth && boundary.kind != BoundaryKind::eye) continue;
    const double reach = (boundary.kind == BoundaryKind::mouth ? 0.06 : 0.035) * extent;
    for (const auto& name : boundary.markers) {
      const glm::dvec3 at = markers[static_cast<size_t>(s.scene().marker_index(name))];
      for (size_t v = 0; v < mesh.positions.size(); ++v)
        if (glm::distance(mesh.positions[v], at) < reach) kept[v] = 0;
    }
  }
  std::vector<std::array<int, 3>> triangles;
  for (const auto& t : mesh.triangles)
    if (kept[t[0]] && kept[t[1]] && kept[t[2]]) triangles.push_back(t);
  TakeFigures figures;
  figures.frames = s.animation()->frame_count();
  // The scene marker the take's chin marker drives.
  int chin = -1;
  const SceneAnimation& animation = *s.animation();
  for (size_t m = 0; m < animation.source.size(); ++m)
    if (animation.source[m] >= 0 && animation.performer.names[static_cast<size_t>(animation.source[m])] == chin_marker)
      chin = static_cast<int>(m);
  if (chin < 0) throw std::runtime_error("the take's " + chin_marker + " drives no scene marker");
  double widest_distance = -1.0;
  for (int f = 0; f < figures.frames; ++f) {
    s.set_frame(f);
    auto deformer = s.deform_frame();
    if (!deformer) throw std::runtime_error(deformer.error().message);
    const std::vector<glm::dvec3>& p = (*deformer)->positions();
    // The head's motion: the best rigid motion of the markers (what the shell factors out).
    const RigidTransform head = best_rigid_transform(markers, s.frame_markers());
    const glm::dmat3 back = glm::transpose(head.rotation);
    int folded = 0;
    for (const auto& t : triangles) {
      const glm::dvec3 rest =
          glm::cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]);
      const glm::dvec3 now = back * glm::cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
      if (glm::dot(rest, now) < 0.0) ++folded;
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        figures.worst_stretch = std::max(
            figures.worst_stretch, glm::distance(p[a], p[b]) / glm::distance(mesh.positions[a], mesh.positions[b]));
      }
    }
    if (folded > 0) ++figures.folded_frames;
    figures.most_folded = std::max(figures.most_folded, folded);
    const glm::dvec3 chin_now = head.rotation * markers[static_cast<size_t>(chin)] + head.translation;
    const double distance = glm::distance(s.frame_markers()[static_cast<size_t>(chin)], chin_now);
    if (distance > widest_distance) {
      widest_distance = distance;
      figures.widest_frame = f;
      if (widest) *widest = p;
    }
  }
  return figures;
}

// The widest jaw frame, front and side, grey, with the folded triangles red: beside the scene, and in
// $FACEWARP_PICTURES when set.
void save_widest_frame(const StudioSession& s, const std::vector<glm::dvec3>& positions, const std::string& stem) {
  Mesh deformed = s.pipeline().mesh;
  deformed.positions = positions;
  std::vector<std::array<int, 3>> colours(deformed.positions.size(), {200, 200, 200});
  std::vector<std::filesystem::path> folders = {s.scene().path.parent_path()};
  if (const char* pictures = std::getenv("FACEWARP_PICTURES")) folders.push_back(pictures);
  for (const auto& folder : folders) {
    std::filesystem::create_directories(folder);
    MeshView front;
    front.title = stem + ": widest jaw frame, front";
    MeshView side;
    side.right = {0, 0, 1};
    side.forward = {-1, 0, 0};
    side.title = stem + ": widest jaw frame, side";
    for (const auto& [view, name] : {std::pair{front, "front"}, std::pair{side, "side"}})
      if (auto saved = save_mesh_picture(folder / (stem + "_" + name + ".png"), deformed, colours, view); !saved)
        throw std::runtime_error(saved.error().message);
  }
}

void check_real_take(const std::filesystem::path& bare, const std::map<std::string, int>& landmarks,
                     const std::string& stem) {
  auto session = StudioSession::open(bare);
  ASSERT_TRUE(session.ok()) << session.error().message;
  StudioSession& s = **session;
  int actions = 0;
  const std::string take = (test::data_dir() / "mocap/animface/JawMoCap.trc").string();
  std::string layout;
  const std::string attached = set_up(s, load(bare), take, actions, landmarks, &layout);
  std::cout << attached << "\n" << layout << "\n";
  EXPECT_NE(layout.find("another performer's face"), std::string::npos) << layout;

  EXPECT_LE(actions, 20);
  ASSERT_TRUE(s.animation().has_value());
  // Every take marker drives a scene marker: paired by place, or added where it is on this head.
  EXPECT_TRUE(s.animation()->unused.empty()) << fmt::format("{}", fmt::join(s.animation()->unused, ", "));
  std::vector<glm::dvec3> widest;
  const TakeFigures figures = play_real_take(s, "Chin", &widest);
  std::cout << fmt::format(
      "{}: {} frames, {} with a folded triangle away from the lips and eyelids (at most {} at "
      "once), largest edge stretch {:.2f}x; widest jaw at frame {}\n",
      stem, figures.frames, figures.folded_frames, figures.most_folded, figures.worst_stretch, figures.widest_frame);
  save_widest_frame(s, widest, stem);
  EXPECT_LE(figures.folded_frames, figures.frames / 100);
  EXPECT_LE(figures.worst_stretch, 3.0);
}

TEST_F(UnpreparedHead, TheRealJawMoCapTakePlaysOnABareIdentity000) {
  check_real_take(bare_identity(test::temporary_dir()), ict_landmarks, "identity000_jawmocap");
}

TEST_F(UnpreparedHead, TheRealJawMoCapTakePlaysOnTheBareMediaPipeFace) {
  FACEWARP_REQUIRE_DATA("meshes/mediapipe/canonical_face_model.obj");
  const auto dir = test::temporary_dir();
  std::filesystem::copy_file(test::data_dir() / "meshes/mediapipe/canonical_face_model.obj", dir / "face.obj");
  check_real_take(dir / "face.obj", mediapipe_landmarks, "mediapipe_jawmocap");
}

// scenes/identity000_jawmocap.json is what that set-up saves (markers the take's own, the band, the take's
// table in scenes/animface.names.json, which every AnimFace take can use): it reads its table from the
// file and plays the take with every take marker driving a scene marker.
TEST_F(UnpreparedHead, TheShippedSceneOfABareHeadReadsItsNameTableFile) {
  auto scene = load_scene(test::source_dir() / "scenes/identity000_jawmocap.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->animation_options.names_file, "animface.names.json");
  EXPECT_EQ(scene->deformer.fade, 0.3);
  auto table = load_name_table(test::source_dir() / "scenes/animface.names.json");
  ASSERT_TRUE(table.ok()) << table.error().message;
  EXPECT_EQ(scene->animation_options.names, *table);
  auto session = StudioSession::open(test::source_dir() / "scenes/identity000_jawmocap.json");
  ASSERT_TRUE(session.ok()) << session.error().message;
  ASSERT_TRUE((*session)->load_animation().ok());
  EXPECT_TRUE((*session)->animation()->unused.empty());
  EXPECT_EQ(std::count_if((*session)->animation()->source.begin(), (*session)->animation()->source.end(),
                          [](int m) { return m >= 0; }),
            41);
}

}  // namespace
}  // namespace facewarp
