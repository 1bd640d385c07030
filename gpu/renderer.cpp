#include "gpu/renderer.h"

#include <epoxy/gl.h>

#include <cstring>

#include <fmt/format.h>
#include <glm/ext/matrix_transform.hpp>
#include <glm/matrix.hpp>

#include "geometry/wrinkle_model.h"

namespace facewarp {
namespace {

// Rows reversed (`row` elements each): files store the top row first, OpenGL the bottom row.
template <class T>
void copy_flipped(const T* from, T* to, size_t row, int rows) {
  for (int y = 0; y < rows; ++y) std::memcpy(to + row * y, from + row * (rows - 1 - y), row * sizeof(T));
}

// The bound read framebuffer's RGBA pixels (GL_UNSIGNED_BYTE or GL_FLOAT), top row first.
template <class Image>
Image read_rgba(int width, int height, GLenum type) {
  Image image;
  image.width = width;
  image.height = height;
  using Value = typename decltype(image.pixels)::value_type;
  std::vector<Value> bottom_up(4 * static_cast<size_t>(width) * height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, type, bottom_up.data());
  image.pixels.resize(bottom_up.size());
  copy_flipped(bottom_up.data(), image.pixels.data(), 4 * static_cast<size_t>(width), height);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return image;
}

// Samples per micro-patch border edge for the patch-edge overlay.
constexpr int border_samples = 8;

unsigned make_texture(const RgbaImage& image, bool srgb) {
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  // Images are stored top row first; UV v = 0 is the bottom row.
  std::vector<uint8_t> flipped(image.pixels.size());
  size_t row = 4 * static_cast<size_t>(image.width);
  copy_flipped(image.pixels.data(), flipped.data(), row, image.height);
  glTexImage2D(GL_TEXTURE_2D, 0, srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8, image.width, image.height, 0, GL_RGBA,
               GL_UNSIGNED_BYTE, flipped.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return texture;
}

}  // namespace

Expected<std::unique_ptr<Renderer>> Renderer::create(const GpuDeformer& deformer) {
  std::unique_ptr<Renderer> r(new Renderer(deformer));
  struct Build {
    ShaderProgram* program;
    std::vector<std::string> stages;
  };
  for (auto& [program, stages] : {Build{&r->skin_program_, {"deform.vert", "skin.frag"}},
                                  Build{&r->solid_mesh_program_, {"deform.vert", "solid.frag"}},
                                  Build{&r->overlay_program_, {"overlay.vert", "solid.frag"}},
                                  Build{&r->patch_program_, {"patch_edges.vert", "solid.frag"}}}) {
    auto built = ShaderProgram::build(stages);
    if (!built) return built.error();
    *program = std::move(*built);
  }

  // Control polyhedron: vertex positions of S' (markers first) per frame, edges fixed.
  const ControlMesh& control = deformer.surface().mesh();
  glGenVertexArrays(1, &r->overlay_array_);
  glBindVertexArray(r->overlay_array_);
  glGenBuffers(1, &r->overlay_buffer_);
  glBindBuffer(GL_ARRAY_BUFFER, r->overlay_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max(control.vertex_count, 1) * 3 * sizeof(float)), nullptr,
               GL_STREAM_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  std::vector<uint32_t> edges;
  for (const auto& e : control.edges) {
    edges.push_back(static_cast<uint32_t>(e[0]));
    edges.push_back(static_cast<uint32_t>(e[1]));
  }
  r->polyhedron_edge_count_ = static_cast<int>(control.edges.size());
  glGenBuffers(1, &r->polyhedron_edges_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->polyhedron_edges_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(edges.size() * sizeof(uint32_t)), edges.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);

  // Micro-patch borders as line segments of (patch, u, v) samples, evaluated on S' by the shader.
  struct Sample {
    int32_t patch;
    float u, v;
  };
  std::vector<Sample> samples;
  int patch_count = static_cast<int>(deformer.surface().micro_patches().size());
  const glm::vec2 corners[3] = {{1, 0}, {0, 1}, {0, 0}};
  for (int p = 0; p < patch_count; ++p)
    for (int side = 0; side < 3; ++side)
      for (int k = 0; k < border_samples; ++k)
        for (int end = 0; end < 2; ++end) {
          float s = static_cast<float>(k + end) / border_samples;
          glm::vec2 uv = corners[side] + s * (corners[(side + 1) % 3] - corners[side]);
          samples.push_back({p, uv.x, uv.y});
        }
  r->patch_line_vertex_count_ = static_cast<int>(samples.size());
  glGenVertexArrays(1, &r->patch_array_);
  glBindVertexArray(r->patch_array_);
  glGenBuffers(1, &r->patch_buffer_);
  glBindBuffer(GL_ARRAY_BUFFER, r->patch_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(samples.size() * sizeof(Sample)), samples.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribIPointer(0, 1, GL_INT, sizeof(Sample), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(Sample), reinterpret_cast<const void*>(4));
  glBindVertexArray(0);

  glGenBuffers(1, &r->singular_indices_);
  glGenVertexArrays(1, &r->scratch_array_);
  glGenBuffers(1, &r->scratch_buffer_);
  return r;
}

Renderer::~Renderer() {
  GLuint buffers[] = {overlay_buffer_, polyhedron_edges_, singular_indices_,
                      patch_buffer_,   scratch_buffer_,   texture_space_indices_};
  glDeleteBuffers(6, buffers);
  GLuint arrays[] = {overlay_array_, patch_array_, scratch_array_};
  glDeleteVertexArrays(3, arrays);
  GLuint textures[] = {diffuse_texture_, normal_texture_};
  glDeleteTextures(2, textures);
}

void Renderer::set_textures(const RgbaImage* diffuse, const RgbaImage* normal_map) {
  GLuint textures[] = {diffuse_texture_, normal_texture_};
  glDeleteTextures(2, textures);
  diffuse_texture_ = diffuse ? make_texture(*diffuse, true) : 0;
  normal_texture_ = normal_map ? make_texture(*normal_map, false) : 0;
}

void Renderer::set_singular_vertices(const std::vector<int>& mesh_vertices) {
  std::vector<uint32_t> indices(mesh_vertices.begin(), mesh_vertices.end());
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, singular_indices_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)), indices.data(),
               GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  singular_count_ = static_cast<int>(indices.size());
}

glm::dmat4 Renderer::view_projection(const RenderSettings& settings) const {
  double aspect = static_cast<double>(settings.width) / std::max(settings.height, 1);
  return settings.camera.projection(aspect) * settings.camera.view();
}

void Renderer::upload_overlay_positions() {
  const auto& positions = deformer_.surface().positions();
  overlay_staging_.resize(positions.size() * 3);
  for (size_t i = 0; i < positions.size(); ++i) {
    glm::dvec3 p = positions[i] - deformer_.centre();
    overlay_staging_[3 * i] = static_cast<float>(p.x);
    overlay_staging_[3 * i + 1] = static_cast<float>(p.y);
    overlay_staging_[3 * i + 2] = static_cast<float>(p.z);
  }
  glBindBuffer(GL_ARRAY_BUFFER, overlay_buffer_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(overlay_staging_.size() * sizeof(float)),
                  overlay_staging_.data());
}

WrinkleTextures::WrinkleTextures(const WrinkleModel& model) {
  CoefficientTextures textures = coefficient_textures(model);
  // The coefficient layers, then the guard's two box layers (lowest, highest strain) when it has one.
  std::vector<std::vector<float>>& all = textures.rgba;
  coefficient_layers_ = static_cast<int>(all.size());
  for (auto& box : textures.ranges) all.push_back(std::move(box));
  guarded_ = !textures.ranges.empty();
  fade_ = model.fade;
  const int width = textures.width, height = textures.height, layers = static_cast<int>(all.size());
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D_ARRAY, texture_);
  int levels = 1;
  while ((std::max(width, height) >> levels) > 0) ++levels;
  glTexStorage3D(GL_TEXTURE_2D_ARRAY, levels, GL_RGBA32F, width, height, layers);
  // The maps are stored top row first (t = 1); UV t = 0 is the texture's first row.
  std::vector<float> flipped(4 * static_cast<size_t>(width) * height);
  size_t row = 4 * static_cast<size_t>(width);
  for (int layer = 0; layer < layers; ++layer) {
    copy_flipped(all[layer].data(), flipped.data(), row, height);
    glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, layer, width, height, 1, GL_RGBA, GL_FLOAT, flipped.data());
  }
  // The model is linear in its coefficients, so averaging them (mipmaps, bilinear) averages the
  // normals' polynomials: filtering is sound. The boxes average into the boxes of the neighbourhood.
  glGenerateMipmap(GL_TEXTURE_2D_ARRAY);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glBindTexture(GL_TEXTURE_2D_ARRAY, 0);
  degrees_ = {model.degrees.ss, model.degrees.tt, model.degrees.st};
}

WrinkleTextures::~WrinkleTextures() {
  glDeleteTextures(1, &texture_);
}

void Renderer::set_wrinkle_model(const WrinkleModel* model) {
  wrinkles_ =
      model && model->width > 0 && model->height > 0 ? std::make_shared<const WrinkleTextures>(*model) : nullptr;
}

void Renderer::set_texture_space_triangles(const std::vector<bool>& triangles) {
  glDeleteBuffers(1, &texture_space_indices_);
  texture_space_indices_ = 0;
  texture_space_index_count_ = 0;
  if (triangles.empty()) return;
  std::vector<uint32_t> indices;
  const auto& all = deformer_.triangle_indices();
  for (size_t t = 0; t < triangles.size() && 3 * t + 2 < all.size(); ++t)
    if (triangles[t]) indices.insert(indices.end(), {all[3 * t], all[3 * t + 1], all[3 * t + 2]});
  glGenBuffers(1, &texture_space_indices_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, texture_space_indices_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(indices.size(), 1) * sizeof(uint32_t)),
               indices.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  texture_space_index_count_ = static_cast<int>(indices.size());
}

void Renderer::draw(const RenderSettings& settings) {
  glViewport(0, 0, settings.width, settings.height);
  glClearColor(settings.background.r, settings.background.g, settings.background.b, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (settings.texture_space)
    glDisable(GL_DEPTH_TEST);
  else
    glEnable(GL_DEPTH_TEST);
  glEnable(GL_MULTISAMPLE);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glDisable(GL_CULL_FACE);

  // Positions on the GPU are relative to the mesh's centre: fold it into the matrix.
  glm::mat4 mvp(view_projection(settings) * glm::translate(glm::dmat4(1.0), deformer_.centre()));
  last_mvp_ = mvp;
  glm::dmat3 camera_to_world = glm::transpose(glm::dmat3(settings.camera.view()));
  glm::vec3 eye(settings.camera.eye() - deformer_.centre());

  skin_program_.use();
  deformer_.bind_for_drawing(skin_program_);
  skin_program_.set("model_view_projection", mvp);
  skin_program_.set("camera_to_world", glm::mat3(camera_to_world));
  skin_program_.set("eye", eye);
  skin_program_.set("shading", static_cast<int>(settings.shading));
  skin_program_.set("skin_albedo", settings.skin_albedo);
  skin_program_.set("point_size", 1.0f);
  skin_program_.set("depth_bias", 0.0f);
  skin_program_.set("has_diffuse_map", diffuse_texture_ ? 1 : 0);
  skin_program_.set("has_normal_map", normal_texture_ ? 1 : 0);
  skin_program_.set("diffuse_map", 0);
  skin_program_.set("normal_map", 1);
  skin_program_.set("wrinkle_coefficients", 2);
  const bool wrinkles = settings.wrinkles && wrinkles_ && deformer_.has_texture_directions();
  skin_program_.set("wrinkles", wrinkles ? 1 : 0);
  skin_program_.set("wrinkle_degrees", wrinkles_ ? wrinkles_->degrees() : glm::ivec3(0));
  skin_program_.set("wrinkle_guard", wrinkles_ && wrinkles_->guarded() ? 1 : 0);
  skin_program_.set("wrinkle_box_layer", wrinkles_ ? wrinkles_->coefficient_layers() : 0);
  skin_program_.set("wrinkle_fade", wrinkles_ ? wrinkles_->fade() : 1.0f);
  skin_program_.set("compression_range", settings.compression_range);
  skin_program_.set("texture_space", settings.texture_space ? 1 : 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, diffuse_texture_);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, normal_texture_);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D_ARRAY, wrinkles_ ? wrinkles_->texture() : 0);
  glActiveTexture(GL_TEXTURE0);
  if (settings.texture_space && texture_space_indices_) {
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, texture_space_indices_);
    glDrawElements(GL_TRIANGLES, texture_space_index_count_, GL_UNSIGNED_INT, nullptr);
  } else {
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, deformer_.triangle_buffer());
    glDrawElements(GL_TRIANGLES, 3 * deformer_.triangle_count(), GL_UNSIGNED_INT, nullptr);
  }
  if (settings.texture_space) {
    glBindVertexArray(0);
    return;
  }

  const Overlays& overlays = settings.overlays;
  if (overlays.wireframe || (overlays.singular_vertices && singular_count_ > 0)) {
    solid_mesh_program_.use();
    deformer_.bind_for_drawing(solid_mesh_program_);
    solid_mesh_program_.set("model_view_projection", mvp);
    if (overlays.wireframe) {
      solid_mesh_program_.set("overlay_colour", settings.wire_colour);
      solid_mesh_program_.set("disc", 0);
      solid_mesh_program_.set("point_size", 1.0f);
      solid_mesh_program_.set("depth_bias", 0.0005f);
      glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, deformer_.triangle_buffer());
      glDrawElements(GL_TRIANGLES, 3 * deformer_.triangle_count(), GL_UNSIGNED_INT, nullptr);
      glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    }
    if (overlays.singular_vertices && singular_count_ > 0) {
      solid_mesh_program_.set("overlay_colour", settings.singular_colour);
      solid_mesh_program_.set("disc", 1);
      solid_mesh_program_.set("point_size", settings.marker_size * 0.6f);
      solid_mesh_program_.set("depth_bias", 0.002f);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, singular_indices_);
      glDrawElements(GL_POINTS, singular_count_, GL_UNSIGNED_INT, nullptr);
    }
  }

  if (overlays.patch_edges) {
    patch_program_.use();
    deformer_.bind_patches();
    patch_program_.set("model_view_projection", mvp);
    patch_program_.set("overlay_colour", settings.patch_edge_colour);
    patch_program_.set("disc", 0);
    glBindVertexArray(patch_array_);
    glDrawArrays(GL_LINES, 0, patch_line_vertex_count_);
  }

  if (overlays.control_polyhedron || overlays.markers) {
    upload_overlay_positions();
    overlay_program_.use();
    overlay_program_.set("model_view_projection", mvp);
    glBindVertexArray(overlay_array_);
    if (overlays.control_polyhedron) {
      overlay_program_.set("overlay_colour", settings.polyhedron_colour);
      overlay_program_.set("disc", 0);
      overlay_program_.set("point_size", 1.0f);
      glDrawElements(GL_LINES, 2 * polyhedron_edge_count_, GL_UNSIGNED_INT, nullptr);
    }
    if (overlays.markers) {
      overlay_program_.set("overlay_colour", settings.marker_colour);
      overlay_program_.set("disc", 1);
      overlay_program_.set("point_size", settings.marker_size);
      glDrawArrays(GL_POINTS, 0, deformer_.surface().mesh().marker_count);
    }
  }
  glBindVertexArray(0);
}

void Renderer::upload_scratch(std::span<const glm::dvec3> points) {
  std::vector<float> data(points.size() * 3);
  for (size_t i = 0; i < points.size(); ++i) {
    glm::dvec3 p = points[i] - deformer_.centre();
    for (int k = 0; k < 3; ++k) data[3 * i + k] = static_cast<float>(p[k]);
  }
  glBindVertexArray(scratch_array_);
  glBindBuffer(GL_ARRAY_BUFFER, scratch_buffer_);
  if (data.size() > scratch_capacity_) {
    scratch_capacity_ = data.size();
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STREAM_DRAW);
  } else {
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data());
  }
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  overlay_program_.use();
  overlay_program_.set("model_view_projection", last_mvp_);
}

void Renderer::draw_points(std::span<const glm::dvec3> points, const glm::vec4& colour, float size) {
  if (points.empty()) return;
  upload_scratch(points);
  overlay_program_.set("overlay_colour", colour);
  overlay_program_.set("disc", 1);
  overlay_program_.set("point_size", size);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(points.size()));
  glBindVertexArray(0);
}

void Renderer::draw_lines(std::span<const glm::dvec3> segment_ends, const glm::vec4& colour) {
  if (segment_ends.size() < 2) return;
  upload_scratch(segment_ends);
  overlay_program_.set("overlay_colour", colour);
  overlay_program_.set("disc", 0);
  overlay_program_.set("point_size", 1.0f);
  glEnable(GL_DEPTH_TEST);
  glLineWidth(1.0f);
  glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(segment_ends.size() / 2 * 2));
  glBindVertexArray(0);
}

void clear_framebuffer(int width, int height, const glm::vec3& colour) {
  glViewport(0, 0, width, height);
  glClearColor(colour.r, colour.g, colour.b, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

void bind_window_framebuffer() {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

RgbaImage read_window_pixels(int width, int height) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  return read_rgba<RgbaImage>(width, height, GL_UNSIGNED_BYTE);
}

Expected<std::unique_ptr<OffscreenTarget>> OffscreenTarget::create(int width, int height, int samples,
                                                                   bool float_colour) {
  const GLenum format = float_colour ? GL_RGBA32F : GL_RGBA8;
  std::unique_ptr<OffscreenTarget> t(new OffscreenTarget);
  t->width_ = width;
  t->height_ = height;
  GLint max_samples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  samples = std::clamp(samples, 1, static_cast<int>(max_samples));
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width < 1 || height < 1 || width > max_size || height > max_size)
    return Error{fmt::format("image size {}x{} is outside 1..{}", width, height, max_size)};
  glGenFramebuffers(1, &t->framebuffer_);
  glBindFramebuffer(GL_FRAMEBUFFER, t->framebuffer_);
  auto attach = [&](unsigned& renderbuffer, GLenum internal_format, GLenum attachment) {
    glGenRenderbuffers(1, &renderbuffer);
    glBindRenderbuffer(GL_RENDERBUFFER, renderbuffer);
    // One sample: a plain buffer (some drivers round a multisampled request of one sample up).
    if (samples > 1)
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, internal_format, width, height);
    else
      glRenderbufferStorage(GL_RENDERBUFFER, internal_format, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, renderbuffer);
  };
  attach(t->colour_, format, GL_COLOR_ATTACHMENT0);
  attach(t->depth_, GL_DEPTH_COMPONENT24, GL_DEPTH_ATTACHMENT);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    return Error{fmt::format("cannot make a {}x{} framebuffer with {} samples", width, height, samples)};
  glGenFramebuffers(1, &t->resolved_framebuffer_);
  glBindFramebuffer(GL_FRAMEBUFFER, t->resolved_framebuffer_);
  glGenRenderbuffers(1, &t->resolved_colour_);
  glBindRenderbuffer(GL_RENDERBUFFER, t->resolved_colour_);
  glRenderbufferStorage(GL_RENDERBUFFER, format, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t->resolved_colour_);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return t;
}

OffscreenTarget::~OffscreenTarget() {
  GLuint framebuffers[] = {framebuffer_, resolved_framebuffer_};
  glDeleteFramebuffers(2, framebuffers);
  GLuint renderbuffers[] = {colour_, depth_, resolved_colour_};
  glDeleteRenderbuffers(3, renderbuffers);
}

void OffscreenTarget::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
}

void OffscreenTarget::resolve() const {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolved_framebuffer_);
  glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolved_framebuffer_);
}

RgbaFloatImage OffscreenTarget::read_float() const {
  resolve();
  return read_rgba<RgbaFloatImage>(width_, height_, GL_FLOAT);
}

RgbaImage OffscreenTarget::read() const {
  resolve();
  return read_rgba<RgbaImage>(width_, height_, GL_UNSIGNED_BYTE);
}

}  // namespace facewarp
