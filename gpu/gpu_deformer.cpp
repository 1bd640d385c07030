#include "gpu/gpu_deformer.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <map>
#include <stdexcept>

#include <glm/geometric.hpp>

namespace facewarp {
namespace {

// Captured per vertex by transform feedback: position, normal, strain.
constexpr size_t feedback_floats = 9;

// Static data of one render vertex, as the vertex shader's attributes 0-9 read it.
struct StaticVertex {
  int32_t patch;
  float uv[2];
  float offset[3];
  float frame_normal[3];
  float frame_tangent[4];
  float rest_position[3];
  float rest_normal[3];
  float rest_tangent[4];
  float weight;
  float texcoord[2];
};

void put(float* out, const glm::dvec3& v) {
  out[0] = static_cast<float>(v.x);
  out[1] = static_cast<float>(v.y);
  out[2] = static_cast<float>(v.z);
}

glm::dvec3 any_perpendicular(const glm::dvec3& n) {
  glm::dvec3 axis = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  glm::dvec3 t = glm::cross(n, axis);
  double length = glm::length(t);
  return length > 0.0 ? t / length : glm::dvec3(1, 0, 0);
}

// Micro-patches as gpu/shaders/bids.glsl reads them: per patch ten vec4, xyz = control point − the
// patch's origin (its first control point), the origin (relative to the mesh's centre) in w of the
// first three. Derivatives, and so strain, then keep float's precision relative to the patch's size
// rather than to the distance from the centre.
void pack_patches(const std::vector<CubicTriangle>& patches, const glm::dvec3& centre, float* out) {
  for (const auto& patch : patches) {
    const glm::dvec3 origin = patch[0];
    for (int i = 0; i < 10; ++i) {
      put(out + 4 * i, patch[i] - origin);
      out[4 * i + 3] = i < 3 ? static_cast<float>((origin - centre)[i]) : 0.0f;
    }
    out += 40;
  }
}

struct RenderVertices {
  std::vector<int> mesh_vertex;               // per render vertex
  std::vector<glm::dvec2> texcoord;           // per render vertex
  std::vector<std::array<int, 3>> triangles;  // over render vertices
};

// One render vertex per mesh vertex (with the first UV it is seen with), then one more per further UV.
RenderVertices split_at_uv_seams(const Mesh& mesh) {
  RenderVertices result;
  int n = static_cast<int>(mesh.positions.size());
  result.mesh_vertex.resize(n);
  for (int v = 0; v < n; ++v) result.mesh_vertex[v] = v;
  result.texcoord.assign(n, glm::dvec2(0.0));
  std::vector<bool> seen(n, false);
  std::map<std::pair<int, std::pair<double, double>>, int> extra;
  result.triangles.resize(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      int v = mesh.triangles[t][k];
      int render = v;
      if (mesh.has_uvs()) {
        glm::dvec2 uv = mesh.corner_uvs[3 * t + k];
        if (!seen[v]) {
          seen[v] = true;
          result.texcoord[v] = uv;
        } else if (result.texcoord[v] != uv) {
          auto [it, inserted] = extra.try_emplace({v, {uv.x, uv.y}}, static_cast<int>(result.mesh_vertex.size()));
          if (inserted) {
            result.mesh_vertex.push_back(v);
            result.texcoord.push_back(uv);
          }
          render = it->second;
        }
      }
      result.triangles[t][k] = render;
    }
  }
  return result;
}

// Per render vertex: the UV tangent (Lengyel's accumulation over the triangles, made perpendicular to
// the normal) with its handedness in w; any perpendicular where the mesh has no UVs.
std::vector<glm::dvec4> uv_tangents(const Mesh& mesh, const RenderVertices& render,
                                    const std::vector<glm::dvec3>& normals) {
  size_t count = render.mesh_vertex.size();
  std::vector<glm::dvec3> tangent(count, glm::dvec3(0.0)), bitangent(count, glm::dvec3(0.0));
  if (mesh.has_uvs()) {
    for (size_t t = 0; t < render.triangles.size(); ++t) {
      const auto& corners = render.triangles[t];
      glm::dvec3 p0 = mesh.positions[render.mesh_vertex[corners[0]]];
      glm::dvec3 e1 = mesh.positions[render.mesh_vertex[corners[1]]] - p0;
      glm::dvec3 e2 = mesh.positions[render.mesh_vertex[corners[2]]] - p0;
      glm::dvec2 d1 = render.texcoord[corners[1]] - render.texcoord[corners[0]];
      glm::dvec2 d2 = render.texcoord[corners[2]] - render.texcoord[corners[0]];
      double det = d1.x * d2.y - d2.x * d1.y;
      if (std::abs(det) < 1e-20) continue;
      glm::dvec3 s = (e1 * d2.y - e2 * d1.y) / det, r = (e2 * d1.x - e1 * d2.x) / det;
      for (int k : corners) {
        tangent[k] += s;
        bitangent[k] += r;
      }
    }
  }
  std::vector<glm::dvec4> result(count);
  for (size_t i = 0; i < count; ++i) {
    glm::dvec3 n = normals[render.mesh_vertex[i]];
    glm::dvec3 t = tangent[i] - glm::dot(tangent[i], n) * n;
    double length = glm::length(t);
    if (length < 1e-12) {
      result[i] = glm::dvec4(any_perpendicular(n), 1.0);
      continue;
    }
    t /= length;
    double handedness = glm::dot(glm::cross(n, t), bitangent[i]) < 0.0 ? -1.0 : 1.0;
    result[i] = glm::dvec4(t, handedness);
  }
  return result;
}

}  // namespace

Expected<std::unique_ptr<GpuDeformer>> GpuDeformer::create(const Mesh& rest, const ControlSurface& surface,
                                                           const Binding& binding, EdgeOffsets offsets) {
  std::unique_ptr<GpuDeformer> d(new GpuDeformer);
  auto program = ShaderProgram::build({"deform.vert"}, {"v_position", "v_normal", "v_strain"});
  if (!program) return program.error();
  d->feedback_program_ = std::move(*program);
  d->surface_ = surface;
  d->binding_ = binding;
  d->offsets_ = std::move(offsets);
  d->mesh_vertex_count_ = static_cast<int>(rest.positions.size());
  d->triangle_count_ = static_cast<int>(rest.triangles.size());

  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
  for (const auto& p : rest.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  d->centre_ = rest.positions.empty() ? glm::dvec3(0.0) : (lo + hi) / 2.0;

  RenderVertices render = split_at_uv_seams(rest);
  d->render_to_mesh_ = render.mesh_vertex;
  d->render_vertex_count_ = static_cast<int>(render.mesh_vertex.size());
  d->vertex_normals_ = vertex_normals(rest);
  d->rest_positions_ = rest.positions;
  const std::vector<glm::dvec3>& normals = d->vertex_normals_;
  std::vector<glm::dvec4> tangents = uv_tangents(rest, render, normals);

  std::vector<StaticVertex> vertices(render.mesh_vertex.size());
  const auto& patches = surface.micro_patches();
  for (size_t i = 0; i < vertices.size(); ++i) {
    int v = render.mesh_vertex[i];
    const VertexBinding& b = binding.vertices[v];
    StaticVertex& out = vertices[i];
    out = {};
    out.patch = b.status == BindStatus::rigid ? -1 : b.patch;
    out.uv[0] = static_cast<float>(b.u);
    out.uv[1] = static_cast<float>(b.v);
    put(out.offset, b.offset);
    put(out.frame_normal, b.normal);
    glm::dvec3 t(tangents[i]);
    if (out.patch >= 0) {
      FootFrame f = foot_frame(patches[b.patch], b.u, b.v);
      put(out.frame_tangent, {glm::dot(t, f.tangent), glm::dot(t, f.bitangent), glm::dot(t, f.normal)});
    }
    out.frame_tangent[3] = static_cast<float>(tangents[i].w);
    put(out.rest_position, rest.positions[v] - d->centre_);
    put(out.rest_normal, normals[v]);
    put(out.rest_tangent, t);
    out.rest_tangent[3] = static_cast<float>(tangents[i].w);
    out.weight = static_cast<float>(b.weight);
    out.texcoord[0] = static_cast<float>(render.texcoord[i].x);
    out.texcoord[1] = static_cast<float>(render.texcoord[i].y);
  }

  glGenVertexArrays(1, &d->vertex_array_);
  glBindVertexArray(d->vertex_array_);
  glGenBuffers(1, &d->static_buffer_);
  glBindBuffer(GL_ARRAY_BUFFER, d->static_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(StaticVertex)), vertices.data(),
               GL_STATIC_DRAW);
  constexpr GLsizei stride = sizeof(StaticVertex);
  auto attribute = [&](GLuint location, GLint size, size_t offset) {
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offset));
  };
  glEnableVertexAttribArray(0);
  glVertexAttribIPointer(0, 1, GL_INT, stride, reinterpret_cast<const void*>(offsetof(StaticVertex, patch)));
  attribute(1, 2, offsetof(StaticVertex, uv));
  attribute(2, 3, offsetof(StaticVertex, offset));
  attribute(3, 3, offsetof(StaticVertex, frame_normal));
  attribute(4, 4, offsetof(StaticVertex, frame_tangent));
  attribute(5, 3, offsetof(StaticVertex, rest_position));
  attribute(6, 3, offsetof(StaticVertex, rest_normal));
  attribute(7, 4, offsetof(StaticVertex, rest_tangent));
  attribute(8, 1, offsetof(StaticVertex, weight));
  attribute(9, 2, offsetof(StaticVertex, texcoord));
  glVertexAttrib3f(10, 0.8f, 0.8f, 0.8f);
  glVertexAttrib3f(11, 0.0f, 0.0f, 0.0f);
  glVertexAttrib3f(12, 0.0f, 0.0f, 1.0f);
  glVertexAttrib4f(13, 0.0f, 0.0f, 0.0f, 0.0f);
  glVertexAttrib3f(14, 0.0f, 0.0f, 0.0f);
  glVertexAttrib3f(15, 1.0f, 0.0f, 0.0f);

  std::vector<uint32_t>& indices = d->triangle_indices_;
  indices.reserve(render.triangles.size() * 3);
  for (const auto& t : render.triangles)
    for (int k : t) indices.push_back(static_cast<uint32_t>(k));
  glGenBuffers(1, &d->triangle_buffer_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, d->triangle_buffer_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)), indices.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);

  glGenBuffers(1, &d->patch_buffer_);
  d->patch_staging_.resize(patches.size() * 40);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, d->patch_buffer_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(d->patch_staging_.size(), 4) * 4),
               nullptr, GL_STREAM_DRAW);
  // The rest surface's micro-patches, once: the strain compares S' with them.
  std::vector<float> rest_points(std::max<size_t>(d->patch_staging_.size(), 4));
  pack_patches(patches, d->centre_, rest_points.data());
  glGenBuffers(1, &d->rest_patch_buffer_);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, d->rest_patch_buffer_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(rest_points.size() * sizeof(float)),
               rest_points.data(), GL_STATIC_DRAW);
  glGenBuffers(1, &d->feedback_buffer_);
  glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, d->feedback_buffer_);
  glBufferData(GL_TRANSFORM_FEEDBACK_BUFFER, static_cast<GLsizeiptr>(vertices.size() * feedback_floats * sizeof(float)),
               nullptr, GL_STREAM_READ);
  glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, 0);
  glGenFramebuffers(1, &d->feedback_framebuffer_);
  glBindFramebuffer(GL_FRAMEBUFFER, d->feedback_framebuffer_);
  glFramebufferParameteri(GL_FRAMEBUFFER, GL_FRAMEBUFFER_DEFAULT_WIDTH, 1);
  glFramebufferParameteri(GL_FRAMEBUFFER, GL_FRAMEBUFFER_DEFAULT_HEIGHT, 1);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  d->upload_patches();
  return d;
}

GpuDeformer::~GpuDeformer() {
  GLuint buffers[] = {static_buffer_,       colour_buffer_,        predeformed_buffer_,        triangle_buffer_,
                      patch_buffer_,        rest_patch_buffer_,    directions_buffer_,         feedback_buffer_,
                      shell_vertex_buffer_, shell_entry_buffer_,   shell_displacement_buffer_, piece_record_buffer_,
                      piece_frame_buffer_,  example_basis_buffer_, example_weight_buffer_};
  glDeleteBuffers(15, buffers);
  glDeleteVertexArrays(1, &vertex_array_);
  glDeleteFramebuffers(1, &feedback_framebuffer_);
}

void GpuDeformer::deform(std::span<const glm::dvec3> markers) {
  surface_.update(markers, offsets_);
  rigid_ = best_rigid_transform(binding_.rest_markers, markers);
  predeformed_ = shell_ = false;
  upload_patches();
  if (has_shell()) last_upload_bytes_ += upload_shell_displacements(markers);
  if (has_pieces()) last_upload_bytes_ += upload_piece_frame(markers, false);
  if (has_examples()) last_upload_bytes_ += upload_example_frame(markers);
}

size_t GpuDeformer::upload_shell_displacements(std::span<const glm::dvec3> markers) {
  // A shell made for another marker set (the studio's, while a new one is being made) is left as it is.
  if (markers.size() != shell_rest_markers_.size()) return 0;
  shell_frame(shell_rest_markers_, markers, shell_rigid_markers_, shell_frame_);
  for (size_t m = 0; m < markers.size(); ++m) put(&shell_staging_[3 * m], shell_frame_.displacements[m]);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, shell_displacement_buffer_);
  const size_t bytes = 3 * markers.size() * sizeof(float);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), shell_staging_.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  return bytes;
}

void GpuDeformer::attach_shell(const ShellDeformer& shell, std::span<const std::array<glm::dvec3, 2>> derivatives) {
  const ShellWeights& weights = shell.weights();
  const std::vector<glm::dvec3>& normals = vertex_normals_;
  std::vector<float> vertices(static_cast<size_t>(render_vertex_count_) * 12, 0.0f);
  auto bits = [](int value) { return std::bit_cast<float>(static_cast<int32_t>(value)); };
  for (int i = 0; i < render_vertex_count_; ++i) {
    const int v = render_to_mesh_[i];
    float* out = &vertices[12 * static_cast<size_t>(i)];
    put(out, weights.tangents[v][0]);
    out[3] = bits(weights.offsets[v]);
    put(out + 4, weights.tangents[v][1]);
    out[7] = bits(weights.offsets[v + 1] - weights.offsets[v]);
    glm::dvec3 s, t;
    if (static_cast<size_t>(v) < derivatives.size() && rest_texture_frame(normals[v], derivatives[v], s, t)) {
      put(out + 8, s);
      out[11] = glm::dot(glm::cross(normals[v], s), t) < 0.0 ? -1.0f : 1.0f;  // the shader rebuilds t from it
    }
  }
  std::vector<float> entries(weights.weights.size() * 4);
  for (size_t j = 0; j < weights.weights.size(); ++j) {
    entries[4 * j] = static_cast<float>(weights.weights[j]);
    entries[4 * j + 1] = weights.slopes[j].x;
    entries[4 * j + 2] = weights.slopes[j].y;
    entries[4 * j + 3] = bits(weights.markers[j]);
  }
  if (entries.empty()) entries.assign(4, 0.0f);
  auto upload = [](GLuint& buffer, const std::vector<float>& data, GLenum usage) {
    if (!buffer) glGenBuffers(1, &buffer);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffer);
    glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), usage);
  };
  upload(shell_vertex_buffer_, vertices, GL_STATIC_DRAW);
  upload(shell_entry_buffer_, entries, GL_STATIC_DRAW);
  shell_rest_markers_ = shell.rest_markers();
  shell_rigid_markers_ = shell.rigid_markers();
  shell_offsets_ = weights.offsets;
  shell_markers_ = weights.markers;
  shell_weights_ = weights.weights;
  shell_staging_.assign(std::max<size_t>(3 * shell_rest_markers_.size(), 4), 0.0f);
  upload(shell_displacement_buffer_, shell_staging_, GL_STREAM_DRAW);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
}

void GpuDeformer::detach_shell() {
  glDeleteBuffers(1, &shell_vertex_buffer_);
  glDeleteBuffers(1, &shell_entry_buffer_);
  glDeleteBuffers(1, &shell_displacement_buffer_);
  shell_vertex_buffer_ = shell_entry_buffer_ = shell_displacement_buffer_ = 0;
  shell_rest_markers_.clear();
  shell_rigid_markers_.clear();
  shell_offsets_.clear();
  shell_markers_.clear();
  shell_weights_.clear();
  shell_ = false;
}

void GpuDeformer::deform_shell(std::span<const glm::dvec3> markers) {
  if (!has_shell()) throw std::logic_error("GpuDeformer::deform_shell: no shell attached");
  if (markers.size() != shell_rest_markers_.size())
    throw std::invalid_argument("GpuDeformer::deform_shell: the shell was made for another marker count");
  const size_t bytes = upload_shell_displacements(markers);
  rigid_ = shell_frame_.rigid;
  shell_ = true;
  predeformed_ = false;
  last_upload_bytes_ = bytes + 12 * sizeof(float);  // and the rigid motion's two uniforms
  if (has_pieces()) last_upload_bytes_ += upload_piece_frame(markers, true);
  if (has_examples()) last_upload_bytes_ += upload_example_frame(markers);
}

void GpuDeformer::attach_pieces(const PieceMotions& pieces) {
  pieces_ = std::make_unique<PieceMotions>(pieces);
  auto bits = [](int value) { return std::bit_cast<float>(static_cast<int32_t>(value)); };
  const size_t base = 3 * static_cast<size_t>(render_vertex_count_), entries = pieces.anchor_slots().size();
  std::vector<float> records(4 * (base + std::max<size_t>(entries, 1)), 0.0f);
  for (int i = 0; i < render_vertex_count_; ++i) {
    float* out = &records[12 * static_cast<size_t>(i)];
    const int row = pieces.row_of()[render_to_mesh_[i]];
    out[11] = bits(-1);
    if (row < 0) continue;
    const PieceVertex& r = pieces.rows()[row];
    for (int m = 0; m < 2; ++m) {
      put(out + 4 * m, r.y[m] - r.s[m] * centre_);  // relative to the centre
      out[4 * m + 3] = static_cast<float>(r.s[m]);
    }
    out[8] = bits(r.motion[0]);
    out[9] = bits(r.motion[1]);
    out[10] = bits(static_cast<int>(base) + r.first_anchor);
    out[11] = bits(r.anchor_count);
  }
  for (size_t j = 0; j < entries; ++j) {
    records[4 * (base + j)] = static_cast<float>(pieces.anchor_weights()[j]);
    records[4 * (base + j) + 1] = bits(pieces.anchor_slots()[j]);
  }
  if (!piece_record_buffer_) glGenBuffers(1, &piece_record_buffer_);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, piece_record_buffer_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(records.size() * sizeof(float)), records.data(),
               GL_STATIC_DRAW);
  piece_staging_.assign(4 * (4 * pieces.motions().size() + std::max<size_t>(pieces.slots().size(), 1)), 0.0f);
  if (!piece_frame_buffer_) glGenBuffers(1, &piece_frame_buffer_);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, piece_frame_buffer_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(piece_staging_.size() * sizeof(float)), nullptr,
               GL_STREAM_DRAW);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
}

void GpuDeformer::detach_pieces() {
  glDeleteBuffers(1, &piece_record_buffer_);
  glDeleteBuffers(1, &piece_frame_buffer_);
  piece_record_buffer_ = piece_frame_buffer_ = 0;
  pieces_.reset();
}

size_t GpuDeformer::upload_piece_frame(std::span<const glm::dvec3> markers, bool by_shell) {
  if (markers.size() != binding_.rest_markers.size()) return 0;
  pieces_->motion_frame(markers, piece_frame_);
  const glm::dmat3 back = glm::transpose(piece_frame_.head.rotation);
  for (size_t m = 0; m < piece_frame_.motions.size(); ++m) {
    const RigidTransform& motion = piece_frame_.motions[m];
    float* out = &piece_staging_[16 * m];
    for (int c = 0; c < 3; ++c) put(out + 4 * c, motion.rotation[c]);
    put(out + 12, (motion.rotation - glm::dmat3(1.0)) * centre_ + motion.translation);  // relative to the centre
  }
  // Each anchor where the deformer places it, as a displacement in the head's frame.
  const auto& patches = surface_.micro_patches();
  float* displacements = &piece_staging_[16 * piece_frame_.motions.size()];
  for (size_t k = 0; k < pieces_->slots().size(); ++k) {
    const int a = pieces_->slots()[k];
    glm::dvec3 p;
    if (by_shell && a + 1 < static_cast<int>(shell_offsets_.size())) {
      glm::dvec3 d(0.0);
      for (int j = shell_offsets_[a]; j < shell_offsets_[a + 1]; ++j)
        d += shell_weights_[j] * shell_frame_.displacements[shell_markers_[j]];
      p = shell_frame_.rigid.apply(rest_positions_[a] + d);
    } else {
      p = place_bound_vertex(binding_.vertices[a], patches, rigid_, rest_positions_[a], vertex_normals_[a]).position;
    }
    put(displacements + 4 * k, back * (p - piece_frame_.head.translation) - rest_positions_[a]);
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, piece_frame_buffer_);
  const size_t bytes = piece_staging_.size() * sizeof(float);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), piece_staging_.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  return bytes + 12 * sizeof(float);  // and the head's motion as two uniforms
}

void GpuDeformer::attach_examples(const ExampleShapes& examples) {
  examples_ = std::make_unique<ExampleShapes>(examples);
  const size_t n = examples.names().size(), header = static_cast<size_t>(render_vertex_count_);
  const size_t rows = 6 * examples.stride();
  const std::vector<float> residuals = examples.basis();
  std::vector<float> basis(header + residuals.size(), std::bit_cast<float>(int32_t{-1}));
  // Per mesh vertex: its first residual float, shifted up one bit, the low bit set where it is gated as inside.
  std::vector<int> first(static_cast<size_t>(mesh_vertex_count_), -1);
  for (size_t i = 0; i < examples.vertices().size(); ++i)
    first[examples.vertices()[i]] = static_cast<int>((header + i * rows) * 2 + (examples.inside()[i] ? 1 : 0));
  for (int i = 0; i < render_vertex_count_; ++i)
    basis[i] = std::bit_cast<float>(static_cast<int32_t>(first[render_to_mesh_[i]]));
  std::copy(residuals.begin(), residuals.end(), basis.begin() + static_cast<std::ptrdiff_t>(header));
  if (!example_basis_buffer_) glGenBuffers(1, &example_basis_buffer_);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, example_basis_buffer_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(basis.size() * sizeof(float)), basis.data(),
               GL_STATIC_DRAW);
  example_staging_.assign(std::max<size_t>(2 * n, 1), 0.0f);
  if (!example_weight_buffer_) glGenBuffers(1, &example_weight_buffer_);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, example_weight_buffer_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(example_staging_.size() * sizeof(float)), nullptr,
               GL_STREAM_DRAW);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  example_frame_ = {};
}

void GpuDeformer::detach_examples() {
  glDeleteBuffers(1, &example_basis_buffer_);
  glDeleteBuffers(1, &example_weight_buffer_);
  example_basis_buffer_ = example_weight_buffer_ = 0;
  examples_.reset();
  example_frame_ = {};
}

size_t GpuDeformer::upload_example_frame(std::span<const glm::dvec3> markers) {
  if (markers.size() != examples_->rest_markers().size()) {
    example_frame_ = {};
    return 0;
  }
  examples_->coefficients(markers, example_frame_);
  const size_t n = example_frame_.weights.size();
  for (size_t k = 0; k < n; ++k) {
    example_staging_[k] = static_cast<float>(example_frame_.gate * example_frame_.weights[k]);
    example_staging_[n + k] = static_cast<float>(example_frame_.inside_gate * example_frame_.weights[k]);
  }
  if (!corrects()) return 0;  // the shader skips the correction
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, example_weight_buffer_);
  const size_t bytes = 2 * n * sizeof(float);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), example_staging_.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  return bytes + 9 * sizeof(float);  // and the head's rotation as a uniform
}

void GpuDeformer::upload_patches() {
  pack_patches(surface_.micro_patches(), centre_, patch_staging_.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, patch_buffer_);
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(patch_staging_.size() * sizeof(float)),
                  patch_staging_.data());
  // The rigid motion goes as two uniforms (a 3×3 matrix and a vector) when drawing.
  last_upload_bytes_ = patch_staging_.size() * sizeof(float) + 12 * sizeof(float);
}

void GpuDeformer::upload_predeformed(std::span<const glm::dvec3> positions, std::span<const glm::dvec3> normals,
                                     const PredeformedFrames* frames) {
  constexpr int floats = 12;  // position, normal, strain, texture s axis
  predeformed_staging_.assign(static_cast<size_t>(render_vertex_count_) * floats, 0.0f);
  for (int i = 0; i < render_vertex_count_; ++i) {
    int v = render_to_mesh_[i];
    float* out = &predeformed_staging_[static_cast<size_t>(floats) * i];
    put(out, positions[v] - centre_);
    put(out + 3, normals[v]);
    if (frames) {
      const TextureStrain& e = frames->strains[v];
      put(out + 6, {e.ss, e.tt, e.st});
      put(out + 9, frames->axes[v][0]);
    }
  }
  glBindVertexArray(vertex_array_);
  if (!predeformed_buffer_) {
    glGenBuffers(1, &predeformed_buffer_);
    glBindBuffer(GL_ARRAY_BUFFER, predeformed_buffer_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(predeformed_staging_.size() * sizeof(float)), nullptr,
                 GL_STREAM_DRAW);
    const GLuint locations[] = {11, 12, 14, 15};  // position, normal, strain, texture s axis
    for (GLuint k = 0; k < 4; ++k) {
      glEnableVertexAttribArray(locations[k]);
      glVertexAttribPointer(locations[k], 3, GL_FLOAT, GL_FALSE, floats * sizeof(float),
                            reinterpret_cast<const void*>(static_cast<uintptr_t>(12 * k)));
    }
  }
  glBindBuffer(GL_ARRAY_BUFFER, predeformed_buffer_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(predeformed_staging_.size() * sizeof(float)),
                  predeformed_staging_.data());
  glBindVertexArray(0);
  predeformed_ = true;
  shell_ = false;
  predeformed_frames_ = frames != nullptr;
  last_upload_bytes_ = predeformed_staging_.size() * sizeof(float);
}

void GpuDeformer::upload_deformed(MeshDeformer& deformer, std::span<const glm::dvec3> markers,
                                  std::span<const std::array<glm::dvec3, 2>> derivatives) {
  deformer.deform(markers);
  deformer.texture_frames(derivatives, strain_options_, frame_strains_, frame_axes_);
  PredeformedFrames frames{frame_strains_, frame_axes_};
  // Without a texture derivative per vertex there is no strain to upload (the skin shading needs none).
  const bool strained = derivatives.size() == deformer.positions().size();
  upload_predeformed(deformer.positions(), deformer.normals(), strained ? &frames : nullptr);
  if (has_shell()) last_upload_bytes_ += upload_shell_displacements(markers);
}

void GpuDeformer::set_vertex_colours(std::span<const std::array<float, 3>> colours) {
  glBindVertexArray(vertex_array_);
  if (colours.empty()) {
    glDisableVertexAttribArray(10);
    glVertexAttrib3f(10, 0.8f, 0.8f, 0.8f);
    glBindVertexArray(0);
    return;
  }
  std::vector<float> data(static_cast<size_t>(render_vertex_count_) * 3);
  for (int i = 0; i < render_vertex_count_; ++i)
    for (int k = 0; k < 3; ++k) data[3 * i + k] = colours[render_to_mesh_[i]][k];
  if (!colour_buffer_) glGenBuffers(1, &colour_buffer_);
  glBindBuffer(GL_ARRAY_BUFFER, colour_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(10);
  glVertexAttribPointer(10, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
}

void GpuDeformer::set_texture_directions(std::span<const TextureDirections> directions) {
  glBindVertexArray(vertex_array_);
  if (directions.empty()) {
    glDisableVertexAttribArray(13);
    glVertexAttrib4f(13, 0.0f, 0.0f, 0.0f, 0.0f);
    glDeleteBuffers(1, &directions_buffer_);
    directions_buffer_ = 0;
    glBindVertexArray(0);
    return;
  }
  std::vector<float> data(static_cast<size_t>(render_vertex_count_) * 4);
  for (int i = 0; i < render_vertex_count_; ++i) {
    const TextureDirections& q = directions[render_to_mesh_[i]];
    float* out = &data[4 * static_cast<size_t>(i)];
    out[0] = static_cast<float>(q.s.x);
    out[1] = static_cast<float>(q.s.y);
    out[2] = static_cast<float>(q.t.x);
    out[3] = static_cast<float>(q.t.y);
  }
  if (!directions_buffer_) glGenBuffers(1, &directions_buffer_);
  glBindBuffer(GL_ARRAY_BUFFER, directions_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(13);
  glVertexAttribPointer(13, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
}

void GpuDeformer::bind_patches() const {
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, patch_buffer_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, rest_patch_buffer_);
  if (has_shell()) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, shell_vertex_buffer_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, shell_entry_buffer_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, shell_displacement_buffer_);
  }
  if (has_pieces()) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, piece_record_buffer_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, piece_frame_buffer_);
  }
  if (has_examples()) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, example_basis_buffer_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, example_weight_buffer_);
  }
}

void GpuDeformer::bind_for_drawing(const ShaderProgram& program) const {
  glBindVertexArray(vertex_array_);
  bind_patches();
  glm::dvec3 translation = rigid_.rotation * centre_ + rigid_.translation - centre_;
  program.set("rigid_rotation", glm::mat3(rigid_.rotation));
  program.set("rigid_translation", glm::vec3(translation));
  program.set("predeformed", predeformed_ ? 1 : 0);
  program.set("shell", shell_ ? 1 : 0);
  program.set("field_strain", has_shell() && !shell_ ? 1 : 0);
  program.set("predeformed_frames", predeformed_ && predeformed_frames_ ? 1 : 0);
  program.set("linear_strain", strain_options_.measure == StrainMeasure::linear ? 1 : 0);
  program.set("compression_only", strain_options_.compression_only ? 1 : 0);
  program.set("pieces", has_pieces() && !predeformed_ ? 1 : 0);
  if (has_pieces()) {
    const RigidTransform& head = piece_frame_.head;
    program.set("piece_motion_count", static_cast<int>(piece_frame_.motions.size()));
    program.set("piece_head_rotation", glm::mat3(head.rotation));
    program.set("piece_head_translation", glm::vec3(head.rotation * centre_ + head.translation - centre_));
  }
  const bool correct = has_examples() && !predeformed_ && corrects();
  program.set("examples", correct ? 1 : 0);
  if (correct) {
    program.set("example_count", static_cast<int>(example_frame_.weights.size()));
    program.set("example_stride", static_cast<int>(examples_->stride()));
    program.set("example_rotation", glm::mat3(example_frame_.head.rotation));
  }
}

void GpuDeformer::read_back(std::vector<glm::dvec3>& positions, std::vector<glm::dvec3>& normals,
                            std::vector<TextureStrain>* strains) {
  feedback_program_.use();
  bind_for_drawing(feedback_program_);
  feedback_program_.set("model_view_projection", glm::mat4(1.0f));
  feedback_program_.set("point_size", 1.0f);
  feedback_program_.set("depth_bias", 0.0f);
  // A framebuffer without attachments: a surfaceless context has no default one to draw into.
  GLint previous_framebuffer = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous_framebuffer);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, feedback_framebuffer_);
  glEnable(GL_RASTERIZER_DISCARD);
  glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, feedback_buffer_);
  glBeginTransformFeedback(GL_POINTS);
  glDrawArrays(GL_POINTS, 0, mesh_vertex_count_);
  glEndTransformFeedback();
  glDisable(GL_RASTERIZER_DISCARD);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(previous_framebuffer));
  std::vector<float> data(static_cast<size_t>(mesh_vertex_count_) * feedback_floats);
  glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, feedback_buffer_);
  glGetBufferSubData(GL_TRANSFORM_FEEDBACK_BUFFER, 0, static_cast<GLsizeiptr>(data.size() * sizeof(float)),
                     data.data());
  glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, 0);
  glBindVertexArray(0);
  positions.resize(mesh_vertex_count_);
  normals.resize(mesh_vertex_count_);
  if (strains) strains->resize(mesh_vertex_count_);
  for (int v = 0; v < mesh_vertex_count_; ++v) {
    const float* f = &data[feedback_floats * static_cast<size_t>(v)];
    positions[v] = glm::dvec3(f[0], f[1], f[2]) + centre_;
    normals[v] = glm::dvec3(f[3], f[4], f[5]);
    if (strains) (*strains)[v] = {f[6], f[7], f[8]};
  }
}

}  // namespace facewarp
