// A scene's pipeline on the GPU, shared by `facewarp render` and the studio: the deformer it plays, the
// renderer with its textures and wrinkle model, the overlays, the camera, and frames saved as PNG.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline.h"
#include "app/scene_wrinkles.h"
#include "gpu/gl_context.h"
#include "gpu/gpu_deformer.h"
#include "gpu/renderer.h"

namespace facewarp {

// The camera of the scene, or a front view (along the projection's forward direction) framing the mesh.
OrbitCamera scene_camera(const ScenePipeline& pipeline, double aspect);

// A bound scene on the GPU, with the texture directions for strain (the mesh's UVs, or the
// projection's where it has none) and the scene's wrinkle model, if it names one. Needs a current
// context.
struct GpuScene {
  std::unique_ptr<GpuDeformer> deformer;
  std::unique_ptr<Renderer> renderer;
  // The deformer played (play_deformer): BIDS in the vertex shader, the shell from its weights, RBF on
  // the CPU (`warp`); the shell's weights attached in every case for the skin strain, and the scene's
  // pieces moved in the vertex shader (on the CPU with RBF).
  DeformerKind kind = DeformerKind::bids;
  WrinkleWarp warp;
  std::vector<std::array<glm::dvec3, 2>> derivatives;  // per mesh vertex, for the strain's texture frame
  // One frame's markers through the deformer played; BIDS's S' always (it places the overlays).
  void deform(std::span<const glm::dvec3> markers);
};
// Plays BIDS, its strain that of S' (no strain field), until play_deformer().
Expected<GpuScene> make_gpu_scene(const ScenePipeline& pipeline, bool load_wrinkle_model = true);
// Makes the deformer `spec` names (and the strain field: make_wrinkle_warp) and plays it.
Expected<bool> play_deformer(GpuScene& scene, const ScenePipeline& pipeline, const DeformerSpec& spec);
// Loads a wrinkle model (app/scene_wrinkles.h's load_wrinkle_model) for `pipeline`'s scene into its
// GPU scene's renderer.
Expected<bool> set_gpu_wrinkle_model(GpuScene& scene, const ScenePipeline& pipeline,
                                     const std::filesystem::path& model);

// "markers,polyhedron,patches,binding,singular,wireframe" → overlays and shading; an error names the
// unknown word.
Expected<bool> apply_overlay_list(const std::string& list, const ScenePipeline& pipeline, GpuScene& scene,
                                  RenderSettings& settings);

// The binding's status and |h| colours (app/scene_binding.h) as 0..1 floats, one per mesh vertex.
std::vector<std::array<float, 3>> binding_vertex_colours(const Binding& binding);

Expected<bool> save_png(const std::filesystem::path& path, const RgbaImage& image);  // atomic

// An image file (PNG, JPEG, TIFF, EXR) as RGBA.
Expected<RgbaImage> load_image(const std::filesystem::path& path);

}  // namespace facewarp
