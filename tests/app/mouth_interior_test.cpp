// The procedural head with a mouth interior (HeadOptions::mouth_interior), played by its own synthetic
// performance under every deformer: the lower teeth move exactly as the jaw's markers do, the socket's rim
// stays on the lips at every frame (left rigid it would stay behind), and the socket behind the rim
// stretches little.
#include <algorithm>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "app/default_scene.h"
#include "app/pipeline.h"
#include "app/scene_deformer.h"
#include "geometry/mesh_io.h"
#include "geometry/trc.h"
#include "test_support.h"

namespace facewarp {
namespace {

TEST(MouthInterior, TheTeethFollowTheJawAndTheSocketTheLipsInTheDefaultPerformance) {
  HeadOptions options;
  options.mouth_interior = true;
  const ProceduralHead head = make_procedural_head(options);
  ASSERT_GT(head.socket[0], 0);
  ASSERT_EQ(head.socket[0], head.face_vertices);
  const auto dir = test::temporary_dir();
  ASSERT_TRUE(save_obj(dir / "default_head.obj", head.mesh).ok());
  ASSERT_TRUE(save_trc(dir / "default_take.trc", default_performance(head)).ok());
  const Scene scene = default_scene(head);
  ASSERT_EQ(scene.pieces.size(), 3u);
  ASSERT_TRUE(save_scene(scene, dir / "default.json").ok());
  auto pipeline = run_pipeline(dir / "default.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const Mesh& rest = pipeline->mesh;
  const MarkerTake take = default_performance(head);
  const double diagonal = rest.bounding_diagonal();

  // The rim's own vertices and the lips' border vertices at the same places.
  std::vector<std::pair<int, int>> rim;
  for (int v = head.socket[0]; v <= head.socket[1]; ++v)
    for (int u = 0; u < head.face_vertices; ++u)
      if (glm::distance(rest.positions[v], rest.positions[u]) < 1e-12) rim.emplace_back(v, u);
  ASSERT_GT(rim.size(), 20u);
  std::vector<char> on_rim(rest.positions.size(), 0);
  for (auto [v, u] : rim) on_rim[v] = 1;
  std::vector<int> jaw;
  for (const auto& name : scene.motions[1].markers) jaw.push_back(scene.marker_index(name));

  Scene bare = scene;
  bare.pieces.clear();
  for (DeformerKind kind : {DeformerKind::shell, DeformerKind::bids, DeformerKind::rbf}) {
    SCOPED_TRACE(to_string(kind));
    auto with = make_scene_deformer(*pipeline, DeformerSpec{kind});
    auto without = make_deformer(DeformerSpec{kind},
                                 {bare, rest, pipeline->topology, &*pipeline->surface, &pipeline->binding->binding});
    ASSERT_TRUE(with.ok()) << with.error().message;
    ASSERT_TRUE(without.ok()) << without.error().message;
    // Before its first frame the deformer with the pieces holds the rest pose, as every deformer does
    // (the studio sizes its per-vertex data from it).
    ASSERT_EQ((*with)->positions().size(), rest.positions.size());
    ASSERT_EQ((*with)->normals().size(), rest.positions.size());
    for (size_t v = 0; v < rest.positions.size(); ++v)
      ASSERT_LT(glm::distance((*with)->positions()[v], rest.positions[v]), 1e-9 * diagonal) << v;
    double teeth = 0.0, attached = 0.0, gap_without = 0.0, stretch_with = 0.0, lips = 0.0;
    for (size_t f = 0; f < take.frames.size(); f += 4) {
      const auto& markers = take.frames[f];
      (*with)->deform(markers);
      (*without)->deform(markers);
      std::vector<glm::dvec3> jaw_rest, jaw_now;
      for (int m : jaw) {
        jaw_rest.push_back(pipeline->topology.markers.positions[m]);
        jaw_now.push_back(markers[m]);
      }
      const RigidTransform motion = best_rigid_transform(jaw_rest, jaw_now);
      for (int v = head.lower_teeth[0]; v <= head.lower_teeth[1]; ++v)
        teeth = std::max(teeth, glm::distance((*with)->positions()[v], motion.apply(rest.positions[v])));
      for (auto [v, u] : rim) {
        attached = std::max(attached, glm::distance((*with)->positions()[v], (*with)->positions()[u]));
        gap_without = std::max(gap_without, glm::distance((*without)->positions()[v], (*without)->positions()[u]));
      }
      for (size_t t = 0; t < rest.triangles.size(); ++t) {
        const auto& c = rest.triangles[t];
        if (c[0] < head.socket[0] || c[0] > head.socket[1]) continue;
        for (int k = 0; k < 3; ++k) {
          int a = c[k], b = c[(k + 1) % 3];
          double stretch = glm::distance((*with)->positions()[a], (*with)->positions()[b]) /
                           glm::distance(rest.positions[a], rest.positions[b]);
          // The rim's own edges are the lips' border: they stretch as the lips do.
          (on_rim[a] && on_rim[b] ? lips : stretch_with) =
              std::max(on_rim[a] && on_rim[b] ? lips : stretch_with, stretch);
        }
      }
    }
    EXPECT_LT(teeth, 1e-9 * diagonal);
    EXPECT_LT(attached, 1e-9 * diagonal);
    if (kind != DeformerKind::rbf) {  // RBF moves every vertex, the rim too
      EXPECT_GT(gap_without, 0.02 * diagonal);
    }
    RecordProperty(std::string(to_string(kind)) + "_socket_stretch", std::to_string(stretch_with));
    EXPECT_LT(stretch_with, 2.0);
    // Under the deformers of the region, no more than the lips' border it hangs from (RBF's lips stretch
    // less: its field is smooth across the mouth's opening, which the others keep open).
    if (kind != DeformerKind::rbf) {
      EXPECT_LT(stretch_with, lips);
    }
  }
}

// The head's parts are named materials of its OBJ; the default scene's pieces name them, and a piece naming
// a group the file does not have is an error at binding that lists the groups it has.
TEST(MouthInterior, ThePiecesAreTheHeadsNamedMaterials) {
  HeadOptions options;
  options.mouth_interior = true;
  const ProceduralHead head = make_procedural_head(options);
  const auto dir = test::temporary_dir();
  ASSERT_TRUE(save_obj(dir / "default_head.obj", head.mesh).ok());
  auto mesh = load_mesh(dir / "default_head.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(group_names(*mesh), (std::vector<std::string>{"face", "mouth_socket", "upper_teeth", "lower_teeth"}));
  auto range_of = [](const std::array<int, 2>& range) {
    std::vector<int> vertices;
    for (int v = range[0]; v <= range[1]; ++v) vertices.push_back(v);
    return vertices;
  };
  EXPECT_EQ(group_vertices(*mesh, "mouth_socket"), range_of(head.socket));
  EXPECT_EQ(group_vertices(*mesh, "upper_teeth"), range_of(head.upper_teeth));
  EXPECT_EQ(group_vertices(*mesh, "lower_teeth"), range_of(head.lower_teeth));
  EXPECT_EQ(group_vertices(*mesh, "face"), range_of({0, head.face_vertices - 1}));

  Scene scene = default_scene(head);
  ASSERT_TRUE(save_trc(dir / "default_take.trc", default_performance(head)).ok());
  ASSERT_EQ(scene.pieces.size(), 3u);
  EXPECT_EQ(scene.pieces[2].groups, std::vector<std::string>{"lower_teeth"});
  EXPECT_TRUE(scene.pieces[2].vertices.empty());
  scene.pieces[2].groups = {"lower_tooth"};
  ASSERT_TRUE(save_scene(scene, dir / "misnamed.json").ok());
  auto pipeline = run_pipeline(dir / "misnamed.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto deformer = make_scene_deformer(*pipeline);
  ASSERT_FALSE(deformer.ok());
  EXPECT_NE(deformer.error().message.find("piece 'lower teeth' names group 'lower_tooth', which the mesh file does "
                                          "not have (it has: face, mouth_socket, upper_teeth, lower_teeth)"),
            std::string::npos)
      << deformer.error().message;
}

}  // namespace
}  // namespace facewarp
