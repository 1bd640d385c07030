#include "app/scene_examples.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/scene_deformer.h"
#include "app/scene_pieces.h"
#include "geometry/mesh_io.h"
#include "geometry/mesh_setup.h"

namespace facewarp {

Expected<ExampleMeshes> load_example_meshes(const Scene& scene, const Mesh& mesh,
                                            const std::function<void(int, int)>& progress) {
  const std::string where = scene.path.empty() ? std::string("scene") : scene.path.string();
  std::vector<std::filesystem::path> files;
  for (const std::string& entry : scene.examples.meshes) {
    const std::filesystem::path path = scene.resolve(entry);
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      std::vector<std::filesystem::path> inside;
      for (const auto& item : std::filesystem::directory_iterator(path, error))
        if (item.is_regular_file() && is_mesh_file(item.path())) inside.push_back(item.path());
      if (error) return Error{fmt::format("{}: examples: {}: {}", where, path.string(), error.message())};
      if (inside.empty())
        return Error{fmt::format("{}: examples: {} holds no mesh files (.obj, .ply, .off, .stl, also .gz)", where,
                                 path.string())};
      std::sort(inside.begin(), inside.end());
      files.insert(files.end(), inside.begin(), inside.end());
    } else if (std::filesystem::exists(path, error)) {
      files.push_back(path);
    } else {
      return Error{fmt::format("{}: examples: {} does not exist", where, path.string())};
    }
  }
  ExampleMeshes examples;
  std::set<std::string> names;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::filesystem::path& file = files[i];
    const std::string name = mesh_file_stem(file);
    if (!names.insert(name).second)
      return Error{
          fmt::format("{}: examples: two examples are named '{}' (the second is {})", where, name, file.string())};
    auto loaded = load_mesh(file);
    if (!loaded) return Error{fmt::format("{}: example '{}': {}", where, name, loaded.error().message)};
    if (loaded->positions.size() != mesh.positions.size())
      return Error{
          fmt::format("{}: has {} vertices, the scene's mesh {}: an example must be the scene's mesh in "
                      "another shape, vertex for vertex",
                      file.string(), loaded->positions.size(), mesh.positions.size())};
    for (size_t v = 0; v < loaded->positions.size(); ++v) {
      const glm::dvec3& p = loaded->positions[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        return Error{fmt::format("{}: vertex {} is not finite", file.string(), v)};
    }
    examples.names.push_back(name);
    examples.files.push_back(file);
    examples.positions.push_back(std::move(loaded->positions));
    if (progress) progress(static_cast<int>(i + 1), static_cast<int>(files.size()));
  }
  return examples;
}

Expected<ExampleShapes> make_scene_example_shapes(const Scene& scene, const Mesh& mesh, const ExampleMeshes& examples,
                                                  std::span<const SurfacePoint> points, MeshDeformer& deformer) {
  const std::string where = scene.path.empty() ? std::string("scene") : scene.path.string();
  std::vector<glm::dvec3> rest_markers;
  for (const SurfacePoint& p : points) rest_markers.push_back(evaluate(mesh, p));
  std::vector<int> head;
  for (const MotionSpec& motion : scene.motions)
    if (motion.name == "head")
      for (const auto& name : motion.markers)
        if (int m = scene.marker_index(name); m >= 0) head.push_back(m);

  // Normals as changes from the rest pose's, the deformer's own and the mesh's (welded), so that the two
  // ways of making a rest normal do not show as a residual.
  const WeldMap weld = weld_uv_seams(mesh);
  const std::vector<glm::dvec3> rest_normals = vertex_normals(mesh, weld);
  deformer.deform(rest_markers);
  const std::vector<glm::dvec3> deformer_rest_normals = deformer.normals();
  Mesh shape = mesh;
  std::vector<ExampleShape> shapes;
  for (size_t j = 0; j < examples.positions.size(); ++j) {
    if (examples.positions[j].size() != mesh.positions.size())
      return Error{fmt::format("{}: has {} vertices, the scene's mesh {}", examples.files[j].string(),
                               examples.positions[j].size(), mesh.positions.size())};
    shape.positions = examples.positions[j];
    ExampleShape example;
    example.name = examples.names[j];
    for (const SurfacePoint& p : points) example.markers.push_back(evaluate(shape, p));
    deformer.deform(example.markers);
    const std::vector<glm::dvec3> normals = vertex_normals(shape, weld);
    example.position_residual.resize(mesh.positions.size());
    example.normal_residual.resize(mesh.positions.size());
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
      example.position_residual[v] = shape.positions[v] - deformer.positions()[v];
      example.normal_residual[v] = (normals[v] - rest_normals[v]) - (deformer.normals()[v] - deformer_rest_normals[v]);
    }
    shapes.push_back(std::move(example));
  }
  ExampleShapeOptions options;
  options.ridge = scene.examples.ridge;
  options.gate = scene.examples.gate;
  options.inside_gate = scene.examples.inside_gate ? scene.examples.inside_gate : scene.examples.gate;
  // The scene's pieces (the mouth's interior, teeth, eyes: where no marker sits) are gated apart from
  // the skin.
  if (!scene.pieces.empty()) {
    options.inside.assign(mesh.positions.size(), 0);
    const auto groups = vertex_groups(mesh);
    for (const PieceSpec& piece : scene.pieces) {
      auto vertices = piece_vertices(piece, mesh.positions.size(), groups);
      if (!vertices) return Error{where + ": " + vertices.error().message};
      for (int v : *vertices) options.inside[v] = 1;
    }
  }
  // Tried as affine pieces (where the examples move a set rigidly, one map per example corrects it): the
  // vertices each motion moves rigidly, those of them in each of the mesh's connected pieces, then the
  // connected pieces.
  std::vector<MeshPiece> connected = mesh_pieces(mesh, weld);
  if (const PieceMotions* moved = piece_motions(deformer)) {
    std::vector<int> motion_of(mesh.positions.size(), -1);
    std::vector<std::vector<int>> rigid(moved->motions().size());
    for (const PieceVertex& row : moved->rows())
      if (row.rigid) {
        rigid[row.motion[0]].push_back(row.vertex);
        motion_of[row.vertex] = row.motion[0];
      }
    for (auto& set : rigid) options.pieces.push_back(std::move(set));
    for (const MeshPiece& piece : connected)
      for (int m = 0; m < static_cast<int>(rigid.size()); ++m) {
        std::vector<int> set;
        for (int v : piece.vertices)
          if (motion_of[v] == m) set.push_back(v);
        if (!set.empty()) options.pieces.push_back(std::move(set));
      }
  }
  for (MeshPiece& piece : connected) options.pieces.push_back(std::move(piece.vertices));
  options.rest_positions = mesh.positions;
  options.rest_normals = rest_normals;
  auto made = make_example_shapes(rest_markers, std::move(head), std::move(shapes), options);
  if (!made) {
    // Name the file of the example an error names.
    std::string message = made.error().message;
    for (size_t j = 0; j < examples.names.size(); ++j)
      if (message.find("'" + examples.names[j] + "'") != std::string::npos)
        return Error{fmt::format("{}: {} ({})", where, message, examples.files[j].string())};
    return Error{where + ": examples: " + message};
  }
  return made;
}

std::vector<ExampleFrame> example_weights(const ExampleShapes& examples,
                                          std::span<const std::vector<glm::dvec3>> frames) {
  std::vector<ExampleFrame> weights(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) examples.coefficients(frames[f], weights[f]);
  return weights;
}

std::string example_weights_csv(const ExampleShapes& examples, std::span<const ExampleFrame> weights, int first_frame) {
  std::string text = "frame,gate,explained";
  for (const auto& name : examples.names()) text += "," + name;
  text += "\n";
  for (size_t f = 0; f < weights.size(); ++f) {
    text += fmt::format("{},{:.6f},{:.6f}", first_frame + static_cast<int>(f), weights[f].gate, weights[f].explained);
    for (double w : weights[f].weights) text += fmt::format(",{:.6f}", w);
    text += "\n";
  }
  return text;
}

ExampleTakeSummary summarise_example_weights(std::span<const ExampleFrame> weights) {
  ExampleTakeSummary summary;
  summary.frames = static_cast<int>(weights.size());
  std::vector<double> explained;
  for (const ExampleFrame& w : weights) {
    summary.gate_open += w.gate > 0.0;
    summary.inside_gate_open += w.inside_gate > 0.0;
    explained.push_back(w.explained);
  }
  if (!explained.empty()) {
    std::sort(explained.begin(), explained.end());
    summary.explained_median = explained[explained.size() / 2];
    summary.explained_max = explained.back();
  }
  return summary;
}

std::string describe_example_take(const ExampleShapes& examples, const ExampleTakeSummary& summary) {
  const ExampleShapeReport& r = examples.report();
  std::string text = fmt::format(
      "examples: the gate opened on {} of {} frames{}; they explain a median {:.0f} % of the markers' motion, at "
      "most {:.0f} % (the gate opens from {:.0f} %)",
      summary.gate_open, summary.frames,
      r.inside_vertices > 0 ? fmt::format(" (the pieces' on {})", summary.inside_gate_open) : std::string(),
      100.0 * summary.explained_median, 100.0 * summary.explained_max, 100.0 * std::min(r.gate[0], 1.0));
  if (summary.frames > 0 && summary.gate_open == 0)
    text +=
        ": they explain too little of this take to correct it; examples closer to the performance (both sides of "
        "each expression, sculpts or scans of the performer) would";
  return text;
}

std::string with_example_weights(const std::string& report, const ExampleShapes& examples,
                                 std::span<const ExampleFrame> weights, const ExampleTakeSummary& summary,
                                 int first_frame) {
  using nlohmann::ordered_json;
  ordered_json document = ordered_json::parse(report);
  const ExampleShapeReport& r = examples.report();
  ordered_json left_out = ordered_json::array();
  for (const auto& e : r.examples)
    left_out.push_back({{"name", e.name},
                        {"marker_displacement_rms", e.displacement},
                        {"explained_by_the_others", e.explained},
                        {"gate", e.gate},
                        {"inside_gate", e.inside_gate},
                        {"deformer_alone_mean_error", e.alone},
                        {"left_out_mean_error", e.left_out},
                        {"deformer_alone_normal_error", e.normal_alone},
                        {"left_out_normal_error", e.normal_left_out}});
  ordered_json frames = ordered_json::array();
  for (size_t f = 0; f < weights.size(); ++f)
    frames.push_back({{"frame", first_frame + static_cast<int>(f)},
                      {"gate", weights[f].gate},
                      {"inside_gate", weights[f].inside_gate},
                      {"explained", weights[f].explained},
                      {"weights", weights[f].weights}});
  document["examples"] = {{"names", examples.names()},
                          {"ridge", r.ridge},
                          {"ridge_chosen_by_leave_one_out", r.ridge_chosen},
                          {"gate", r.gate},
                          {"gate_chosen_by_leave_one_out", r.gate_chosen},
                          {"inside_gate", r.inside_gate},
                          {"corrected_vertices", r.vertices},
                          {"inside_vertices", r.inside_vertices},
                          {"leave_one_out", left_out},
                          {"take",
                           {{"frames", summary.frames},
                            {"gate_open", summary.gate_open},
                            {"inside_gate_open", summary.inside_gate_open},
                            {"explained_median", summary.explained_median},
                            {"explained_max", summary.explained_max}}},
                          {"frames", frames}};
  return document.dump(2) + "\n";
}

}  // namespace facewarp
