// A scene taken through its stages in order (topology → surface → binding), each stage's result kept,
// for the commands that need several of them.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/scene_binding.h"
#include "app/scene_surface.h"
#include "app/scene_topology.h"
#include "geometry/bvh.h"

namespace facewarp {

struct ExampleMeshes;

enum class Stage { topology, surface, binding };

struct ScenePipeline {
  Scene scene;
  Mesh mesh;
  std::unique_ptr<TriangleBvh> bvh;  // over `mesh`; a pointer so that the pipeline can move
  SceneTopology topology;
  std::optional<SceneSurface> surface;
  std::optional<SceneBinding> binding;
  // The scene's example shapes, read with the binding stage (null: none).
  std::shared_ptr<const ExampleMeshes> examples;
  std::vector<std::string> warnings;  // from the scene file and every stage run
};

// A scene's stages kept for a scene that changes: each is rebuilt only when the parts of the scene it
// reads change (the mesh file: everything; units, markers, boundaries, mirroring, projection,
// triangulation: the topology onwards; edge offsets: the surface onwards; the region: the binding),
// compared field by field. A binding is rebuilt from the last one where the surface did not change
// (BindInput::previous), so that a marker drag re-projects only its neighbourhood. The studio's
// session keeps one for its edits; run_pipeline runs one once.
class StageCache {
 public:
  // Loads the scene's mesh, unless it is the one already loaded.
  Expected<bool> load_mesh(const Scene& scene);
  // Brings the stages up to `last` for `scene` (its mesh loaded first). Returns the error of the first
  // stage that fails; the stages after it are then absent.
  std::optional<Error> update(const Scene& scene, Stage last, const BindOptions& options = {});
  // Drops the stages (the mesh stays), e.g. while a scene has too few markers for a topology.
  void clear();

  ScenePipeline& pipeline() { return pipeline_; }
  const ScenePipeline& pipeline() const { return pipeline_; }
  bool has_topology() const { return topology_inputs_.has_value(); }
  // Count loads of a mesh and rebuilds of the binding (for what follows them: GPU data, pictures).
  unsigned long mesh_revision() const { return mesh_revision_; }
  unsigned long binding_revision() const { return binding_revision_; }

 private:
  struct TopologyInputs {
    std::string units;
    std::vector<MarkerSpec> markers;
    std::vector<BoundarySpec> boundaries;
    bool mirror = false;
    std::vector<std::array<std::string, 2>> mirror_pairs;
    ProjectionChoice projection = ProjectionChoice::automatic;
    TopologyMode mode = TopologyMode::conforming;
    bool operator==(const TopologyInputs&) const = default;
  };
  struct SurfaceInputs {
    TopologyInputs topology;
    std::vector<EdgeOffsetSpec> offsets;
    bool operator==(const SurfaceInputs&) const = default;
  };
  struct BindingInputs {
    SurfaceInputs surface;
    std::vector<std::array<int, 2>> region;
    bool operator==(const BindingInputs&) const = default;
  };

  ScenePipeline pipeline_;
  std::filesystem::path mesh_path_;
  std::optional<TopologyInputs> topology_inputs_;
  std::optional<SurfaceInputs> surface_inputs_;
  std::optional<BindingInputs> binding_inputs_;
  std::optional<std::vector<std::string>> example_files_;  // the "examples" the loaded ones were read for
  std::optional<Error> example_error_;                     // why they could not be read
  std::string example_stamp_;  // then: the files' sizes and times (a fix on disk is read again)
  // The last binding and the surface it was made on, for an incremental rebind.
  std::optional<Binding> reuse_binding_;
  std::optional<ControlSurface> reuse_surface_;
  unsigned long mesh_revision_ = 0, binding_revision_ = 0;
};

// Reads the scene (and its mesh) and runs the stages up to and including `last`. Without `examples`, the
// scene's example shapes are left unread (and out of the pipeline's scene): for what only binds.
Expected<ScenePipeline> run_pipeline(const std::filesystem::path& scene_path, Stage last,
                                     const BindOptions& bind_options = {}, bool examples = true);

}  // namespace facewarp
