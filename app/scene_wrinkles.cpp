#include "app/scene_wrinkles.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "app/image_files.h"
#include "app/mesh_picture.h"
#include "app/scene_deformer.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"

namespace facewarp {

namespace {

bool follows_surface(const VertexBinding& b) {
  return b.status != BindStatus::rigid && b.weight >= 1.0;
}

glm::dvec3 orthogonal_part(const glm::dvec3& a, const glm::dvec3& unit) {
  return a - glm::dot(a, unit) * unit;
}

glm::dvec3 normalised(const glm::dvec3& a) {
  double length = glm::length(a);
  return length > 0.0 ? a / length : glm::dvec3(0.0);
}

}  // namespace

Mesh wrinkle_mesh(const ScenePipeline& pipeline, bool* projected) {
  const Mesh& mesh = pipeline.mesh;
  if (projected) *projected = !mesh.has_uvs();
  if (mesh.has_uvs()) return mesh;
  return with_projection_uvs(mesh, pipeline.topology.projection, region_mask(pipeline.scene, mesh.positions.size()));
}

std::vector<bool> region_triangles(const ScenePipeline& pipeline) {
  const Mesh& mesh = pipeline.mesh;
  const std::vector<bool> region = region_mask(pipeline.scene, mesh.positions.size());
  std::vector<bool> in_region(mesh.triangles.size());
  for (size_t t = 0; t < in_region.size(); ++t)
    in_region[t] = region[mesh.triangles[t][0]] && region[mesh.triangles[t][1]] && region[mesh.triangles[t][2]];
  return in_region;
}

WrinkleSpace make_wrinkle_space(const ScenePipeline& pipeline, int size) {
  WrinkleSpace space;
  space.mesh = wrinkle_mesh(pipeline, &space.projected_uvs);
  // Only the region's triangles: the rest of a head may share the face's UVs.
  space.triangles = region_triangles(pipeline);
  space.coverage = rasterize_uvs(space.mesh, size, size, 2, space.triangles);
  space.derivatives = vertex_texture_derivatives(space.mesh);
  const Binding& binding = pipeline.binding->binding;
  space.directions = vertex_texture_directions(space.mesh, pipeline.surface->surface, binding);
  space.scored.assign(space.coverage.texels.size(), 0);
  for (size_t texel = 0; texel < space.scored.size(); ++texel) {
    const SurfacePoint& p = space.coverage.texels[texel];
    if (p.triangle < 0) continue;
    const auto& c = space.mesh.triangles[p.triangle];
    space.scored[texel] = follows_surface(binding.vertices[c[0]]) && follows_surface(binding.vertices[c[1]]) &&
                          follows_surface(binding.vertices[c[2]]);
  }
  return space;
}

DeformerSpec strain_field_spec(const DeformerSpec& spec) {
  return spec.kind == DeformerKind::shell ? spec : DeformerSpec{DeformerKind::shell};
}

Expected<WrinkleWarp> make_wrinkle_warp(const DeformerSpec& spec, const DeformerSource& source, int threads) {
  WrinkleWarp warp;
  auto deformer = make_deformer(spec, source, threads);
  if (!deformer) return deformer.error();
  warp.deformer = std::move(*deformer);
  if (spec.kind != DeformerKind::shell) {
    auto field = make_region_deformer(strain_field_spec(spec), source, threads);
    if (field)
      warp.strain_field.reset(static_cast<ShellDeformer*>(field->release()));
    else
      warp.strain_warning = fmt::format(
          "no thin shell for the skin strain ({}); the wrinkle tier reads the {} deformer's own, which may step "
          "between its pieces",
          field.error().message, to_string(spec.kind));
  }
  return warp;
}

Expected<WrinkleWarp> make_wrinkle_warp(const ScenePipeline& pipeline, const DeformerSpec& spec, int threads) {
  if (!pipeline.surface || !pipeline.binding) return Error{"the scene's binding is not built"};
  return make_wrinkle_warp(spec,
                           {pipeline.scene, pipeline.mesh, pipeline.topology, &*pipeline.surface,
                            &pipeline.binding->binding, nullptr, pipeline.examples.get()},
                           threads);
}

PoseBake bake_pose(const WrinkleSpace& space, WrinkleWarp& warp, std::span<const glm::dvec3> markers,
                   const StrainOptions& options) {
  MeshDeformer& deformer = *warp.deformer;
  deformer.deform(markers);
  PoseBake bake;
  // Per vertex: the strain and the texture axes pushed onto the deformed skin.
  std::vector<std::array<glm::dvec3, 2>> axes;
  deformer.texture_frames(space.derivatives, options, bake.vertex_strain, axes);
  if (warp.strain_field) {
    std::vector<std::array<glm::dvec3, 2>> field_axes;
    warp.strain_field->deform(markers);
    warp.strain_field->texture_frames(space.derivatives, options, bake.vertex_strain, field_axes);
  }
  const size_t vertices = space.mesh.positions.size();
  std::vector<glm::dvec3> tangents(vertices), bitangents(vertices);
  for (size_t i = 0; i < vertices; ++i) {
    tangents[i] = axes[i][0];
    bitangents[i] = axes[i][1];
  }
  const size_t texels = space.coverage.texels.size();
  bake.strain.assign(3 * texels, 0.0f);
  bake.tangent.assign(texels, glm::vec3(1, 0, 0));
  bake.bitangent.assign(texels, glm::vec3(0, 1, 0));
  bake.normal.assign(texels, glm::vec3(0, 0, 1));
  for (size_t texel = 0; texel < texels; ++texel) {
    const SurfacePoint& p = space.coverage.texels[texel];
    if (p.triangle < 0) continue;
    const auto& corners = space.mesh.triangles[p.triangle];
    for (int k = 0; k < 3; ++k) {
      const TextureStrain& s = bake.vertex_strain[corners[k]];
      bake.strain[3 * texel] += static_cast<float>(p.barycentric[k] * s.ss);
      bake.strain[3 * texel + 1] += static_cast<float>(p.barycentric[k] * s.tt);
      bake.strain[3 * texel + 2] += static_cast<float>(p.barycentric[k] * s.st);
    }
    glm::dvec3 n = normalised(interpolate<glm::dvec3>(space.mesh, p, deformer.normals()));
    glm::dvec3 t = normalised(orthogonal_part(interpolate<glm::dvec3>(space.mesh, p, tangents), n));
    glm::dvec3 b =
        normalised(orthogonal_part(orthogonal_part(interpolate<glm::dvec3>(space.mesh, p, bitangents), n), t));
    if (glm::length(n) == 0.0 || glm::length(t) == 0.0 || glm::length(b) == 0.0) continue;
    bake.tangent[texel] = glm::vec3(t);
    bake.bitangent[texel] = glm::vec3(b);
    bake.normal[texel] = glm::vec3(n);
  }
  return bake;
}

Expected<bool> save_strain_maps(const std::filesystem::path& dir, const WrinkleSpace& space, const PoseBake& pose,
                                double range) {
  const int size = space.coverage.width, height = space.coverage.height;
  const size_t texels = space.coverage.texels.size();
  const char* names[3] = {"strain_ss.exr", "strain_tt.exr", "strain_st.exr"};
  for (int c = 0; c < 3; ++c) {
    FloatImage image{size, height, 1, std::vector<float>(texels, 0.0f)};
    for (size_t texel = 0; texel < texels; ++texel)
      if (space.scored[texel]) image.values[texel] = pose.strain[3 * texel + c];
    if (auto saved = save_float_image(dir / names[c], image); !saved) return saved;
  }
  std::vector<unsigned char> picture(3 * texels, 0);
  for (size_t texel = 0; texel < texels; ++texel) {
    if (!space.scored[texel]) continue;
    double ss = pose.strain[3 * texel], tt = pose.strain[3 * texel + 1], shear = 0.5 * pose.strain[3 * texel + 2];
    double smallest = 0.5 * (ss + tt) - std::hypot(0.5 * (ss - tt), shear);
    auto colour = ramp_colour(std::max(0.0, -smallest) / range);
    for (int k = 0; k < 3; ++k) picture[3 * texel + k] = static_cast<unsigned char>(colour[k]);
  }
  return save_png(dir / "compression.png", size, height, 3, picture);
}

std::vector<glm::vec3> tangent_space_normals(const WrinkleSpace& space, const PoseBake& pose, const Mesh& expression) {
  std::vector<glm::dvec3> normals = vertex_normals(expression);
  std::vector<glm::vec3> result(space.coverage.texels.size(), glm::vec3(0, 0, 1));
  for (size_t texel = 0; texel < result.size(); ++texel) {
    if (!space.scored[texel]) continue;
    glm::dvec3 n = normalised(interpolate<glm::dvec3>(space.mesh, space.coverage.texels[texel], normals));
    result[texel] =
        glm::vec3(glm::dot(n, glm::dvec3(pose.tangent[texel])), glm::dot(n, glm::dvec3(pose.bitangent[texel])),
                  glm::dot(n, glm::dvec3(pose.normal[texel])));
  }
  return result;
}

Expected<WrinklePoseSet> load_pose_set(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(*text);
  } catch (const nlohmann::json::exception& e) {
    return Error{fmt::format("{}: {}", path.string(), e.what())};
  }
  WrinklePoseSet set;
  try {
    if (json.value("format", "") != "facewarp-wrinkle-poses")
      return Error{fmt::format("{}: not a facewarp-wrinkle-poses file", path.string())};
    set.scene = json.at("scene").get<std::string>();
    set.size = json.at("size").get<int>();
    set.projected_uvs = json.value("uv", "mesh") == "projection";
    set.marker_names = json.at("marker_names").get<std::vector<std::string>>();
    for (size_t i = 0; i < json.at("poses").size(); ++i) {
      const auto& entry = json["poses"][i];
      WrinklePose pose;
      pose.name = entry.at("name").get<std::string>();
      pose.normal_map = entry.at("normal_map").get<std::string>();
      for (const auto& p : entry.at("markers")) pose.markers.push_back({p.at(0), p.at(1), p.at(2)});
      if (pose.markers.size() != set.marker_names.size())
        return Error{fmt::format("{}: pose {} ('{}') has {} markers, the file names {}", path.string(), i + 1,
                                 pose.name, pose.markers.size(), set.marker_names.size())};
      set.poses.push_back(std::move(pose));
    }
  } catch (const nlohmann::json::exception& e) {
    return Error{fmt::format("{}: {}", path.string(), e.what())};
  }
  return set;
}

Expected<bool> save_pose_set(const std::filesystem::path& path, const WrinklePoseSet& set) {
  nlohmann::json poses = nlohmann::json::array();
  for (const auto& pose : set.poses) {
    nlohmann::json markers = nlohmann::json::array();
    for (const auto& p : pose.markers) markers.push_back({p.x, p.y, p.z});
    poses.push_back({{"name", pose.name}, {"normal_map", pose.normal_map}, {"markers", markers}});
  }
  nlohmann::json json = {
      {"format", "facewarp-wrinkle-poses"},
      {"version", 1},
      {"scene", set.scene},
      {"size", set.size},
      {"uv", set.projected_uvs ? "projection" : "mesh"},
      {"normal_maps", "tangent-space unit normals (x, y, z) in RGB, float32 OpenEXR, row 0 at t = 1"},
      {"marker_names", set.marker_names},
      {"poses", poses}};
  return write_file_atomically(path, json.dump(1) + "\n");
}

namespace {

std::vector<unsigned char> normal_picture(const std::vector<glm::vec3>& normals) {
  std::vector<unsigned char> bytes(3 * normals.size());
  for (size_t i = 0; i < normals.size(); ++i)
    for (int k = 0; k < 3; ++k)
      bytes[3 * i + k] =
          static_cast<unsigned char>(std::lround(255.0 * std::clamp((normals[i][k] + 1.0) / 2.0, 0.0, 1.0)));
  return bytes;
}

}  // namespace

Expected<WrinklePoseSet> make_expression_poses(const ScenePipeline& pipeline, const std::filesystem::path& expressions,
                                               const std::filesystem::path& out, int size,
                                               const std::function<void(int, int)>& progress) {
  std::vector<std::filesystem::path> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(expressions, error))
    if (entry.path().string().ends_with(".obj.gz") || entry.path().extension() == ".obj") files.push_back(entry.path());
  if (error) return Error{fmt::format("{}: {}", expressions.string(), error.message())};
  if (files.empty()) return Error{fmt::format("{}: no expression meshes (*.obj, *.obj.gz)", expressions.string())};
  std::sort(files.begin(), files.end());
  WrinkleSpace space = make_wrinkle_space(pipeline, size);
  auto warp = make_wrinkle_warp(pipeline);
  if (!warp) return warp.error();
  WrinklePoseSet set;
  if (!warp->strain_warning.empty()) set.warnings.push_back(warp->strain_warning);
  set.scene = pipeline.scene.path.string();
  set.size = size;
  set.projected_uvs = space.projected_uvs;
  set.marker_names = pipeline.topology.markers.names;
  std::vector<unsigned char> mask(space.scored.size());
  for (size_t i = 0; i < mask.size(); ++i) mask[i] = space.scored[i] ? 255 : 0;
  if (auto saved = save_png(out / "mask.png", size, size, 1, mask); !saved) return saved.error();
  for (size_t f = 0; f < files.size(); ++f) {
    auto expression = load_mesh(files[f]);
    if (!expression) return expression.error();
    if (expression->positions.size() != pipeline.mesh.positions.size())
      return Error{fmt::format("{}: {} vertices, the scene's mesh has {}", files[f].string(),
                               expression->positions.size(), pipeline.mesh.positions.size())};
    WrinklePose pose;
    pose.name = files[f].filename().string();
    pose.name = pose.name.substr(0, pose.name.find('.'));
    for (const auto& p : pipeline.topology.markers.points) pose.markers.push_back(evaluate(*expression, p));
    PoseBake bake = bake_pose(space, *warp, pose.markers);
    auto target = tangent_space_normals(space, bake, *expression);
    FloatImage image{size, size, 3, std::vector<float>(3 * target.size())};
    for (size_t i = 0; i < target.size(); ++i)
      for (int k = 0; k < 3; ++k) image.values[3 * i + k] = target[i][k];
    pose.normal_map = pose.name + ".exr";
    if (auto saved = save_float_image(out / pose.normal_map, image); !saved) return saved.error();
    if (auto saved = save_png(out / (pose.name + ".png"), size, size, 3, normal_picture(target)); !saved)
      return saved.error();
    if (progress) progress(static_cast<int>(f) + 1, static_cast<int>(files.size()));
    set.poses.push_back(std::move(pose));
  }
  if (auto saved = save_pose_set(out / "poses.json", set); !saved) return saved.error();
  return set;
}

PoseScore score_pose(const std::string& name, const WrinkleSpace& space, const PoseBake& pose,
                     const WrinkleModel& model, const std::vector<glm::vec3>& target, double detail_degrees) {
  PoseScore score{name};
  double count = 0.0, detail = 0.0;
  auto angle = [](const glm::dvec3& a, const glm::dvec3& b) {
    return std::acos(std::clamp(glm::dot(normalised(a), normalised(b)), -1.0, 1.0)) * 180.0 / M_PI;
  };
  for (size_t texel = 0; texel < target.size(); ++texel) {
    if (!space.scored[texel]) continue;
    TextureStrain s{pose.strain[3 * texel], pose.strain[3 * texel + 1], pose.strain[3 * texel + 2]};
    double warp = angle(target[texel], {0, 0, 1}), wrinkles = angle(target[texel], model.normal(texel, s));
    score.warp_degrees += warp;
    score.wrinkles_degrees += wrinkles;
    count += 1.0;
    if (warp > detail_degrees) {
      score.warp_detail_degrees += warp;
      score.wrinkles_detail_degrees += wrinkles;
      detail += 1.0;
    }
  }
  if (count > 0.0) {
    score.warp_degrees /= count;
    score.wrinkles_degrees /= count;
    score.detail_share = detail / count;
  }
  if (detail > 0.0) {
    score.warp_detail_degrees /= detail;
    score.wrinkles_detail_degrees /= detail;
  }
  return score;
}

Expected<bool> save_comparison_picture(const std::filesystem::path& path, const ScenePipeline& pipeline,
                                       const WrinkleSpace& space, const PoseBake& pose, const WrinkleModel& model,
                                       const std::vector<glm::vec3>& target) {
  const int width = space.coverage.width, height = space.coverage.height;
  int x0 = width, x1 = -1, y0 = height, y1 = -1;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (space.scored[static_cast<size_t>(y) * width + x]) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  if (x1 < 0) return Error{fmt::format("{}: no scored texels to show", path.string())};
  const Projection& projection = pipeline.topology.projection;
  const glm::dvec3 light = glm::normalize(-0.45 * projection.right + 0.55 * projection.up + 0.7 * projection.forward);
  const int panel = x1 - x0 + 1, rows = y1 - y0 + 1, gap = 8, caption = 28;
  const double error_range = 5.0;  // degrees at the top of the ramp
  // Top row: shaded normals; bottom row: the pose's compression, and each method's angle error.
  cv::Mat picture(2 * (rows + caption), 3 * panel + 2 * gap, CV_8UC3, cv::Scalar(255, 255, 255));
  auto put = [&](int row, int column, int x, int y, const std::array<int, 3>& rgb) {
    picture.at<cv::Vec3b>(row * (rows + caption) + caption + y - y0, column * (panel + gap) + x - x0) = cv::Vec3b(
        static_cast<unsigned char>(rgb[2]), static_cast<unsigned char>(rgb[1]), static_cast<unsigned char>(rgb[0]));
  };
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      size_t texel = static_cast<size_t>(y) * width + x;
      if (!space.scored[texel]) continue;
      glm::dvec3 t(pose.tangent[texel]), b(pose.bitangent[texel]), n(pose.normal[texel]);
      TextureStrain s{pose.strain[3 * texel], pose.strain[3 * texel + 1], pose.strain[3 * texel + 2]};
      glm::dvec3 local[3] = {glm::dvec3(target[texel]), {0, 0, 1}, model.normal(texel, s)};
      for (int k = 0; k < 3; ++k) {
        glm::dvec3 world = local[k].x * t + local[k].y * b + local[k].z * n;
        int grey =
            static_cast<int>(std::lround(255.0 * (0.08 + 0.92 * std::max(0.0, glm::dot(normalised(world), light)))));
        put(0, k, x, y, {grey, grey, grey});
        if (k == 0) continue;
        double error = std::acos(std::clamp(glm::dot(normalised(local[0]), normalised(local[k])), -1.0, 1.0));
        put(1, k, x, y, ramp_colour(error * 180.0 / M_PI / error_range));
      }
      double smallest = 0.5 * (s.ss + s.tt) - std::hypot(0.5 * (s.ss - s.tt), 0.5 * s.st);
      put(1, 0, x, y, ramp_colour(std::max(0.0, -smallest) / 0.2));
    }
  const char* labels[6] = {
      "ground truth",          "warp only", "warp + wrinkles", "compression (0-0.2)", "error, warp only (0-5 deg)",
      "error, warp + wrinkles"};
  for (int k = 0; k < 6; ++k)
    cv::putText(picture, labels[k], cv::Point((k % 3) * (panel + gap) + 4, (k / 3) * (rows + caption) + 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return save_bgr_png(path, picture);
}

Expected<bool> save_wrinkle_model(const std::filesystem::path& dir, const WrinkleModel& model,
                                  const nlohmann::json& fit) {
  CoefficientTextures textures = coefficient_textures(model);
  nlohmann::json files = nlohmann::json::array();
  for (size_t i = 0; i < textures.rgba.size(); ++i) {
    std::string base = fmt::format("coefficients_{}", i);
    if (auto saved = save_float_image(dir / (base + ".exr"), {textures.width, textures.height, 4, textures.rgba[i]});
        !saved)
      return saved;
    if (auto saved = save_png(dir / (base + ".png"), textures.width, textures.height, 4, textures.rgba8[i]); !saved)
      return saved;
    files.push_back({{"float", base + ".exr"}, {"rgba8", base + ".png"}});
  }
  nlohmann::json guard = nullptr;
  if (!textures.ranges.empty()) {
    const char* sides[2] = {"strain_low.exr", "strain_high.exr"};
    for (int side = 0; side < 2; ++side)
      if (auto saved = save_float_image(dir / sides[side], {textures.width, textures.height, 4, textures.ranges[side]});
          !saved)
        return saved;
    guard = {{"low", sides[0]},
             {"high", sides[1]},
             {"fade", model.fade},
             {"layout", "per texel the lowest / highest training strain (ss, tt, st, 0); all 0: no model"}};
  }
  const int terms = model.degrees.terms();
  nlohmann::json order = nlohmann::json::array();
  for (int k = 0; k < 2; ++k) {
    for (int d = 1; d <= model.degrees.ss; ++d) order.push_back(fmt::format("{}: ss^{}", k ? "y" : "x", d));
    for (int d = 1; d <= model.degrees.tt; ++d) order.push_back(fmt::format("{}: tt^{}", k ? "y" : "x", d));
    for (int d = 1; d <= model.degrees.st; ++d) order.push_back(fmt::format("{}: st^{}", k ? "y" : "x", d));
  }
  nlohmann::json json = {{"format", "facewarp-wrinkle-model"},
                         {"version", 1},
                         {"width", model.width},
                         {"height", model.height},
                         {"degrees", {{"ss", model.degrees.ss}, {"tt", model.degrees.tt}, {"st", model.degrees.st}}},
                         {"terms", terms},
                         {"coefficients", order},
                         {"layout", "coefficient i is channel i % 4 (R, G, B, A) of texture i / 4; unused channels 0"},
                         {"rgba8", "c = scale[i] * (2 * byte / 255 - 1)"},
                         {"rows", "row 0 is t = 1 (the top of the picture): flip when uploading bottom-up"},
                         {"scales", textures.scales},
                         {"textures", files},
                         {"guard", guard},
                         {"fit", fit}};
  return write_file_atomically(dir / "wrinkle_model.json", json.dump(2) + "\n");
}

std::filesystem::path wrinkle_model_file(const std::filesystem::path& path) {
  std::error_code ignored;
  return std::filesystem::is_directory(path, ignored) ? path / "wrinkle_model.json" : path;
}

Expected<WrinkleModel> load_wrinkle_model(const std::filesystem::path& path, const ScenePipeline* pipeline) {
  const std::filesystem::path file = wrinkle_model_file(path);
  auto text = read_file(file);
  if (!text) return text.error();
  const std::string name = file.string();
  nlohmann::json json = nlohmann::json::parse(*text, nullptr, false);
  if (json.is_discarded() || !json.is_object()) return Error{name + ": not a JSON object"};
  if (json.value("format", "") != "facewarp-wrinkle-model")
    return Error{name + ": not a wrinkle model (format should be 'facewarp-wrinkle-model')"};
  WrinkleModel model;
  try {
    model.width = json.at("width").get<int>();
    model.height = json.at("height").get<int>();
    const auto& degrees = json.at("degrees");
    model.degrees = {degrees.at("ss").get<int>(), degrees.at("tt").get<int>(), degrees.at("st").get<int>()};
  } catch (const nlohmann::json::exception& e) {
    return Error{name + ": " + e.what()};
  }
  if (pipeline && json.contains("fit") && json["fit"].is_object() && json["fit"].contains("uvs")) {
    const bool projected = json["fit"]["uvs"] == "projection", scene_projected = !pipeline->mesh.has_uvs();
    if (projected != scene_projected)
      return Error{fmt::format("{}: fitted in the {} UVs, but the mesh of {} has {}", name,
                               projected ? "projection's" : "mesh's", pipeline->scene.path.filename().string(),
                               scene_projected ? "none (its wrinkle maps use the projection's)" : "UVs of its own")};
  }
  const int terms = model.degrees.terms();
  if (model.width < 1 || model.height < 1 || model.degrees.ss < 1 || model.degrees.tt < 1 || model.degrees.st < 1 ||
      terms > max_wrinkle_terms)
    return Error{fmt::format("{}: size {}x{} or degrees {{{}, {}, {}}} out of range", name, model.width, model.height,
                             model.degrees.ss, model.degrees.tt, model.degrees.st)};
  const size_t texels = static_cast<size_t>(model.width) * static_cast<size_t>(model.height);
  const int textures = (2 * terms + 3) / 4;
  if (!json.contains("textures") || !json["textures"].is_array() ||
      static_cast<int>(json["textures"].size()) != textures)
    return Error{fmt::format("{}: {} coefficient textures expected for {} terms", name, textures, terms)};
  model.coefficients.assign(texels * 2 * static_cast<size_t>(terms), 0.0f);
  for (int t = 0; t < textures; ++t) {
    const auto& entry = json["textures"][t];
    if (!entry.is_object() || !entry.contains("float") || !entry["float"].is_string())
      return Error{fmt::format("{}: textures[{}] has no 'float' file", name, t)};
    auto image = load_float_image(file.parent_path() / entry["float"].get<std::string>());
    if (!image) return image.error();
    if (image->width != model.width || image->height != model.height || image->channels != 4)
      return Error{fmt::format("{}: {}x{} with {} channels, expected {}x{} RGBA", entry["float"].get<std::string>(),
                               image->width, image->height, image->channels, model.width, model.height)};
    for (int c = 0; c < 4; ++c) {
      const int i = 4 * t + c;  // coefficient i = k·terms + j
      if (i >= 2 * terms) break;
      for (size_t texel = 0; texel < texels; ++texel)
        model.coefficients[texel * 2 * static_cast<size_t>(terms) + static_cast<size_t>(i)] =
            image->values[4 * texel + static_cast<size_t>(c)];
    }
  }
  // The guard (models written before it have none: unguarded).
  if (json.contains("guard") && !json["guard"].is_null()) {
    const auto& guard = json["guard"];
    if (!guard.is_object() || !guard.contains("low") || !guard["low"].is_string() || !guard.contains("high") ||
        !guard["high"].is_string() || !guard.contains("fade") || !guard["fade"].is_number())
      return Error{name + ": 'guard' needs 'low', 'high' (file names) and 'fade' (a number)"};
    model.fade = guard["fade"].get<float>();
    if (!(model.fade > 0.0f) || !std::isfinite(model.fade))
      return Error{fmt::format("{}: guard fade {} is not a positive number", name, model.fade)};
    model.ranges.assign(texels * 6, 0.0f);
    for (int side = 0; side < 2; ++side) {
      const std::string box = guard[side ? "high" : "low"].get<std::string>();
      auto image = load_float_image(file.parent_path() / box);
      if (!image) return image.error();
      if (image->width != model.width || image->height != model.height || image->channels != 4)
        return Error{fmt::format("{}: {}x{} with {} channels, expected {}x{} RGBA", box, image->width, image->height,
                                 image->channels, model.width, model.height)};
      for (size_t texel = 0; texel < texels; ++texel)
        for (int c = 0; c < 3; ++c) model.ranges[texel * 6 + 3 * side + c] = image->values[4 * texel + c];
    }
  }
  return model;
}

Expected<bool> save_regularisation_table(const std::filesystem::path& csv, const RegularisationSelection& selection) {
  std::string text = "regularisation,window,loss,mean_ratio,worst_ratio,worst_pose,chosen\n";
  for (const auto& score : selection.table)
    text += fmt::format("{:g},{},{:.6g},{:.6g},{:.6g},{},{}\n", score.regularisation, score.window, score.loss,
                        score.mean_ratio, score.worst_ratio, score.worst_pose,
                        score.regularisation == selection.regularisation && score.window == selection.window ? 1 : 0);
  return write_file_atomically(csv, text);
}

Expected<bool> save_degree_table(const std::filesystem::path& csv, const std::filesystem::path& png,
                                 const DegreeSelection& selection) {
  std::vector<DegreeScore> table = selection.table;
  std::stable_sort(table.begin(), table.end(),
                   [](const DegreeScore& a, const DegreeScore& b) { return a.degrees.terms() < b.degrees.terms(); });
  std::string text = "L,M,N,terms,training_ratio,validation_ratio,chosen\n";
  double top = 0.0;
  for (const auto& score : table) {
    text += fmt::format("{},{},{},{},{:.6g},{:.6g},{}\n", score.degrees.ss, score.degrees.tt, score.degrees.st,
                        score.degrees.terms(), score.training_ratio, score.validation_ratio,
                        score.degrees == selection.chosen ? 1 : 0);
    top = std::max({top, score.training_ratio, score.validation_ratio});
  }
  if (auto saved = write_file_atomically(csv, text); !saved) return saved;
  // Two polylines over the table in terms order: training (blue) and leave-one-out validation (red).
  const int width = 900, height = 420, left = 60, right = 20, bottom = 70, upper = 40;
  cv::Mat plot(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  top = top > 0.0 ? top * 1.05 : 1.0;
  auto at = [&](size_t i, double ratio) {
    double x = left + (width - left - right) *
                          (table.size() > 1 ? static_cast<double>(i) / static_cast<double>(table.size() - 1) : 0.5);
    double y = height - bottom - (height - bottom - upper) * ratio / top;
    return cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  };
  cv::line(plot, {left, height - bottom}, {width - right, height - bottom}, cv::Scalar(0, 0, 0));
  cv::line(plot, {left, upper}, {left, height - bottom}, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < table.size(); ++i) {
    if (i > 0) {
      cv::line(plot, at(i - 1, table[i - 1].training_ratio), at(i, table[i].training_ratio), cv::Scalar(200, 80, 30),
               2);
      cv::line(plot, at(i - 1, table[i - 1].validation_ratio), at(i, table[i].validation_ratio),
               cv::Scalar(40, 40, 220), 2);
    }
    const auto& d = table[i].degrees;
    cv::Point label = at(i, 0.0);
    cv::putText(plot, fmt::format("{}{}{}", d.ss, d.tt, d.st),
                {label.x - 10, height - bottom + 18 + 14 * static_cast<int>(i % 2)}, cv::FONT_HERSHEY_PLAIN, 0.8,
                cv::Scalar(0, 0, 0));
    if (d == selection.chosen) cv::circle(plot, at(i, table[i].validation_ratio), 7, cv::Scalar(0, 0, 0), 2);
  }
  cv::putText(plot,
              "Eq. 9 error/variance ratio per {L,M,N}: training (blue), leave-one-pose-out (red), chosen (circle)",
              {left, 24}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0));
  cv::putText(plot, fmt::format("{:.3g}", top), {4, upper + 4}, cv::FONT_HERSHEY_PLAIN, 0.9, cv::Scalar(0, 0, 0));
  cv::putText(plot, "0", {40, height - bottom + 4}, cv::FONT_HERSHEY_PLAIN, 0.9, cv::Scalar(0, 0, 0));
  return save_bgr_png(png, plot);
}

}  // namespace facewarp
