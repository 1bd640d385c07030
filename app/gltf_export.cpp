#include "app/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <sstream>

#include <fmt/format.h>
#include <tiny_gltf.h>
#include <Eigen/Dense>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "geometry/file_io.h"
#include "geometry/rigid_transform.h"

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

// The largest vertex distance of a 3-per-vertex vector, and its sum of squares.
std::pair<double, double> vertex_norms(const Eigen::VectorXd& r) {
  double worst = 0.0, sum = 0.0;
  for (Eigen::Index i = 0; i + 2 < r.size(); i += 3) {
    double squared = r.segment<3>(i).squaredNorm();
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
  const Eigen::Index size = static_cast<Eigen::Index>(3 * n);
  Eigen::VectorXd rest(size);
  for (size_t v = 0; v < n; ++v)
    for (int k = 0; k < 3; ++k) rest(static_cast<Eigen::Index>(3 * v) + k) = mesh.positions[v][k];

  // The named targets, weighted per frame in [0, 1] as rigs (and Blender's shape keys) take them; what a
  // weight outside it would add is left to the basis.
  std::vector<Eigen::VectorXd> named;
  std::vector<std::vector<double>> named_weights;
  for (const NamedTarget& target : options.named_targets) {
    named_weights.emplace_back();
    for (double w : target.weights) named_weights.back().push_back(std::clamp(w, 0.0, 1.0));
    if (target.displacement.size() != n || target.weights.size() != static_cast<size_t>(frames))
      return Error{
          fmt::format("{}: morph target '{}' has {} displacements and {} weights for {} vertices and {} frames",
                      path.string(), target.name, target.displacement.size(), target.weights.size(), n, frames)};
    Eigen::VectorXd d(size);
    for (size_t v = 0; v < n; ++v)
      for (int k = 0; k < 3; ++k) d(static_cast<Eigen::Index>(3 * v) + k) = target.displacement[v][k];
    named.push_back(std::move(d));
  }

  // The head's rigid motion per frame (Kabsch over every vertex), played by the node; the rest is the
  // frame's displacement in the head's frame, which the morph targets hold: the named ones with their
  // weights, and the basis what they leave.
  std::vector<RigidTransform> rigid(static_cast<size_t>(frames));
  auto displacement = [&](int f, bool first_pass) -> Expected<Eigen::VectorXd> {
    auto p = positions(f);
    if (p.size() != n)
      return Error{fmt::format("{}: frame {} has {} positions, the mesh {} vertices", path.string(), f, p.size(), n)};
    RigidTransform& motion = rigid[static_cast<size_t>(f)];
    if (first_pass) motion = best_rigid_transform(mesh.positions, p);
    const glm::dmat3 back = glm::transpose(motion.rotation);
    Eigen::VectorXd d(size);
    for (size_t v = 0; v < n; ++v) {
      glm::dvec3 local = back * (p[v] - motion.translation);
      for (int k = 0; k < 3; ++k) d(static_cast<Eigen::Index>(3 * v) + k) = local[k];
    }
    d -= rest;
    for (size_t t = 0; t < named.size(); ++t) d -= named_weights[t][static_cast<size_t>(f)] * named[t];
    return d;
  };

  // The basis (randomised SVD, Halko, Martinsson and Tropp 2011): pass 1 sketches the displacements'
  // range with random combinations of the frames, pass 2 projects every frame onto it and the SVD of
  // those projections orders the directions by how much of the take they hold.
  const int cap = std::max(0, std::min(options.max_targets, frames));
  const Eigen::Index sketch = std::min<Eigen::Index>(frames, cap + 10);
  std::mt19937 random(20260417);
  std::normal_distribution<double> gaussian;
  Eigen::MatrixXd range = Eigen::MatrixXd::Zero(size, sketch);
  for (int f = 0; f < frames; ++f) {
    auto d = displacement(f, true);
    if (!d) return d.error();
    Eigen::RowVectorXd omega(sketch);
    for (Eigen::Index k = 0; k < sketch; ++k) omega(k) = gaussian(random);
    range.noalias() += *d * omega;
  }
  Eigen::MatrixXd q =
      Eigen::HouseholderQR<Eigen::MatrixXd>(range).householderQ() * Eigen::MatrixXd::Identity(size, sketch);
  range.resize(0, 0);
  Eigen::MatrixXd projected(frames, sketch);
  for (int f = 0; f < frames; ++f) {
    auto d = displacement(f, false);
    if (!d) return d.error();
    projected.row(f).noalias() = (q.transpose() * *d).transpose();
  }
  Eigen::BDCSVD<Eigen::MatrixXd> svd(projected, Eigen::ComputeThinU | Eigen::ComputeThinV);
  Eigen::MatrixXd basis = q * svd.matrixV();  // orthonormal columns, the most important first
  q.resize(0, 0);
  Eigen::MatrixXd coefficients = svd.matrixU() * svd.singularValues().asDiagonal();  // frames × sketch

  // Pass 3: the error of every prefix of the basis on every frame; the fewest targets within the tolerance.
  std::vector<double> worst(static_cast<size_t>(cap) + 1, 0.0), squared(static_cast<size_t>(cap) + 1, 0.0);
  std::vector<int> worst_frame(static_cast<size_t>(cap) + 1, 0);
  for (int f = 0; f < frames; ++f) {
    auto d = displacement(f, false);
    if (!d) return d.error();
    Eigen::VectorXd r = *d;
    for (int k = 0; k <= cap; ++k) {
      if (k > 0) r.noalias() -= coefficients(f, k - 1) * basis.col(k - 1);
      auto [largest, sum] = vertex_norms(r);
      squared[static_cast<size_t>(k)] += sum;
      if (largest > worst[static_cast<size_t>(k)]) {
        worst[static_cast<size_t>(k)] = largest;
        worst_frame[static_cast<size_t>(k)] = f;
      }
    }
  }
  // Each direction written with weights in [0, 1], as rigs and DCC sliders expect them (Blender 3.4's
  // importer clamps weights below the first key's): once when its coefficients keep one sign (turned
  // round when negative), twice (each way) when they change sign. The cap counts written targets.
  struct Written {
    size_t direction;
    double sign;
  };
  std::vector<double> scale(static_cast<size_t>(cap), 1.0);
  std::vector<std::vector<Written>> ways(static_cast<size_t>(cap));
  for (int k = 0; k < cap; ++k) {
    const auto column = coefficients.col(k);
    const double largest = column.cwiseAbs().maxCoeff(), low = column.minCoeff(), high = column.maxCoeff();
    if (largest > 0.0) scale[static_cast<size_t>(k)] = largest;
    if (low >= 0.0 || high > 0.0) ways[static_cast<size_t>(k)].push_back({static_cast<size_t>(k), 1.0});
    if (low < 0.0) ways[static_cast<size_t>(k)].push_back({static_cast<size_t>(k), -1.0});
  }
  int chosen = cap;
  for (int k = 0; k <= cap; ++k)
    if (worst[static_cast<size_t>(k)] <= options.tolerance) {
      chosen = k;
      break;
    }
  auto written_count = [&](int directions) {
    size_t count = 0;
    for (int k = 0; k < directions; ++k) count += ways[static_cast<size_t>(k)].size();
    return count;
  };
  while (chosen > 0 && written_count(chosen) > static_cast<size_t>(cap)) --chosen;
  std::vector<Written> written;
  for (int k = 0; k < chosen; ++k)
    written.insert(written.end(), ways[static_cast<size_t>(k)].begin(), ways[static_cast<size_t>(k)].end());
  const size_t targets = written.size();
  GltfReport report;
  report.frames = frames;
  report.targets = static_cast<int>(named.size() + targets);
  report.max_error = worst[static_cast<size_t>(chosen)];
  report.worst_frame = worst_frame[static_cast<size_t>(chosen)];
  report.rms_error =
      std::sqrt(squared[static_cast<size_t>(chosen)] / (static_cast<double>(frames) * static_cast<double>(n)));
  double turned = 0.0, moved = 0.0;
  for (const auto& motion : rigid) {
    moved = std::max(moved, glm::length(motion.translation));
    turned = std::max(turned, glm::length(glm::dvec3(motion.rotation[1][2] - motion.rotation[2][1],
                                                     motion.rotation[2][0] - motion.rotation[0][2],
                                                     motion.rotation[0][1] - motion.rotation[1][0])));
  }
  report.head_motion = turned > 1e-9 || moved > 1e-9 * mesh.bounding_diagonal();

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
  for (size_t t = 0; t < named.size(); ++t) {
    per_vertex(
        [&](size_t i, std::vector<float>& out) {
          for (int c = 0; c < 3; ++c)
            out.push_back(
                static_cast<float>(named[t](static_cast<Eigen::Index>(3 * static_cast<size_t>(source[i])) + c)));
        },
        3);
    primitive.targets.push_back({{"POSITION", add_floats(model, values, 3, TINYGLTF_TYPE_VEC3, true, array_buffer)}});
    names.emplace_back(options.named_targets[t].name);
  }
  for (size_t k = 0; k < targets; ++k) {
    const auto direction = static_cast<Eigen::Index>(written[k].direction);
    const double length = written[k].sign * scale[written[k].direction];
    per_vertex(
        [&](size_t i, std::vector<float>& out) {
          for (int c = 0; c < 3; ++c)
            out.push_back(static_cast<float>(
                basis(static_cast<Eigen::Index>(3 * static_cast<size_t>(source[i])) + c, direction) * length));
        },
        3);
    primitive.targets.push_back({{"POSITION", add_floats(model, values, 3, TINYGLTF_TYPE_VEC3, true, array_buffer)}});
    names.emplace_back(fmt::format("take_shape_{:02d}", k));
  }
  tinygltf::Mesh gltf_mesh;
  gltf_mesh.name = path.stem().string();
  gltf_mesh.primitives.push_back(primitive);
  const size_t all_targets = named.size() + targets;
  if (all_targets > 0) {
    gltf_mesh.weights.assign(all_targets, 0.0);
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

  // One animation: the weights, and the head's rigid motion on the node when the take has any.
  std::vector<float> times(static_cast<size_t>(frames));
  for (int f = 0; f < frames; ++f) times[static_cast<size_t>(f)] = static_cast<float>(f / rate);
  tinygltf::Animation animation;
  animation.name = "take";
  // The take's rate and the frame number of its first key, for importers that lay keys on frames.
  tinygltf::Value::Object timing;
  timing["frame_rate"] = tinygltf::Value(rate);
  timing["first_frame"] = tinygltf::Value(options.first_frame);
  animation.extras = tinygltf::Value(timing);
  int time_accessor = -1;
  auto add_channel = [&](const std::vector<float>& keys, int type, const char* what) {
    if (time_accessor < 0) time_accessor = add_floats(model, times, 1, TINYGLTF_TYPE_SCALAR, true, 0);
    tinygltf::AnimationSampler sampler;
    sampler.input = time_accessor;
    sampler.output = add_floats(model, keys,
                                type == TINYGLTF_TYPE_SCALAR ? 1
                                : type == TINYGLTF_TYPE_VEC3 ? 3
                                                             : 4,
                                type, false, 0);
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(animation.samplers.size()) - 1;
    channel.target_node = 0;
    channel.target_path = what;
    animation.channels.push_back(channel);
  };
  if (all_targets > 0) {
    std::vector<float> weights;
    weights.reserve(static_cast<size_t>(frames) * all_targets);
    for (int f = 0; f < frames; ++f) {
      for (const auto& named_weight : named_weights)
        weights.push_back(static_cast<float>(named_weight[static_cast<size_t>(f)]));
      for (const Written& w : written)
        weights.push_back(static_cast<float>(
            std::max(0.0, w.sign * coefficients(f, static_cast<Eigen::Index>(w.direction)) / scale[w.direction])));
    }
    add_channel(weights, TINYGLTF_TYPE_SCALAR, "weights");
  }
  if (report.head_motion) {
    std::vector<float> translations, rotations;
    glm::dquat previous(1.0, 0.0, 0.0, 0.0);
    for (const auto& motion : rigid) {
      for (int k = 0; k < 3; ++k) translations.push_back(static_cast<float>(motion.translation[k]));
      glm::dquat turn = glm::normalize(glm::quat_cast(motion.rotation));
      if (glm::dot(turn, previous) < 0.0) turn = -turn;  // the short way between keys
      previous = turn;
      for (double c : {turn.x, turn.y, turn.z, turn.w}) rotations.push_back(static_cast<float>(c));
    }
    add_channel(translations, TINYGLTF_TYPE_VEC3, "translation");
    add_channel(rotations, TINYGLTF_TYPE_VEC4, "rotation");
  }
  if (!animation.channels.empty()) model.animations.push_back(animation);

  std::ostringstream stream;
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToStream(&model, stream, false, true))
    return Error{path.string() + ": the glTF file could not be assembled"};
  if (auto saved = write_file_atomically(path, stream.str()); !saved) return saved.error();
  return report;
}

}  // namespace facewarp
