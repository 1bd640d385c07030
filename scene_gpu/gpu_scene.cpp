// The GPU scene: the pipeline's mesh, control surface and binding uploaded, the played deformer's data
// attached, the textures and wrinkle model loaded.
#include "scene_gpu/gpu_scene.h"

#include <cmath>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/scene_binding.h"
#include "app/scene_deformer.h"
#include "geometry/file_io.h"
#include "geometry/shell_deformer.h"
#include "geometry/texture_space.h"

namespace facewarp {

Expected<RgbaImage> load_image(const std::filesystem::path& path) {
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (image.empty()) return Error{path.string() + ": cannot read the image (PNG, JPEG, TIFF, EXR)"};
  cv::Mat rgba;
  cv::cvtColor(image, rgba, cv::COLOR_BGR2RGBA);
  RgbaImage result;
  result.width = rgba.cols;
  result.height = rgba.rows;
  result.pixels.assign(rgba.data, rgba.data + rgba.total() * 4);
  return result;
}

OrbitCamera scene_camera(const ScenePipeline& pipeline, double aspect) {
  if (pipeline.scene.camera) return *pipeline.scene.camera;
  OrbitCamera camera;
  glm::dvec3 forward = pipeline.topology.projection.forward;
  camera.yaw = glm::degrees(std::atan2(forward.x, forward.z));
  camera.pitch = glm::degrees(std::asin(std::clamp(forward.y, -1.0, 1.0)));
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const auto& p : pipeline.mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  camera.frame((lo + hi) / 2.0, glm::length(hi - lo) / 2.0, aspect);
  return camera;
}

void GpuScene::deform(std::span<const glm::dvec3> markers) {
  deformer->deform(markers);
  if (kind == DeformerKind::shell)
    deformer->deform_shell(markers);
  else if (kind == DeformerKind::rbf)
    deformer->upload_deformed(*warp.deformer, markers, derivatives);
}

Expected<bool> play_deformer(GpuScene& scene, const ScenePipeline& pipeline, const DeformerSpec& spec) {
  auto warp = make_wrinkle_warp(pipeline, spec);
  if (!warp) return warp.error();
  scene.warp = std::move(*warp);
  scene.kind = spec.kind;
  if (scene.derivatives.empty()) scene.derivatives = vertex_texture_derivatives(wrinkle_mesh(pipeline));
  if (!scene.warp.strain_warning.empty()) fmt::print(stderr, "facewarp: warning: {}\n", scene.warp.strain_warning);
  if (const ShellDeformer* shell = scene.warp.shell()) scene.deformer->attach_shell(*shell, scene.derivatives);
  if (const PieceMotions* pieces = piece_motions(*scene.warp.deformer))
    scene.deformer->attach_pieces(*pieces);
  else
    scene.deformer->detach_pieces();
  if (const ExampleShapes* examples = example_shapes(*scene.warp.deformer))
    scene.deformer->attach_examples(*examples);
  else
    scene.deformer->detach_examples();
  return true;
}

Expected<GpuScene> make_gpu_scene(const ScenePipeline& pipeline, bool load_wrinkle_model) {
  GpuScene scene;
  // The mesh with the UVs the wrinkle maps use, so that its texture coordinates are theirs.
  const Mesh mesh = wrinkle_mesh(pipeline);
  auto deformer =
      GpuDeformer::create(mesh, pipeline.surface->surface, pipeline.binding->binding, pipeline.surface->offsets);
  if (!deformer) return deformer.error();
  scene.deformer = std::move(*deformer);
  scene.deformer->set_texture_directions(
      vertex_texture_directions(mesh, pipeline.surface->surface, pipeline.binding->binding));
  auto renderer = Renderer::create(*scene.deformer);
  if (!renderer) return renderer.error();
  scene.renderer = std::move(*renderer);
  if (load_wrinkle_model && !pipeline.scene.wrinkle_model.empty())
    if (auto set = set_gpu_wrinkle_model(scene, pipeline, pipeline.scene.resolve(pipeline.scene.wrinkle_model)); !set)
      return Error{pipeline.scene.path.string() + ": wrinkles: " + set.error().message};
  std::optional<RgbaImage> diffuse, normal_map;
  if (!pipeline.scene.diffuse_texture.empty()) {
    auto image = load_image(pipeline.scene.resolve(pipeline.scene.diffuse_texture));
    if (!image) return image.error();
    diffuse = std::move(*image);
  }
  if (!pipeline.scene.normal_texture.empty()) {
    auto image = load_image(pipeline.scene.resolve(pipeline.scene.normal_texture));
    if (!image) return image.error();
    normal_map = std::move(*image);
  }
  if ((diffuse || normal_map) && !pipeline.mesh.has_uvs())
    return Error{pipeline.scene.path.string() + ": the scene has textures but its mesh has no texture coordinates"};
  scene.renderer->set_textures(diffuse ? &*diffuse : nullptr, normal_map ? &*normal_map : nullptr);
  std::vector<int> singular;
  const auto& vertices = pipeline.binding->binding.vertices;
  for (size_t v = 0; v < vertices.size(); ++v)
    if (vertices[v].status == BindStatus::singular) singular.push_back(static_cast<int>(v));
  scene.renderer->set_singular_vertices(singular);
  return scene;
}

Expected<bool> set_gpu_wrinkle_model(GpuScene& scene, const ScenePipeline& pipeline,
                                     const std::filesystem::path& model) {
  auto loaded = load_wrinkle_model(model, &pipeline);
  if (!loaded) return loaded.error();
  scene.renderer->set_wrinkle_model(&*loaded);
  return true;
}

Expected<bool> apply_overlay_list(const std::string& list, const ScenePipeline& pipeline, GpuScene& scene,
                                  RenderSettings& settings) {
  size_t begin = 0;
  while (begin <= list.size()) {
    size_t end = list.find(',', begin);
    if (end == std::string::npos) end = list.size();
    std::string word = list.substr(begin, end - begin);
    begin = end + 1;
    if (word.empty()) continue;
    if (word == "markers")
      settings.overlays.markers = true;
    else if (word == "polyhedron")
      settings.overlays.control_polyhedron = true;
    else if (word == "patches")
      settings.overlays.patch_edges = true;
    else if (word == "singular")
      settings.overlays.singular_vertices = true;
    else if (word == "wireframe")
      settings.overlays.wireframe = true;
    else if (word == "binding") {
      scene.deformer->set_vertex_colours(binding_vertex_colours(pipeline.binding->binding));
      settings.shading = Shading::colours;
    } else {
      return Error{fmt::format(
          "unknown overlay '{}' (expected markers, polyhedron, patches, binding, singular, wireframe)", word)};
    }
  }
  return true;
}

std::vector<std::array<float, 3>> binding_vertex_colours(const Binding& binding) {
  std::vector<std::array<float, 3>> colours;
  for (const auto& c : binding_colours(binding))
    colours.push_back(
        {static_cast<float>(c[0]) / 255.0f, static_cast<float>(c[1]) / 255.0f, static_cast<float>(c[2]) / 255.0f});
  return colours;
}

Expected<bool> save_png(const std::filesystem::path& path, const RgbaImage& image) {
  cv::Mat rgba(image.height, image.width, CV_8UC4, const_cast<uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  std::vector<uchar> png;
  if (!cv::imencode(".png", bgr, png)) return Error{path.string() + ": cannot encode the PNG"};
  return write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace facewarp
