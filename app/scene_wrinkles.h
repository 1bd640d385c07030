// The wrinkle stage of a scene (Sect. 3): its texture space (the mesh's UVs, or the 2-D projection's
// where it has none), the strain of a pose baked into strain maps, training poses made from ground-
// truth expression meshes (each expression's normals in the tangent frame of the scene deformer's warp
// of its markers), the pose-set file, and the wrinkle model scored against poses it was not fitted to.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "app/pipeline.h"
#include "app/scene_deformer.h"
#include "geometry/mesh_deformer.h"
#include "geometry/shell_deformer.h"
#include "geometry/strain.h"
#include "geometry/texture_space.h"
#include "geometry/wrinkle_model.h"

namespace facewarp {

struct WrinkleSpace {
  Mesh mesh;                    // the scene's mesh, with the UVs used
  bool projected_uvs = false;   // the mesh had none: UVs from the projection's domain
  std::vector<bool> triangles;  // region_triangles: those owning the texels
  TexelCoverage coverage;
  std::vector<std::array<glm::dvec3, 2>> derivatives;  // per vertex ∂x/∂s, ∂x/∂t at rest
  std::vector<TextureDirections> directions;           // per vertex, at its foot on S
  // Per texel: inside a triangle whose three vertices follow S fully (bound, weight 1): where strain
  // maps mean something and the wrinkle model is fitted and scored.
  std::vector<unsigned char> scored;
};
// `pipeline` must have run to the binding stage.
WrinkleSpace make_wrinkle_space(const ScenePipeline& pipeline, int size);
// Per mesh triangle: all three vertices in the scene's region, so the triangle owns its texels (the
// rest of a head may share the face's UVs).
std::vector<bool> region_triangles(const ScenePipeline& pipeline);
// The scene's mesh with the UVs its wrinkle maps use: its own, or the projection's where it has none
// (`projected` says which). The renderer draws this mesh so that its texture coordinates are the maps'.
Mesh wrinkle_mesh(const ScenePipeline& pipeline, bool* projected = nullptr);

// The deformer the wrinkle tier plays and the skin strain it reads. The strain is the thin shell's field
// of the markers whatever the deformer, continuous over the skin (the deformer itself when it is the
// shell; otherwise a shell with its default parameters, made for the strain alone); positions, normals
// and the texture axes are the deformer's. The GPU attaches the same shell (GpuDeformer::attach_shell).
struct WrinkleWarp {
  std::unique_ptr<MeshDeformer> deformer;
  // Null when `deformer` is the shell (or, for a warp made by hand, when the deformer's own strain is
  // wanted).
  std::unique_ptr<ShellDeformer> strain_field;
  // Why there is no strain field when the shell could not be made on this mesh (the strain is then the
  // deformer's own); empty otherwise.
  std::string strain_warning;
  // The shell whose field is the strain; null when there is none.
  const ShellDeformer* shell() const {
    if (strain_field) return strain_field.get();
    return deformer && deformer->kind() == DeformerKind::shell ? static_cast<const ShellDeformer*>(&deformer->base())
                                                               : nullptr;
  }
};
Expected<WrinkleWarp> make_wrinkle_warp(const DeformerSpec& spec, const DeformerSource& source, int threads = 0);
Expected<WrinkleWarp> make_wrinkle_warp(const ScenePipeline& pipeline, const DeformerSpec& spec, int threads = 0);
inline Expected<WrinkleWarp> make_wrinkle_warp(const ScenePipeline& pipeline, int threads = 0) {
  return make_wrinkle_warp(pipeline, pipeline.scene.deformer, threads);
}
// The shell made for the strain of a scene played with `spec`: `spec` itself when it is the shell.
DeformerSpec strain_field_spec(const DeformerSpec& spec);

// A pose in texture space: per-vertex strain and, per texel, the strain and the warped mesh's
// orthonormal tangent frame (T, B along the texture axes pushed onto S', N the deformed normal).
struct PoseBake {
  std::vector<TextureStrain> vertex_strain;
  std::vector<float> strain;  // 3 per texel: ε_ss, ε_tt, γ_st
  std::vector<glm::vec3> tangent, bitangent, normal;
};
// Deforms with the warp (made for the pipeline's mesh) to `markers` and bakes the result.
PoseBake bake_pose(const WrinkleSpace& space, WrinkleWarp& warp, std::span<const glm::dvec3> markers,
                   const StrainOptions& options = {});

// Strain maps as float images (ε_ss, ε_tt, γ_st; 0 outside `scored`) and the compression-modulus
// picture (Fig. 8): |λ_min| of the clamped tensor on a colour ramp up to `range`, black outside.
Expected<bool> save_strain_maps(const std::filesystem::path& dir, const WrinkleSpace& space, const PoseBake& pose,
                                double range = 0.2);

// Per texel, the unit normal of `expression` (same topology as the scene mesh) in the pose's tangent
// frame; (0, 0, 1) outside `scored`.
std::vector<glm::vec3> tangent_space_normals(const WrinkleSpace& space, const PoseBake& pose, const Mesh& expression);

// Training poses: marker positions and the pose's tangent-space normal map (an EXR beside the file).
struct WrinklePose {
  std::string name;
  std::vector<glm::dvec3> markers;  // scene order, scene units
  std::string normal_map;           // relative to the pose file's folder
};
struct WrinklePoseSet {
  std::string scene;
  int size = 0;
  bool projected_uvs = false;
  std::vector<std::string> marker_names;
  std::vector<WrinklePose> poses;
  std::vector<std::string> warnings;  // from making them (not saved)
};
Expected<WrinklePoseSet> load_pose_set(const std::filesystem::path& path);
Expected<bool> save_pose_set(const std::filesystem::path& path, const WrinklePoseSet& set);

// One pose per expression mesh (`*.obj`, `*.obj.gz`) in `expressions`: its markers are the scene
// markers' surface points evaluated on it; written into `out` as poses.json, one <name>.exr (and a
// <name>.png preview) per pose, and mask.png (the scored texels). Calls progress(done, total) after
// each pose.
Expected<WrinklePoseSet> make_expression_poses(const ScenePipeline& pipeline, const std::filesystem::path& expressions,
                                               const std::filesystem::path& out, int size,
                                               const std::function<void(int, int)>& progress = {});

// Mean angle errors (degrees) of one pose against its normal map: the warp alone, i.e. (0, 0, 1) in
// the tangent frame, and the warp with the wrinkle model's normals; over all scored texels, and over
// the detail texels (where the warp alone is off by more than `detail_degrees`).
struct PoseScore {
  std::string name;
  double warp_degrees = 0.0, wrinkles_degrees = 0.0;
  double detail_share = 0.0;  // of the scored texels
  double warp_detail_degrees = 0.0, wrinkles_detail_degrees = 0.0;
};
PoseScore score_pose(const std::string& name, const WrinkleSpace& space, const PoseBake& pose,
                     const WrinkleModel& model, const std::vector<glm::vec3>& target, double detail_degrees = 2.0);

// Side by side, cropped to the scored texels: ground truth, warp only, warp + wrinkles, each shaded by
// a light from the upper left of the face (the projection's frame); below them the pose's compression
// and the two methods' angle errors against the ground truth; one PNG.
Expected<bool> save_comparison_picture(const std::filesystem::path& path, const ScenePipeline& pipeline,
                                       const WrinkleSpace& space, const PoseBake& pose, const WrinkleModel& model,
                                       const std::vector<glm::vec3>& target);

// The model as textures in `dir`: coefficients_<i>.exr (RGBA float) and coefficients_<i>.png (RGBA8,
// see CoefficientTextures), the guard's strain boxes (strain_low.exr, strain_high.exr, RGBA float) and
// wrinkle_model.json, which records the layout, the degrees, the scales, the guard and `fit` (how it
// was fitted) for the renderer.
Expected<bool> save_wrinkle_model(const std::filesystem::path& dir, const WrinkleModel& model,
                                  const nlohmann::json& fit);
// The model's wrinkle_model.json: `path` itself, or inside it when it is a folder.
std::filesystem::path wrinkle_model_file(const std::filesystem::path& path);
// Reads what save_wrinkle_model wrote: `path` is its folder or its wrinkle_model.json (the float
// textures are read). Errors name the file. With `pipeline`, a model whose fit records the other
// texture space (the mesh's UVs or the projection's, `fit.uvs`) than the scene's is an error.
Expected<WrinkleModel> load_wrinkle_model(const std::filesystem::path& path, const ScenePipeline* pipeline = nullptr);
// The degree table as CSV (L, M, N, terms, training and validation ratios) and as a plot: the ratios
// of every {L, M, N}, ordered by terms, the chosen one marked.
Expected<bool> save_degree_table(const std::filesystem::path& csv, const std::filesystem::path& png,
                                 const DegreeSelection& selection);

// The cross-validation table as CSV: regularisation, window, loss, mean and worst ratio (left-out error
// against no change), the worst pose, chosen.
Expected<bool> save_regularisation_table(const std::filesystem::path& csv, const RegularisationSelection& selection);

}  // namespace facewarp
