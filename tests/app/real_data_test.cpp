// Real third-party faces from ../shared/data: the ICT neutral head (its 68 landmarks plus extra
// markers and mouth/eye/mask loops) and the MediaPipe canonical face, both through scenes/ files.
#include <numeric>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/pipeline.h"
#include "app/scene_deformer.h"
#include "app/scene_examples.h"
#include "app/scene_pieces.h"
#include "app/topology_checks.h"
#include "app/topology_picture.h"
#include "geometry/bids_deformer.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/rbf_deformer.h"
#include "test_support.h"

namespace facewarp {
namespace {

void check_real_scene(const std::string& scene_name) {
  for (bool mirror : {false, true}) {
    for (auto mode : {TopologyMode::conforming, TopologyMode::constrained}) {
      SCOPED_TRACE(scene_name + (mirror ? " mirrored " : " ") + to_string(mode));
      auto built = test::build_scene(test::source_dir() / "scenes" / scene_name, mirror, mode);
      test::expect_face_topology(built);
      EXPECT_EQ(built.topology.topology.euler_characteristic(), -2);
      auto dir = test::temporary_dir();
      ASSERT_TRUE(save_domain_picture(dir / "topology.png", domain_picture(built.topology, built.scene)).ok());
      EXPECT_GT(std::filesystem::file_size(dir / "topology.png"), 10000u);
    }
  }
}

TEST(RealData, IctNeutralHead) {
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  check_real_scene("ict_neutral.json");
}

TEST(RealData, MediaPipeCanonicalFace) {
  FACEWARP_REQUIRE_DATA("meshes/mediapipe/canonical_face_model.obj");
  check_real_scene("mediapipe.json");
}

}  // namespace
}  // namespace facewarp

namespace facewarp {
namespace {

// The ICT head driven by markers taken from its own expression shapes: the rest pose comes back, and
// under jawOpen BIDS (which keeps the lips apart) is closer to the ground truth than RBF, its worst
// vertex within 1.2 cm.
TEST(RealData, IctDeformationAgainstGroundTruth) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  auto pipeline = run_pipeline(test::source_dir() / "scenes/ict_neutral.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const Mesh& neutral = pipeline->mesh;
  BidsDeformer deformer(pipeline->surface->surface, pipeline->binding->binding, neutral, pipeline->surface->offsets);
  deformer.deform(pipeline->topology.markers.positions);
  double diagonal = neutral.bounding_diagonal(), worst = 0.0;
  for (size_t v = 0; v < neutral.positions.size(); ++v)
    worst = std::max(worst, glm::length(deformer.positions()[v] - neutral.positions[v]));
  EXPECT_LT(worst, 1e-6 * diagonal);

  auto target = load_mesh(test::data_dir() / "ict/expressions/jawOpen.obj.gz");
  ASSERT_TRUE(target.ok()) << target.error().message;
  ASSERT_EQ(target->positions.size(), neutral.positions.size());
  std::vector<glm::dvec3> markers;
  for (const auto& p : pipeline->topology.markers.points) markers.push_back(evaluate(*target, p));
  deformer.deform(markers);
  auto rbf = make_rbf_deformer(pipeline->topology.markers.positions, neutral.positions);
  ASSERT_TRUE(rbf.ok()) << rbf.error().message;
  std::vector<glm::dvec3> rbf_positions(neutral.positions.size());
  rbf->deform(markers, rbf_positions);
  double bids_error = 0.0, rbf_error = 0.0, bids_worst = 0.0;
  int scored = 0;
  for (size_t v = 0; v < neutral.positions.size(); ++v) {
    const auto& b = pipeline->binding->binding.vertices[v];
    if (b.status == BindStatus::rigid || b.weight < 1.0) continue;
    bids_error += glm::length(deformer.positions()[v] - target->positions[v]);
    bids_worst = std::max(bids_worst, glm::length(deformer.positions()[v] - target->positions[v]));
    rbf_error += glm::length(rbf_positions[v] - target->positions[v]);
    ++scored;
  }
  ASSERT_GT(scored, 4000);
  bids_error /= scored;
  rbf_error /= scored;
  EXPECT_LT(bids_error, 0.1);  // cm: under 1 mm on average
  EXPECT_LT(bids_error, 0.7 * rbf_error);
  // The lower lip's top, which curls above the corner-to-corner chord, binds to the lower lip: bound to
  // the upper lip's patches by a mouth corner, it stayed 3.2 cm above where the jaw takes it.
  RecordProperty("bids_worst_jawOpen_cm", std::to_string(bids_worst));
  EXPECT_LT(bids_worst, 1.2);
}

// The ICT head's pieces (scenes/ict_neutral.json): under its own jaw poses the mouth socket, the gums and
// tongue and the lower teeth move towards the ground truth, the upper teeth and the eyes' pieces stay with
// the skull, and every piece moves rigidly with the head.
TEST(RealData, IctPiecesFollowTheJaw) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  auto pipeline = run_pipeline(test::source_dir() / "scenes/ict_neutral.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const Mesh& neutral = pipeline->mesh;
  Scene bare = pipeline->scene;
  bare.pieces.clear();
  DeformerSpec pieces_only = pipeline->scene.deformer;  // the expressions are the scene's examples too
  pieces_only.examples = false;
  auto with = make_scene_deformer(*pipeline, pieces_only);
  auto without = make_deformer(pipeline->scene.deformer,
                               {bare, neutral, pipeline->topology, &*pipeline->surface, &pipeline->binding->binding});
  ASSERT_TRUE(with.ok()) << with.error().message;
  ASSERT_TRUE(without.ok()) << without.error().message;
  ASSERT_NE(piece_motions(**with), nullptr);
  auto range = [&](const std::string& name) {
    for (const auto& piece : pipeline->scene.pieces)
      if (piece.name == name) {
        auto vertices = piece_vertices(piece, neutral);
        EXPECT_TRUE(vertices.ok()) << vertices.error().message;
        return vertices.ok() ? *vertices : std::vector<int>{};
      }
    ADD_FAILURE() << "no piece " << name;
    return std::vector<int>{};
  };
  auto mean_error = [&](MeshDeformer& deformer, const Mesh& target, const std::vector<int>& vertices) {
    double sum = 0.0;
    for (int v : vertices) sum += glm::distance(deformer.positions()[v], target.positions[v]);
    return 10.0 * sum / std::max<double>(1.0, static_cast<double>(vertices.size()));  // mm
  };
  for (const char* pose : {"jawOpen", "jawLeft"}) {
    SCOPED_TRACE(pose);
    auto target = load_mesh(test::data_dir() / fmt::format("ict/expressions/{}.obj.gz", pose));
    ASSERT_TRUE(target.ok()) << target.error().message;
    std::vector<glm::dvec3> markers;
    for (const auto& p : pipeline->topology.markers.points) markers.push_back(evaluate(*target, p));
    (*with)->deform(markers);
    (*without)->deform(markers);
    for (const char* piece : {"mouth socket", "gums and tongue", "lower teeth"}) {
      SCOPED_TRACE(piece);
      double after = mean_error(**with, *target, range(piece)), before = mean_error(**without, *target, range(piece));
      EXPECT_LT(after, 0.6 * before);
    }
    for (const char* piece : {"upper teeth", "eye socket left", "eyelashes"}) {
      SCOPED_TRACE(piece);
      EXPECT_LT(mean_error(**with, *target, range(piece)), 0.2);
    }
  }
  // Rigid head motion: every vertex of every piece moves rigidly.
  const RigidTransform head{glm::dmat3(glm::dvec3(0.8, 0.6, 0.0), glm::dvec3(-0.6, 0.8, 0.0), glm::dvec3(0, 0, 1)),
                            {3.0, -1.0, 2.0}};
  std::vector<glm::dvec3> markers;
  for (const auto& p : pipeline->topology.markers.positions) markers.push_back(head.apply(p));
  (*with)->deform(markers);
  double worst = 0.0;
  for (const auto& piece : pipeline->scene.pieces) {
    const std::vector<int> vertices = *piece_vertices(piece, neutral);
    for (int v : vertices)
      worst = std::max(worst, glm::distance((*with)->positions()[v], head.apply(neutral.positions[v])));
  }
  EXPECT_LT(worst, 1e-6 * neutral.bounding_diagonal());
}

// Suggested from the geometry alone (the ICT scene without its pieces): the lower teeth with the jaw, the
// upper teeth and the eyes with the head, the gums and tongue between, the socket and the eye pieces
// following the skin; the suggestion makes a scene that moves.
TEST(RealData, IctPiecesSuggestedFromTheGeometry) {
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  auto pipeline = run_pipeline(test::source_dir() / "scenes/ict_neutral.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  Scene bare = pipeline->scene;
  bare.pieces.clear();
  bare.motions.clear();
  PieceSuggestion suggestion = suggest_pieces(bare, pipeline->mesh, pipeline->topology);
  auto piece_of = [&](int vertex) -> const PieceSpec* {
    for (const auto& piece : suggestion.pieces) {
      const std::vector<int> vertices = *piece_vertices(piece, pipeline->mesh);
      if (std::binary_search(vertices.begin(), vertices.end(), vertex)) return &piece;
    }
    return nullptr;
  };
  auto motion_of = [&](int vertex) -> std::string {
    const PieceSpec* piece = piece_of(vertex);
    if (!piece) return "none";
    return piece->kind == PieceMotion::Kind::deformer ? "deformer" : fmt::format("{}", fmt::join(piece->motions, "+"));
  };
  // Named as the file names its parts (ICT: by material), the whole material by its name where a piece
  // is all of it; the teeth, one material, split by how they move; a piece of the mesh that spans two
  // materials split between them.
  auto name_of = [&](int vertex) { return piece_of(vertex) ? piece_of(vertex)->name : std::string("none"); };
  EXPECT_EQ(name_of(20300), "M_Teeth (with the jaw)");
  EXPECT_EQ(name_of(18200), "M_Teeth (with the head)");
  EXPECT_EQ(name_of(16000), "M_GumsTongue");
  EXPECT_EQ(piece_of(16000)->groups, std::vector<std::string>{"M_GumsTongue"});
  EXPECT_EQ(name_of(25351), "M_EyeLashes");
  EXPECT_EQ(piece_of(25351)->groups, std::vector<std::string>{"M_EyeLashes"});          // also the lashes that share
  EXPECT_EQ(piece_of(24600)->groups, std::vector<std::string>{"M_LacrimalFluid"});      // the lacrimal's component
  for (int v : {19247, 20300, 21450}) EXPECT_EQ(motion_of(v), "jaw") << v;              // lower teeth
  for (int v : {17039, 18200, 19246}) EXPECT_EQ(motion_of(v), "head") << v;             // upper teeth
  for (int v : {21451, 23021}) EXPECT_EQ(motion_of(v), "head") << v;                    // eyeballs
  for (int v : {14062, 16000, 17038}) EXPECT_EQ(motion_of(v), "jaw+head") << v;         // gums and tongue
  for (int v : {11248, 13293, 13294, 25351}) EXPECT_EQ(motion_of(v), "deformer") << v;  // socket, eye socket, lashes
  EXPECT_EQ(motion_of(100), "none");                                                    // the region
  ASSERT_EQ(suggestion.motions.size(), 2u);
  EXPECT_EQ(suggestion.motions[0].name, "head");
  EXPECT_EQ(std::count(suggestion.motions[0].markers.begin(), suggestion.motions[0].markers.end(), "brow_mid_L"), 0);
  EXPECT_EQ(std::count(suggestion.motions[1].markers.begin(), suggestion.motions[1].markers.end(), "chin"), 1);
  bare.motions = suggestion.motions;
  bare.pieces = suggestion.pieces;
  auto moved = make_scene_piece_motions(bare, pipeline->mesh, pipeline->topology.markers.positions);
  ASSERT_TRUE(moved.ok()) << moved.error().message;
  EXPECT_EQ(moved->report().pieces.size(), suggestion.pieces.size());  // every vertex outside the region named
}

// `facewarp bind` says which motion each piece got, on the terminal and in its report.
TEST(RealData, BindReportsEachPiecesMotion) {
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  auto report = test::temporary_dir() / "bind.json";
  auto run = test::run("bind " + test::quoted(test::source_dir() / "scenes/ict_neutral.json") + " --report " +
                       test::quoted(report));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("piece 'lower teeth' (2204 vertices): rigid with jaw"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("piece 'gums and tongue' (2977 vertices): a blend of jaw and head by distance"),
            std::string::npos);
  EXPECT_NE(run.output.find("piece 'mouth socket' (2046 vertices): follows the deformer from 74 border vertices"),
            std::string::npos);
  auto text = read_file(report);
  ASSERT_TRUE(text.ok());
  auto document = nlohmann::json::parse(*text);
  ASSERT_TRUE(document.contains("pieces"));
  bool found = false;
  for (const auto& piece : document["pieces"])
    found |= piece["name"] == "upper teeth" && piece["motion"] == "rigid with head" && piece["vertices"] == 2208;
  EXPECT_TRUE(found) << *text;
  // The file's groups, for a piece's "groups".
  EXPECT_NE(run.output.find("the mesh file's groups (a piece's \"groups\"): M_Face (9409 vertices), M_BackHead (5015 "
                            "vertices), M_GumsTongue (2977 vertices), M_Teeth (4412 vertices)"),
            std::string::npos)
      << run.output;
  ASSERT_EQ(document["groups"].size(), 12u);
  EXPECT_EQ(document["groups"][2], nlohmann::json({{"name", "M_GumsTongue"}, {"vertices", 2977}}));
}

// The ICT head's example shapes (its 29 development expressions): an expression left out and rebuilt from
// its markers with the other 28 is no worse than the deformer alone by more than 2 % over the whole head,
// and a mixture of two (every expression an example) is far better.
TEST(RealData, IctExamplesLeftOutAndMixed) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  auto pipeline = run_pipeline(test::source_dir() / "scenes/ict_neutral.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  ASSERT_TRUE(pipeline->examples);
  const ExampleMeshes& all = *pipeline->examples;
  ASSERT_EQ(all.names.size(), 29u);
  DeformerSpec spec = pipeline->scene.deformer;
  ASSERT_TRUE(spec.examples);
  spec.examples = false;
  auto alone = make_scene_deformer(*pipeline, spec, 2);
  ASSERT_TRUE(alone.ok()) << alone.error().message;
  const Mesh& neutral = pipeline->mesh;
  const auto& points = pipeline->topology.markers.points;
  auto index = [&](const std::string& name) {
    return static_cast<size_t>(std::find(all.names.begin(), all.names.end(), name) - all.names.begin());
  };
  // Mean vertex error (mm) of the deformer alone and corrected by `shapes`, for `target` (over `only`'s
  // vertices when given).
  auto errors = [&](const ExampleShapes& shapes, const std::vector<glm::dvec3>& target,
                    const std::vector<int>* only = nullptr) {
    Mesh shape = neutral;
    shape.positions = target;
    std::vector<glm::dvec3> markers;
    for (const auto& p : points) markers.push_back(evaluate(shape, p));
    (*alone)->deform(markers);
    std::vector<glm::dvec3> positions = (*alone)->positions(), normals = (*alone)->normals();
    ExampleFrame frame;
    shapes.coefficients(markers, frame);
    shapes.apply(frame, positions, normals, nullptr);
    double before = 0.0, after = 0.0;
    std::vector<int> every(target.size());
    std::iota(every.begin(), every.end(), 0);
    for (int v : only ? *only : every) {
      before += glm::distance((*alone)->positions()[v], target[v]);
      after += glm::distance(positions[v], target[v]);
    }
    const double count = static_cast<double>((only ? *only : every).size());
    return std::pair{10.0 * before / count, 10.0 * after / count};
  };
  for (const char* name : {"jawOpen", "mouthSmile_L", "browDown_L", "mouthFunnel", "eyeWide_L"}) {
    SCOPED_TRACE(name);
    const size_t j = index(name);
    ASSERT_LT(j, all.names.size());
    ExampleMeshes others = all;
    others.names.erase(others.names.begin() + static_cast<long>(j));
    others.files.erase(others.files.begin() + static_cast<long>(j));
    others.positions.erase(others.positions.begin() + static_cast<long>(j));
    auto shapes = make_scene_example_shapes(pipeline->scene, neutral, others, points, **alone);
    ASSERT_TRUE(shapes.ok()) << shapes.error().message;
    const auto [before, after] = errors(*shapes, all.positions[j]);
    RecordProperty(std::string(name) + "_left_out_mm", fmt::format("{:.4f} -> {:.4f}", before, after));
    EXPECT_LE(after, 1.02 * before);
  }
  auto shapes = make_scene_example_shapes(pipeline->scene, neutral, all, points, **alone);
  ASSERT_TRUE(shapes.ok()) << shapes.error().message;
  EXPECT_EQ(shapes->report().still, std::vector<std::string>{"PupilDilate_L"});
  for (const auto& [a, b] : {std::pair{"jawOpen", "mouthSmile_L"}, std::pair{"browInnerUp_L", "eyeBlink_L"}}) {
    SCOPED_TRACE(std::string(a) + " + " + b);
    std::vector<glm::dvec3> target = neutral.positions;
    for (size_t v = 0; v < target.size(); ++v)
      target[v] +=
          (all.positions[index(a)][v] - neutral.positions[v]) + (all.positions[index(b)][v] - neutral.positions[v]);
    const auto [before, after] = errors(*shapes, target);
    EXPECT_LT(after, 0.85 * before);
    if (std::string(a) == "jawOpen") {  // the lower teeth follow the jaw's sculpt within 1 mm
      std::vector<int> teeth;
      for (const PieceSpec& piece : pipeline->scene.pieces)
        if (piece.name == "lower teeth") teeth = *piece_vertices(piece, pipeline->mesh);
      ASSERT_FALSE(teeth.empty());
      const auto [teeth_before, teeth_after] = errors(*shapes, target, &teeth);
      RecordProperty("lower_teeth_jawOpen_mouthSmile_mm", fmt::format("{:.3f} -> {:.3f}", teeth_before, teeth_after));
      EXPECT_GT(teeth_before, 5.0);
      EXPECT_LT(teeth_after, 1.0);
    }
  }
}

}  // namespace
}  // namespace facewarp
