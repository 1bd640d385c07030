// The renderer: draws a mesh deformed by a GpuDeformer in one draw call, with skin shading (diffuse
// texture and tangent-space normal map where the mesh has them), MSAA, and overlays — markers, the
// control polyhedron, micro-patch borders, per-vertex colours (binding status, |h|), singular vertices,
// wireframe. Lights are fixed to the camera (docs/RENDERING.md). Offscreen targets give RGBA images.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "geometry/camera.h"
#include "geometry/expected.h"
#include "gpu/gpu_deformer.h"
#include "gpu/shader.h"

namespace facewarp {

struct WrinkleModel;

// Pixels top row first, 4 bytes (RGBA) each.
struct RgbaImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;
  std::array<uint8_t, 4> at(int x, int y) const {
    const uint8_t* p = &pixels[4 * (static_cast<size_t>(y) * width + x)];
    return {p[0], p[1], p[2], p[3]};
  }
};

// Pixels top row first, 4 floats (RGBA) each: from float targets (shading normals, texture coordinates).
struct RgbaFloatImage {
  int width = 0, height = 0;
  std::vector<float> pixels;
};

// colours: the per-vertex colours, lit. normals: the shading normal (with normal map and wrinkles) as
// (n + 1) / 2. compression: |λ_min| of the skin strain on the colour ramp of Fig. 8 (needs texture
// directions). texcoords: (s, t, 0), unlit.
enum class Shading { skin, flat, normals, colours, compression, texcoords };

struct Overlays {
  bool markers = false;
  bool control_polyhedron = false;
  bool patch_edges = false;
  bool singular_vertices = false;
  bool wireframe = false;
};

struct RenderSettings {
  OrbitCamera camera;
  int width = 1280, height = 720;
  Shading shading = Shading::skin;
  Overlays overlays;
  bool wrinkles = true;            // evaluate the wrinkle model, where one is set
  bool texture_space = false;      // rasterise in UV space (texel-for-pixel maps; no overlays)
  float compression_range = 0.2f;  // compression drawn red in the compression mode
  glm::vec3 background{0.17f, 0.18f, 0.20f};
  glm::vec3 skin_albedo{0.58f, 0.36f, 0.27f};  // linear RGB where the mesh has no diffuse texture
  float marker_size = 9.0f;                    // pixels
  glm::vec4 marker_colour{0.15f, 1.0f, 0.35f, 1.0f};
  glm::vec4 polyhedron_colour{1.0f, 0.78f, 0.15f, 1.0f};
  glm::vec4 patch_edge_colour{0.25f, 0.62f, 1.0f, 1.0f};
  glm::vec4 singular_colour{1.0f, 0.1f, 0.85f, 1.0f};
  glm::vec4 wire_colour{0.05f, 0.05f, 0.05f, 1.0f};
};

// A wrinkle model's coefficients on the GPU (docs/WRINKLES.md): one RGBA32F array texture, a layer
// per coefficient texture and, for a guarded model, two more for its strain boxes; mipmapped. Needs a
// current context.
class WrinkleTextures {
 public:
  explicit WrinkleTextures(const WrinkleModel& model);
  ~WrinkleTextures();
  WrinkleTextures(const WrinkleTextures&) = delete;
  WrinkleTextures& operator=(const WrinkleTextures&) = delete;

  unsigned texture() const { return texture_; }
  const glm::ivec3& degrees() const { return degrees_; }          // L, M, N
  int coefficient_layers() const { return coefficient_layers_; }  // the boxes' layers follow them
  bool guarded() const { return guarded_; }
  float fade() const { return fade_; }

 private:
  unsigned texture_ = 0;
  glm::ivec3 degrees_{0};
  int coefficient_layers_ = 0;
  bool guarded_ = false;
  float fade_ = 1.0f;
};

class Renderer {
 public:
  // For one deformer (its mesh and control surface); needs a current GL 4.3 context.
  static Expected<std::unique_ptr<Renderer>> create(const GpuDeformer& deformer);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Either may be null (no texture). Diffuse in sRGB; normal map RGB = (n + 1) / 2 in tangent space.
  void set_textures(const RgbaImage* diffuse, const RgbaImage* normal_map);
  void set_singular_vertices(const std::vector<int>& mesh_vertices);
  // The wrinkle model's coefficient textures (made in the UV space of the deformer's mesh; the deformer
  // needs texture directions for strain), shared: renderers of the same scene can draw with one upload.
  // Null clears. set_wrinkle_model uploads a model for this renderer alone.
  void set_wrinkle_textures(std::shared_ptr<const WrinkleTextures> textures) { wrinkles_ = std::move(textures); }
  void set_wrinkle_model(const WrinkleModel* model);
  bool has_wrinkle_model() const { return wrinkles_ != nullptr; }
  // The mesh triangles that own the UV space in texture-space renders (one per mesh triangle; empty:
  // all). Heads often map eyes, teeth or the back of the head onto the face's UVs.
  void set_texture_space_triangles(const std::vector<bool>& triangles);

  // Draws into the bound framebuffer, whose size is settings.width × settings.height.
  void draw(const RenderSettings& settings);
  // Extra points (discs of `size` pixels) and line segments (pairs of points), scene units, drawn over
  // the last draw() with its view: selections, boundaries, the medial-surface approximation.
  void draw_points(std::span<const glm::dvec3> points, const glm::vec4& colour, float size);
  void draw_lines(std::span<const glm::dvec3> segment_ends, const glm::vec4& colour);
  // Scene coordinates → clip coordinates of this view (for tests and picking).
  glm::dmat4 view_projection(const RenderSettings& settings) const;

 private:
  explicit Renderer(const GpuDeformer& deformer) : deformer_(deformer) {}
  void upload_overlay_positions();
  void upload_scratch(std::span<const glm::dvec3> points);

  const GpuDeformer& deformer_;
  ShaderProgram skin_program_, solid_mesh_program_, overlay_program_, patch_program_;
  unsigned diffuse_texture_ = 0, normal_texture_ = 0;
  std::shared_ptr<const WrinkleTextures> wrinkles_;
  unsigned overlay_array_ = 0, overlay_buffer_ = 0, polyhedron_edges_ = 0, singular_indices_ = 0;
  unsigned texture_space_indices_ = 0;
  int texture_space_index_count_ = 0;
  unsigned patch_array_ = 0, patch_buffer_ = 0, scratch_array_ = 0, scratch_buffer_ = 0;
  size_t scratch_capacity_ = 0;
  glm::mat4 last_mvp_{1.0f};
  int polyhedron_edge_count_ = 0, singular_count_ = 0, patch_line_vertex_count_ = 0;
  std::vector<float> overlay_staging_;
};

// Clears the bound framebuffer (width × height) to a colour.
void clear_framebuffer(int width, int height, const glm::vec3& colour);

// The window's own framebuffer (number 0): binding it, and reading its back buffer.
void bind_window_framebuffer();
RgbaImage read_window_pixels(int width, int height);

// A multisampled framebuffer of a fixed size, resolved on read.
class OffscreenTarget {
 public:
  // `float_colour`: 32-bit float channels (exact normals and texture coordinates; read_float()).
  static Expected<std::unique_ptr<OffscreenTarget>> create(int width, int height, int samples = 4,
                                                           bool float_colour = false);
  ~OffscreenTarget();
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;

  void bind() const;
  RgbaImage read() const;
  RgbaFloatImage read_float() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  OffscreenTarget() = default;
  void resolve() const;
  int width_ = 0, height_ = 0;
  unsigned framebuffer_ = 0, colour_ = 0, depth_ = 0, resolved_framebuffer_ = 0, resolved_colour_ = 0;
};

}  // namespace facewarp
