#include "app/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <tiny_gltf.h>
#include <glm/geometric.hpp>

#include "geometry/file_io.h"

namespace facewarp {
namespace {

constexpr int array_buffer = 34962, element_array_buffer = 34963;

// Appends `values` to the buffer as one buffer view and returns the view's index.
int add_view(tinygltf::Model& model, const void* data, size_t bytes, int target) {
  auto& buffer = model.buffers[0].data;
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.size();
  view.byteLength = bytes;
  if (target) view.target = target;
  const auto* begin = static_cast<const unsigned char*>(data);
  buffer.insert(buffer.end(), begin, begin + bytes);
  while (buffer.size() % 4) buffer.push_back(0);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

// A float accessor of `components` per element over `values` (min and max stated when `bounds`).
int add_floats(tinygltf::Model& model, const std::vector<float>& values, int components, int type, bool bounds,
               int target) {
  tinygltf::Accessor accessor;
  accessor.bufferView = add_view(model, values.data(), values.size() * sizeof(float), target);
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.type = type;
  accessor.count = values.size() / static_cast<size_t>(components);
  if (bounds && accessor.count > 0) {
    accessor.minValues.assign(static_cast<size_t>(components), std::numeric_limits<double>::infinity());
    accessor.maxValues.assign(static_cast<size_t>(components), -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < values.size(); ++i) {
      size_t k = i % static_cast<size_t>(components);
      accessor.minValues[k] = std::min(accessor.minValues[k], static_cast<double>(values[i]));
      accessor.maxValues[k] = std::max(accessor.maxValues[k], static_cast<double>(values[i]));
    }
  }
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size()) - 1;
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) sum += a[i] * b[i];
  return sum;
}

std::vector<double> displacement(const Mesh& mesh, const std::vector<glm::dvec3>& positions) {
  std::vector<double> d(3 * mesh.positions.size());
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    for (int k = 0; k < 3; ++k) d[3 * v + static_cast<size_t>(k)] = positions[v][k] - mesh.positions[v][k];
  return d;
}

// The largest vertex distance of a 3-per-vertex vector, and its sum of squares.
std::pair<double, double> vertex_norms(const std::vector<double>& r) {
  double worst = 0.0, sum = 0.0;
  for (size_t i = 0; i + 2 < r.size(); i += 3) {
    double squared = r[i] * r[i] + r[i + 1] * r[i + 1] + r[i + 2] * r[i + 2];
    worst = std::max(worst, squared);
    sum += squared;
  }
  return {std::sqrt(worst), sum};
}

}  // namespace

Expected<GltfReport> write_glb(const std::filesystem::path& path, const Mesh& mesh, int frames, double rate,
                               const FramePositions& positions, const GltfOptions& options) {
  if (frames < 1) return Error{path.string() + ": a glTF take needs at least one frame"};
  if (!(rate > 0.0)) return Error{fmt::format("{}: the frame rate {} is not positive", path.string(), rate)};
  if (mesh.triangles.empty()) return Error{path.string() + ": the mesh has no triangles"};
  const size_t n = mesh.positions.size();
  auto frame_displacement = [&](int f) -> Expected<std::vector<double>> {
    auto p = positions(f);
    if (p.size() != n)
      return Error{fmt::format("{}: frame {} has {} positions, the mesh {} vertices", path.string(), f, p.size(), n)};
    return displacement(mesh, p);
  };

  // The basis: orthonormal directions added while a frame's remainder exceeds the tolerance.
  std::vector<std::vector<double>> basis;
  for (int f = 0; f < frames; ++f) {
    auto d = frame_displacement(f);
    if (!d) return d.error();
    std::vector<double>& r = *d;
    for (int pass = 0; pass < 2; ++pass)  // twice: Gram-Schmidt keeps its orthogonality in floating point
      for (const auto& b : basis) {
        double c = dot(b, r);
        for (size_t i = 0; i < r.size(); ++i) r[i] -= c * b[i];
      }
    if (vertex_norms(r).first <= options.tolerance || static_cast<int>(basis.size()) >= options.max_targets) continue;
    double length = std::sqrt(dot(r, r));
    for (double& x : r) x /= length;
    basis.push_back(std::move(r));
  }
  const size_t targets = basis.size();

  // Every frame projected onto the finished basis: its weights and the error that is written.
  GltfReport report;
  report.frames = frames;
  report.targets = static_cast<int>(targets);
  std::vector<double> coefficients(static_cast<size_t>(frames) * targets);
  double squared_sum = 0.0;
  for (int f = 0; f < frames; ++f) {
    auto d = frame_displacement(f);
    if (!d) return d.error();
    std::vector<double> r = *d;
    for (size_t k = 0; k < targets; ++k) {
      double c = dot(basis[k], *d);
      coefficients[static_cast<size_t>(f) * targets + k] = c;
      for (size_t i = 0; i < r.size(); ++i) r[i] -= c * basis[k][i];
    }
    auto [worst, sum] = vertex_norms(r);
    squared_sum += sum;
    if (worst > report.max_error) {
      report.max_error = worst;
      report.worst_frame = f;
    }
  }
  report.rms_error = std::sqrt(squared_sum / (static_cast<double>(frames) * static_cast<double>(n)));
  std::vector<double> scale(targets, 1.0);
  for (size_t k = 0; k < targets; ++k) {
    double largest = 0.0;
    for (int f = 0; f < frames; ++f)
      largest = std::max(largest, std::abs(coefficients[static_cast<size_t>(f) * targets + k]));
    if (largest > 0.0) scale[k] = largest;
  }

  // glTF vertices: one per (mesh vertex, UV) pair that a triangle corner uses.
  std::vector<int> source;  // mesh vertex of each glTF vertex
  std::vector<glm::dvec2> uvs;
  std::vector<uint32_t> indices;
  std::map<std::tuple<int, double, double>, uint32_t> index_of;
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      int v = mesh.triangles[t][static_cast<size_t>(c)];
      glm::dvec2 uv = mesh.has_uvs() ? mesh.corner_uvs[3 * t + static_cast<size_t>(c)] : glm::dvec2(0.0);
      auto [found, inserted] = index_of.try_emplace({v, uv.x, uv.y}, static_cast<uint32_t>(source.size()));
      if (inserted) {
        source.push_back(v);
        uvs.push_back(uv);
      }
      indices.push_back(found->second);
    }
  report.vertices = static_cast<int>(source.size());
  const auto normals = vertex_normals(mesh);

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facewarp";
  model.buffers.emplace_back();
  std::vector<float> values;
  auto per_vertex = [&](auto&& value_of, int components) {
    values.clear();
    values.reserve(source.size() * static_cast<size_t>(components));
    for (size_t i = 0; i < source.size(); ++i) value_of(i, values);
  };
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  per_vertex(
      [&](size_t i, std::vector<float>& out) {
        for (int k = 0; k < 3; ++k) out.push_back(static_cast<float>(mesh.positions[source[i]][k]));
      },
      3);
  primitive.attributes["POSITION"] = add_floats(model, values, 3, TINYGLTF_TYPE_VEC3, true, array_buffer);
  per_vertex(
      [&](size_t i, std::vector<float>& out) {
        glm::dvec3 normal = normals[source[i]];
        if (glm::dot(normal, normal) < 1e-24) normal = {0.0, 0.0, 1.0};  // unused by any area; glTF wants unit
        normal = glm::normalize(normal);
        for (int k = 0; k < 3; ++k) out.push_back(static_cast<float>(normal[k]));
      },
      3);
  primitive.attributes["NORMAL"] = add_floats(model, values, 3, TINYGLTF_TYPE_VEC3, false, array_buffer);
  if (mesh.has_uvs()) {
    // glTF's texture origin is the top-left corner: v flips.
    per_vertex(
        [&](size_t i, std::vector<float>& out) {
          out.push_back(static_cast<float>(uvs[i].x));
          out.push_back(static_cast<float>(1.0 - uvs[i].y));
        },
        2);
    primitive.attributes["TEXCOORD_0"] = add_floats(model, values, 2, TINYGLTF_TYPE_VEC2, false, array_buffer);
  }
  {
    tinygltf::Accessor accessor;
    accessor.bufferView = add_view(model, indices.data(), indices.size() * sizeof(uint32_t), element_array_buffer);
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    accessor.type = TINYGLTF_TYPE_SCALAR;
    accessor.count = indices.size();
    model.accessors.push_back(accessor);
    primitive.indices = static_cast<int>(model.accessors.size()) - 1;
  }
  std::vector<tinygltf::Value> names;
  for (size_t k = 0; k < targets; ++k) {
    per_vertex(
        [&](size_t i, std::vector<float>& out) {
          for (int c = 0; c < 3; ++c)
            out.push_back(
                static_cast<float>(basis[k][3 * static_cast<size_t>(source[i]) + static_cast<size_t>(c)] * scale[k]));
        },
        3);
    primitive.targets.push_back({{"POSITION", add_floats(model, values, 3, TINYGLTF_TYPE_VEC3, true, array_buffer)}});
    names.emplace_back(fmt::format("take_shape_{:02d}", k));
  }
  tinygltf::Mesh gltf_mesh;
  gltf_mesh.name = path.stem().string();
  gltf_mesh.primitives.push_back(primitive);
  if (targets > 0) {
    gltf_mesh.weights.assign(targets, 0.0);
    tinygltf::Value::Object extras;
    extras["targetNames"] = tinygltf::Value(names);
    gltf_mesh.extras = tinygltf::Value(extras);
  }
  model.meshes.push_back(gltf_mesh);
  tinygltf::Node node;
  node.name = gltf_mesh.name;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  if (targets > 0) {
    std::vector<float> times(static_cast<size_t>(frames)), weights(coefficients.size());
    for (int f = 0; f < frames; ++f) times[static_cast<size_t>(f)] = static_cast<float>(f / rate);
    for (size_t i = 0; i < coefficients.size(); ++i)
      weights[i] = static_cast<float>(coefficients[i] / scale[i % targets]);
    tinygltf::AnimationSampler sampler;
    sampler.input = add_floats(model, times, 1, TINYGLTF_TYPE_SCALAR, true, 0);
    sampler.output = add_floats(model, weights, 1, TINYGLTF_TYPE_SCALAR, false, 0);
    sampler.interpolation = "LINEAR";
    tinygltf::Animation animation;
    animation.name = "take";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = 0;
    channel.target_path = "weights";
    animation.channels.push_back(channel);
    model.animations.push_back(animation);
  }

  std::ostringstream stream;
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToStream(&model, stream, false, true))
    return Error{path.string() + ": the glTF file could not be assembled"};
  if (auto saved = write_file_atomically(path, stream.str()); !saved) return saved.error();
  return report;
}

}  // namespace facewarp
