// The BIDS deformer on the default scene: the rest pose comes back, rigid motions stay rigid, moving a
// marker changes only the patches around it, and the deformed mesh stays continuous.
#include <random>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include "app/pipeline.h"
#include "geometry/bids_deformer.h"
#include "test_support.h"

namespace facewarp {
namespace {

struct Fixture {
  ScenePipeline pipeline;
  std::unique_ptr<BidsDeformer> deformer;
  double diagonal = 0.0;
};

const Fixture& default_fixture() {
  static Fixture fixture = [] {
    Fixture f;
    auto pipeline = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
    if (!pipeline) throw std::runtime_error(pipeline.error().message);
    f.pipeline = std::move(*pipeline);
    f.deformer = std::make_unique<BidsDeformer>(f.pipeline.surface->surface, f.pipeline.binding->binding,
                                                f.pipeline.mesh, f.pipeline.surface->offsets);
    f.diagonal = f.pipeline.mesh.bounding_diagonal();
    return f;
  }();
  return fixture;
}

double max_distance(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, glm::length(a[i] - b[i]));
  return worst;
}

TEST(BidsDeformer, BindingCoversTheDefaultFace) {
  const auto& binding = default_fixture().pipeline.binding->binding;
  EXPECT_EQ(binding.vertices.size(), default_fixture().pipeline.mesh.positions.size());
  EXPECT_GT(binding.counts[static_cast<int>(BindStatus::bound)], 2500);  // the shell beyond the mask is outside
  // Every vertex of the face (the scene's region) reaches a marker; the mouth interior beyond it is
  // the pieces' to move.
  size_t region = 0;
  for (const auto& range : default_fixture().pipeline.scene.region) region += range[1] - range[0] + 1;
  ASSERT_GT(region, 0u);
  EXPECT_EQ(binding.counts[static_cast<int>(BindStatus::rigid)], static_cast<int>(binding.vertices.size() - region));
}

TEST(BidsDeformer, RestPoseIsReproduced) {
  const Fixture& f = default_fixture();
  f.deformer->deform(f.pipeline.topology.markers.positions);
  EXPECT_LT(max_distance(f.deformer->positions(), f.pipeline.mesh.positions), 1e-6 * f.diagonal);
  EXPECT_LT(max_distance(f.deformer->positions(), f.pipeline.mesh.positions), 1e-10 * f.diagonal);  // in fact
  auto rest_normals = vertex_normals(f.pipeline.mesh);
  EXPECT_LT(max_distance(f.deformer->normals(), rest_normals), 1e-9);
}

TEST(BidsDeformer, RigidMotionsAreRigid) {
  const Fixture& f = default_fixture();
  std::mt19937 random(11);
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    glm::dquat rotation =
        glm::angleAxis(angle(random), glm::normalize(glm::dvec3(angle(random), angle(random), angle(random))));
    glm::dvec3 shift(5 * angle(random), 5 * angle(random), 5 * angle(random));
    std::vector<glm::dvec3> markers, expected, expected_normals;
    for (const auto& p : f.pipeline.topology.markers.positions) markers.push_back(rotation * p + shift);
    for (const auto& p : f.pipeline.mesh.positions) expected.push_back(rotation * p + shift);
    for (const auto& n : vertex_normals(f.pipeline.mesh)) expected_normals.push_back(rotation * n);
    f.deformer->deform(markers);
    EXPECT_LT(max_distance(f.deformer->positions(), expected), 1e-6 * f.diagonal) << "trial " << trial;
    EXPECT_LT(max_distance(f.deformer->normals(), expected_normals), 1e-6) << "trial " << trial;
  }
}

// Sect. 2.5: a marker's influence ends at the macro-patches incident to it and those next to them.
TEST(BidsDeformer, MovingOneMarkerIsLocal) {
  const Fixture& f = default_fixture();
  const auto& mesh = f.pipeline.surface->surface.mesh();
  int marker = f.pipeline.scene.marker_index("cheek_L");
  ASSERT_GE(marker, 0);
  // The control vertices that move: the marker, and the Steiner points whose parent curves use a
  // normal that changes (a parent next to a moving vertex). The patches that change are those with a
  // corner next to a moving vertex.
  std::vector<bool> moving(mesh.vertex_count, false), near_vertex(mesh.vertex_count, false);
  std::vector<bool> near_triangle(mesh.triangles.size(), false);
  moving[marker] = true;
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& t : mesh.triangles)
      if (moving[t[0]] || moving[t[1]] || moving[t[2]])
        for (int v : t) near_vertex[v] = true;
    for (size_t k = 0; k < mesh.steiner.size(); ++k) {
      int v = mesh.marker_count + static_cast<int>(k);
      if (!moving[v] && (near_vertex[mesh.steiner[k].a] || near_vertex[mesh.steiner[k].b])) moving[v] = grew = true;
    }
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int v : mesh.triangles[t]) near_triangle[t] = near_triangle[t] || near_vertex[v];

  f.deformer->deform(f.pipeline.topology.markers.positions);
  auto rest = f.deformer->positions();
  auto markers = f.pipeline.topology.markers.positions;
  markers[marker] += glm::dvec3(0.4, 0.3, -0.2);
  f.deformer->deform(markers);
  const auto& binding = f.pipeline.binding->binding;
  int inside = 0, moved_inside = 0;
  for (size_t v = 0; v < rest.size(); ++v) {
    const auto& b = binding.vertices[v];
    if (b.status != BindStatus::bound) continue;  // the others follow the markers' rigid motion
    double moved = glm::length(f.deformer->positions()[v] - rest[v]);
    if (near_triangle[b.patch / 3]) {
      ++inside;
      moved_inside += moved > 1e-9;
    } else {
      EXPECT_EQ(moved, 0.0) << "vertex " << v << " far from the marker moved";
    }
  }
  EXPECT_GT(inside, 50);
  EXPECT_GT(moved_inside, inside / 2);
}

// No tears: under a strong smile and jaw opening, no mesh edge stretches or shrinks wildly, whether its
// ends are bound to one micro-patch or to two.
TEST(BidsDeformer, DeformedMeshStaysContinuous) {
  const Fixture& f = default_fixture();
  auto markers = f.pipeline.topology.markers.positions;
  for (size_t m = 0; m < markers.size(); ++m) {
    const std::string& name = f.pipeline.scene.markers[m].name;
    if (name.rfind("lip_corner", 0) == 0) markers[m] += glm::dvec3(name.ends_with("_L") ? 0.5 : -0.5, 0.6, -0.3);
    if (name == "chin" || name == "lip_lower" || name.rfind("jaw_", 0) == 0) markers[m].y -= 1.2;
  }
  f.deformer->deform(markers);
  const auto& binding = f.pipeline.binding->binding;
  double worst_same = 1.0, worst_across = 1.0;
  for (const auto& t : f.pipeline.mesh.triangles)
    for (int i = 0; i < 3; ++i) {
      int a = t[i], b = t[(i + 1) % 3];
      if (binding.vertices[a].status != BindStatus::bound || binding.vertices[b].status != BindStatus::bound) continue;
      double rest = glm::length(f.pipeline.mesh.positions[a] - f.pipeline.mesh.positions[b]);
      double now = glm::length(f.deformer->positions()[a] - f.deformer->positions()[b]);
      double ratio = std::max(now / rest, rest / now);
      double& worst = binding.vertices[a].patch == binding.vertices[b].patch ? worst_same : worst_across;
      worst = std::max(worst, ratio);
    }
  // The mouth opens and its corners stretch; a vertex bound to the wrong lip or a tear at a patch
  // border would stretch an edge many times over.
  EXPECT_LT(worst_same, 5.0);
  EXPECT_LT(worst_across, 5.0);
  // The deformed surface itself is C0 along every macro-edge.
  const ControlSurface& deformed = f.deformer->surface();
  const ControlMesh& control = deformed.mesh();
  for (size_t e = 0; e < control.edges.size(); ++e) {
    auto [t0, t1] = control.edge_triangles[e];
    if (t1 < 0) continue;
    for (double along : {0.2, 0.5, 0.8}) {
      auto weights = [&](int t) {
        return weights_on_edge(control, t, control.edges[e][0], control.edges[e][1], along);
      };
      EXPECT_LT(glm::length(deformed.evaluate(t0, weights(t0)).position - deformed.evaluate(t1, weights(t1)).position),
                1e-12 * f.diagonal);
    }
  }
}

// Vertices a later layer places (the mesh's pieces) are left out: the others come out exactly as
// without skipping, the skipped ones keep what they held.
TEST(BidsDeformer, SkippedVerticesAreLeftAndTheOthersUnchanged) {
  const Fixture& f = default_fixture();
  BidsDeformer some(f.pipeline.surface->surface, f.pipeline.binding->binding, f.pipeline.mesh,
                    f.pipeline.surface->offsets, 2);
  std::vector<bool> skipped(f.pipeline.mesh.positions.size(), false);
  for (size_t i = 0; i < skipped.size(); i += 4) skipped[i] = true;
  some.skip_vertices(skipped);
  auto markers = f.pipeline.topology.markers.positions;
  for (auto& m : markers) m += glm::dvec3(0.1 * m.y, 0.05 * m.x, 0.3);
  f.deformer->deform(markers);
  some.deform(markers);
  int moved = 0;
  for (size_t i = 0; i < skipped.size(); ++i) {
    if (skipped[i]) {
      EXPECT_EQ(some.positions()[i], f.pipeline.mesh.positions[i]) << i;
      continue;
    }
    EXPECT_EQ(some.positions()[i], f.deformer->positions()[i]) << i;
    EXPECT_EQ(some.normals()[i], f.deformer->normals()[i]) << i;
    moved += some.positions()[i] != f.pipeline.mesh.positions[i];
  }
  EXPECT_GT(moved, 1000);
}

}  // namespace
}  // namespace facewarp
