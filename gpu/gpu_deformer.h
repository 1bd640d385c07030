// The BIDS deformer on the GPU (Sect. 4): the binding of every vertex is static vertex data; per frame
// only the deformed control surface's micro-patches (ten control points each) and the markers' rigid
// motion cross the bus, so the upload does not depend on the vertex count. The vertex shader
// (gpu/shaders/deform.vert) places each vertex and turns its normal and UV tangent; the same shader,
// with transform feedback, reads the deformed positions back for tests and baking.
//
// Vertices are split where their UVs differ ("render vertices"); render vertex i < mesh vertex count
// is mesh vertex i, so the first part of every per-render-vertex array is in mesh order.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/bids_deformer.h"
#include "geometry/binding.h"
#include "geometry/control_surface.h"
#include "geometry/example_shapes.h"
#include "geometry/expected.h"
#include "geometry/mesh.h"
#include "geometry/mesh_deformer.h"
#include "geometry/piece_motions.h"
#include "geometry/rigid_transform.h"
#include "geometry/shell_deformer.h"
#include "geometry/strain.h"
#include "gpu/shader.h"

namespace facewarp {

class GpuDeformer {
 public:
  // Needs a current GL 4.3 context. `surface` is the rest surface the binding was made on.
  static Expected<std::unique_ptr<GpuDeformer>> create(const Mesh& rest, const ControlSurface& surface,
                                                       const Binding& binding, EdgeOffsets offsets = {});
  ~GpuDeformer();
  GpuDeformer(const GpuDeformer&) = delete;
  GpuDeformer& operator=(const GpuDeformer&) = delete;

  // Rebuilds S' from the markers (one per marker, scene units) on the CPU and uploads its micro-patches
  // and the rigid motion; the vertices move when they are next drawn or read back.
  void deform(std::span<const glm::dvec3> markers);
  // The CPU path, for comparison and for the deformers without a shader of their own: positions and
  // normals per mesh vertex, uploaded whole (the shader then only passes them through). Strain and the
  // texture's s axis come from `frames` (MeshDeformer::texture_frames, per mesh vertex) when given,
  // otherwise from S' of the last deform(). deform() switches back.
  struct PredeformedFrames {
    std::span<const TextureStrain> strains;
    std::span<const std::array<glm::dvec3, 2>> axes;
  };
  void upload_predeformed(std::span<const glm::dvec3> positions, std::span<const glm::dvec3> normals,
                          const PredeformedFrames* frames = nullptr);
  // The thin-shell deformer in the vertex shader: its weights become static buffers (per render vertex
  // its row and rest tangent frame, per entry the weight, its slopes and its marker), with the rest texture
  // s axis from `derivatives` (per mesh vertex, as MeshDeformer::texture_frames takes them; empty: no
  // strain). `shell` must be made on the mesh given to create(). Then deform_shell() uploads only the
  // markers' displacements in the head's frame (12 bytes per marker) and the rigid motion (48 bytes).
  // Once attached, the shell's field is also the skin strain under the other paths (deform() and
  // upload_deformed() upload its displacements too): strain continuous over the skin whatever places
  // the vertices, 0 where the shell does not reach; the texture axes stay those of the path.
  void attach_shell(const ShellDeformer& shell, std::span<const std::array<glm::dvec3, 2>> derivatives);
  // Back to no shell: BIDS's (or the CPU's) strain.
  void detach_shell();
  bool has_shell() const { return shell_vertex_buffer_ != 0; }
  // Needs attach_shell(). The vertices follow the shell until deform() or upload_predeformed(); S' (for
  // the overlays) stays that of the last deform().
  void deform_shell(std::span<const glm::dvec3> markers);
  // A CPU deformer's frame (made on the mesh given to create()): deformed to `markers`, its positions and
  // normals uploaded with its strain and texture axes (texture_frames with `derivatives`).
  void upload_deformed(MeshDeformer& deformer, std::span<const glm::dvec3> markers,
                       std::span<const std::array<glm::dvec3, 2>> derivatives);
  // The scene's pieces (geometry/piece_motions.h, made on the mesh given to create()) in the vertex shader,
  // under BIDS (deform()) and the shell (deform_shell()): per render vertex its record and anchors become
  // a static buffer; per frame the motions and the anchors' displacements (worked out on the CPU from the
  // deformer's own placement of those few vertices) are uploaded. Under upload_predeformed() the CPU's
  // positions already include them. The shell's anchors need the shell attached.
  void attach_pieces(const PieceMotions& pieces);
  void detach_pieces();
  bool has_pieces() const { return piece_record_buffer_ != 0; }
  // The scene's example shapes (geometry/example_shapes.h, made on the mesh given to create()) in the
  // vertex shader after the pieces, under BIDS and the shell: their residual basis becomes a static buffer;
  // per frame the CPU works out the coefficients from the markers and uploads them gated twice, for the
  // skin and for the pieces (8 bytes per example), with the head's rotation. Under upload_predeformed() the CPU's
  // positions already include them.
  void attach_examples(const ExampleShapes& examples);
  void detach_examples();
  bool has_examples() const { return example_basis_buffer_ != 0; }
  const ExampleFrame& example_frame() const { return example_frame_; }
  // Per-vertex colours (RGB in 0..1, one per mesh vertex) for the colour shading mode; empty clears.
  void set_vertex_colours(std::span<const std::array<float, 3>> colours);

  // Per mesh vertex, the map from its micro-patch's parameters to the orthonormal texture frame
  // (vertex_texture_directions, made with the UVs of the mesh given to create()): with them the vertex
  // shader evaluates the skin strain and the texture axes on S' for the wrinkle model. Empty clears
  // (no strain).
  void set_texture_directions(std::span<const TextureDirections> directions);
  bool has_texture_directions() const { return directions_buffer_ != 0; }
  void set_strain_options(const StrainOptions& options) { strain_options_ = options; }
  const StrainOptions& strain_options() const { return strain_options_; }

  // Deformed positions and normals per mesh vertex, through the vertex shader and transform feedback;
  // with `strains`, also the vertex shader's strain (0 without texture directions).
  void read_back(std::vector<glm::dvec3>& positions, std::vector<glm::dvec3>& normals,
                 std::vector<TextureStrain>* strains = nullptr);

  // Bytes sent to the GPU by the last deform(), deform_shell() or upload_predeformed().
  size_t last_upload_bytes() const { return last_upload_bytes_; }

  // For the renderer.
  const ControlSurface& surface() const { return surface_; }  // S' of the last deform()
  const glm::dvec3& centre() const { return centre_; }        // GPU positions are relative to it
  int triangle_count() const { return triangle_count_; }
  // Binds the vertex array (and the patch buffer) and sets the deformation uniforms of `program`
  // (which must be in use).
  void bind_for_drawing(const ShaderProgram& program) const;
  void bind_patches() const;
  unsigned triangle_buffer() const { return triangle_buffer_; }
  // Render-vertex indices, three per mesh triangle, in mesh order.
  const std::vector<uint32_t>& triangle_indices() const { return triangle_indices_; }

 private:
  GpuDeformer() = default;
  void upload_patches();
  size_t upload_shell_displacements(std::span<const glm::dvec3> markers);  // bytes sent
  // The pieces' frame for these markers, the anchors placed by BIDS on S' or by the shell's sums.
  size_t upload_piece_frame(std::span<const glm::dvec3> markers, bool by_shell);  // bytes sent
  size_t upload_example_frame(std::span<const glm::dvec3> markers);               // bytes sent
  bool corrects() const { return example_frame_.gate > 0.0 || example_frame_.inside_gate > 0.0; }

  ControlSurface surface_{ControlMesh{}};
  Binding binding_;
  EdgeOffsets offsets_;
  RigidTransform rigid_;
  glm::dvec3 centre_{0.0};
  int mesh_vertex_count_ = 0, render_vertex_count_ = 0, triangle_count_ = 0;
  bool predeformed_ = false, predeformed_frames_ = false, shell_ = false;
  std::vector<glm::dvec3> shell_rest_markers_;
  std::vector<int> shell_rigid_markers_;
  std::vector<int> shell_offsets_, shell_markers_;  // the shell's rows, for the pieces' anchors
  std::vector<double> shell_weights_;
  std::unique_ptr<PieceMotions> pieces_;
  PieceFrame piece_frame_;
  std::unique_ptr<ExampleShapes> examples_;
  ExampleFrame example_frame_;
  std::vector<float> example_staging_;
  std::vector<float> piece_staging_;
  std::vector<glm::dvec3> rest_positions_;  // per mesh vertex
  ShellFrame shell_frame_;
  std::vector<float> shell_staging_;
  std::vector<TextureStrain> frame_strains_;  // upload_deformed's, kept between frames
  std::vector<std::array<glm::dvec3, 2>> frame_axes_;
  StrainOptions strain_options_;
  size_t last_upload_bytes_ = 0;
  std::vector<float> patch_staging_, predeformed_staging_;
  ShaderProgram feedback_program_;
  unsigned vertex_array_ = 0, static_buffer_ = 0, colour_buffer_ = 0, predeformed_buffer_ = 0, triangle_buffer_ = 0,
           patch_buffer_ = 0, rest_patch_buffer_ = 0, directions_buffer_ = 0, feedback_buffer_ = 0,
           feedback_framebuffer_ = 0, shell_vertex_buffer_ = 0, shell_entry_buffer_ = 0, shell_displacement_buffer_ = 0,
           piece_record_buffer_ = 0, piece_frame_buffer_ = 0, example_basis_buffer_ = 0, example_weight_buffer_ = 0;
  std::vector<int> render_to_mesh_;         // mesh vertex of each render vertex
  std::vector<glm::dvec3> vertex_normals_;  // rest, per mesh vertex
  std::vector<uint32_t> triangle_indices_;
};

}  // namespace facewarp
