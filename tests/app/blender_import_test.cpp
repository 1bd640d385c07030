// Blender reads what a bake writes: the default scene's take, played through the scene's deformer, baked
// into every format Blender imports (OBJ and binary PLY sequences, PC2 and MDD through the Mesh Cache
// modifier, glTF with shape keys) and read back in one Blender run (tests/blender/read_back.py); the
// positions Blender evaluates are the deformer's, frame by frame.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "app/scene_deformer.h"
#include "geometry/file_io.h"
#include "test_support.h"

// Skips the running test when a program the test drives is not installed; fails instead when
// FACEWARP_DATA_REQUIRED=1 (as in CI, where tools/setup.sh installs it).
#define FACEWARP_REQUIRE_PROGRAM(program)                                                             \
  do {                                                                                                \
    if (::facewarp::test::run_command("command -v " program " >/dev/null").exit_code != 0) {          \
      const char* required = std::getenv("FACEWARP_DATA_REQUIRED");                                   \
      if (required && std::string(required) == "1") FAIL() << program " is required but not on PATH"; \
      GTEST_SKIP() << program " not on PATH (tools/setup.sh installs it)";                            \
    }                                                                                                 \
  } while (false)

namespace facewarp {
namespace {

using test::largest_difference;

using nlohmann::json;
using Frames = std::vector<std::vector<glm::dvec3>>;

// The default scene, its take and its deformer, and what the deformer makes of the frames baked here.
struct DefaultTake {
  ScenePipeline pipeline;
  SceneAnimation animation;
  std::unique_ptr<MeshDeformer> deformer;
  BakeRange range;
  Frames deformed;  // per baked frame, scene units

  static std::unique_ptr<DefaultTake> load(const std::string& frames) {
    auto take = std::make_unique<DefaultTake>();
    auto pipeline = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
    EXPECT_TRUE(pipeline.ok()) << pipeline.error().message;
    if (!pipeline.ok()) return nullptr;
    take->pipeline = std::move(*pipeline);
    auto animation = load_scene_animation(take->pipeline.scene);
    EXPECT_TRUE(animation.ok()) << animation.error().message;
    if (!animation.ok()) return nullptr;
    take->animation = std::move(*animation);
    auto deformer = make_scene_deformer(take->pipeline);
    EXPECT_TRUE(deformer.ok()) << deformer.error().message;
    if (!deformer.ok()) return nullptr;
    take->deformer = std::move(*deformer);
    auto range = parse_frame_range(frames, take->animation);
    EXPECT_TRUE(range.ok());
    if (!range.ok()) return nullptr;
    take->range = *range;
    for (int f = take->range.first; f <= take->range.last; ++f) {
      take->deformer->deform(take->animation.take.frames[static_cast<size_t>(f)]);
      take->deformed.push_back(take->deformer->positions());
    }
    return take;
  }

  FrameDeform deform() {
    return [this](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
      deformer->deform(markers);
      return deformer->positions();
    };
  }
  int frame_number(int baked) const { return animation.take.first_frame + range.first + baked; }
  int count() const { return range.last - range.first + 1; }
  // The deformed frames as the files hold them.
  Frames written(const ExportFrame& frame) const {
    Frames out = deformed;
    for (auto& positions : out)
      for (auto& p : positions) p = frame.apply(p);
    return out;
  }
};

std::vector<glm::dvec3> points(const json& flat) {
  std::vector<glm::dvec3> out(flat.size() / 3);
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = {flat[3 * i].get<double>(), flat[3 * i + 1].get<double>(), flat[3 * i + 2].get<double>()};
  return out;
}

double bounding_diagonal(const std::vector<glm::dvec3>& positions) {
  glm::dvec3 low(INFINITY), high(-INFINITY);
  for (const auto& p : positions) {
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  return glm::distance(low, high);
}

void expect_identity(const json& matrix, const std::string& what) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(matrix[r][c].get<double>(), r == c ? 1.0 : 0.0) << what;
}

std::string frame_file(const std::filesystem::path& folder, int number, const char* extension) {
  return (folder / fmt::format("frame_{:04d}.{}", number, extension)).string();
}

TEST(BlenderImport, ReadsEveryBakedFormat) {
  FACEWARP_REQUIRE_PROGRAM("blender");
  auto take = DefaultTake::load("40:45");
  ASSERT_TRUE(take);
  const Scene& scene = take->pipeline.scene;
  const Mesh& mesh = take->pipeline.mesh;
  const int count = take->count();
  auto dir = test::temporary_dir();

  // OBJ, PLY and the point caches in the scene's own convention; the glTF in glTF's (Y up, metres).
  BakeOptions options;
  options.range = take->range;
  options.frame.axes = scene.axes;
  options.frame.units = scene.units;
  for (auto [format, name] : {std::pair{BakeFormat::obj, "obj"}, std::pair{BakeFormat::pc2, "pc2"},
                              std::pair{BakeFormat::mdd, "mdd"}, std::pair{BakeFormat::ply, "ply"}}) {
    options.format = format;
    options.binary = format == BakeFormat::ply;
    auto baked = bake(mesh, take->animation, take->deform(), dir / name, options);
    ASSERT_TRUE(baked.ok()) << name << ": " << baked.error().message;
    ASSERT_EQ(baked->frames, count);
  }
  BakeOptions gltf_options;
  gltf_options.format = BakeFormat::glb;
  gltf_options.range = take->range;
  auto gltf_frame = export_frame(scene, "y", "m");
  ASSERT_TRUE(gltf_frame.ok()) << gltf_frame.error().message;
  gltf_options.frame = *gltf_frame;
  gltf_options.gltf.tolerance = 1e-4;  // metres
  auto gltf_baked = bake(mesh, take->animation, take->deform(), dir / "glb", gltf_options);
  ASSERT_TRUE(gltf_baked.ok()) << gltf_baked.error().message;

  // The PC2 header's start frame is the take's first baked frame number; MDD counts frames from 0. Both
  // are played with the modifier's frame_start at that number, so that scene frame N shows take frame N.
  auto pc2 = read_file(dir / "pc2/take.pc2");
  ASSERT_TRUE(pc2.ok());
  float pc2_start = 0.0f;
  std::memcpy(&pc2_start, pc2->data() + 20, 4);
  EXPECT_EQ(pc2_start, static_cast<float>(take->frame_number(0)));

  json jobs = {{"fps", take->animation.take.rate}, {"jobs", json::array()}};
  json obj_files = json::array(), scene_frames = json::array();
  for (int f = 0; f < count; ++f) {
    obj_files.push_back(frame_file(dir / "obj", take->frame_number(f), "obj"));
    scene_frames.push_back(take->frame_number(f));
  }
  const std::string rest_obj = obj_files[0];
  jobs["jobs"].push_back({{"kind", "obj"}, {"files", obj_files}});
  jobs["jobs"].push_back({{"kind", "ply"},
                          {"files",
                           {frame_file(dir / "ply", take->frame_number(0), "ply"),
                            frame_file(dir / "ply", take->frame_number(count - 1), "ply")}}});
  for (const char* kind : {"pc2", "mdd"})
    jobs["jobs"].push_back({{"kind", kind},
                            {"rest", rest_obj},
                            {"cache", (dir / kind / (std::string("take.") + kind)).string()},
                            {"frame_start", take->frame_number(0)},
                            {"frames", scene_frames}});
  jobs["jobs"].push_back({{"kind", "gltf"}, {"file", (dir / "glb/take.glb").string()}});
  ASSERT_TRUE(write_file_atomically(dir / "jobs.json", jobs.dump()).ok());

  auto script = test::source_dir() / "tests/blender/read_back.py";
  auto run = test::run_command("blender -b --factory-startup --python-exit-code 1 --python " + test::quoted(script) +
                               " -- " + test::quoted(dir / "jobs.json") + " " + test::quoted(dir / "blender.json"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  auto text = read_file(dir / "blender.json");
  ASSERT_TRUE(text.ok()) << run.output;
  const json read = json::parse(*text);
  ASSERT_EQ(read["jobs"].size(), jobs["jobs"].size());
  EXPECT_EQ(read["fps"].get<double>(), take->animation.take.rate);

  // OBJ, PLY, PC2 and MDD hold float positions: within float precision of the head's size.
  const Frames expected = take->written(options.frame);
  const double diagonal = bounding_diagonal(expected[0]);
  const double float_tolerance = 1e-5 * diagonal;
  const auto faces = face_corners(mesh);
  auto check_frames = [&](const json& job, const std::vector<int>& baked_frames) {
    SCOPED_TRACE(job["kind"].get<std::string>());
    ASSERT_EQ(job["frames"].size(), baked_frames.size());
    for (const auto& matrix : job["matrices"]) expect_identity(matrix, "an axis conversion on import");
    double worst = 0.0;
    for (size_t i = 0; i < baked_frames.size(); ++i) {
      int f = baked_frames[i];
      double difference = largest_difference(points(job["frames"][i]), expected[static_cast<size_t>(f)]);
      EXPECT_LE(difference, float_tolerance)
          << "frame " << take->frame_number(f) << " (vertex count or order not kept, or the values differ)";
      worst = std::max(worst, difference);
    }
    std::printf("Blender %s: largest difference %.3g %s (tolerance %.3g)\n", job["kind"].get<std::string>().c_str(),
                worst, scene.units.c_str(), float_tolerance);
  };
  std::vector<int> all(static_cast<size_t>(count));
  for (int f = 0; f < count; ++f) all[static_cast<size_t>(f)] = f;
  check_frames(read["jobs"][0], all);
  check_frames(read["jobs"][1], {0, count - 1});
  // The polygons, as the input mesh has them, corner for corner.
  for (int j : {0, 1}) {
    const json& job = read["jobs"][j];
    SCOPED_TRACE(job["kind"].get<std::string>());
    ASSERT_EQ(job["face_sizes"].size(), faces.size());
    size_t corner = 0;
    size_t mismatched = 0;
    for (size_t p = 0; p < faces.size(); ++p) {
      if (job["face_sizes"][p].get<size_t>() != faces[p].size()) {
        ++mismatched;
        corner += job["face_sizes"][p].get<size_t>();
        continue;
      }
      for (int c : faces[p])
        if (job["face_vertices"][corner++].get<int>() !=
            mesh.triangles[static_cast<size_t>(c) / 3][static_cast<size_t>(c) % 3])
          ++mismatched;
    }
    EXPECT_EQ(mismatched, 0u) << "polygons that Blender reads otherwise than the mesh has them";
  }
  for (int j : {2, 3}) {
    const json& job = read["jobs"][j];
    SCOPED_TRACE(job["kind"].get<std::string>());
    // The modifier's own axis settings convert nothing.
    EXPECT_EQ(job["modifier"]["forward_axis"], "POS_Y");
    EXPECT_EQ(job["modifier"]["up_axis"], "POS_Z");
    EXPECT_TRUE(job["modifier"]["flip_axis"].empty());
    EXPECT_EQ(job["modifier"]["deform_mode"], "OVERWRITE");
    check_frames(job, all);
  }

  // glTF: the rest mesh split at UV seams, each file vertex matched to the mesh vertex at its rest
  // position; the take within the basis' stated error (plus float precision) at every animation key.
  const json& gltf = read["jobs"][4];
  auto manifest = read_file(dir / "glb/bake.json");
  ASSERT_TRUE(manifest.ok());
  const json gltf_manifest = json::parse(*manifest)["gltf"];
  const double max_error = gltf_manifest["max_error"].get<double>();
  EXPECT_EQ(max_error, gltf_baked->gltf->max_error);
  EXPECT_EQ(gltf["shape_keys"].get<int>(), gltf_manifest["targets"].get<int>());
  EXPECT_GT(gltf["shape_keys"].get<int>(), 0);
  ASSERT_EQ(gltf["key_frames"].size(), static_cast<size_t>(count));
  for (int f = 0; f < count; ++f)  // one key per take frame at the scene's rate
    EXPECT_NEAR(gltf["key_frames"][f].get<double>() - gltf["key_frames"][0].get<double>(), f, 1e-3);
  const Frames gltf_expected = take->written(gltf_options.frame);
  std::vector<glm::dvec3> rest(mesh.positions.size());
  for (size_t v = 0; v < rest.size(); ++v) rest[v] = gltf_options.frame.apply(mesh.positions[v]);
  const double gltf_diagonal = bounding_diagonal(rest);
  const double gltf_float = 1e-5 * gltf_diagonal;
  const auto file_rest = points(gltf["rest"]);
  EXPECT_EQ(static_cast<int>(file_rest.size()), gltf_manifest["file_vertices"].get<int>());
  std::vector<std::vector<glm::dvec3>> file_frames;
  for (const auto& frame : gltf["frames"]) file_frames.push_back(points(frame));
  ASSERT_EQ(file_frames.size(), static_cast<size_t>(count));
  std::vector<bool> covered(rest.size(), false);
  double worst = 0.0;
  size_t unmatched = 0;
  for (size_t i = 0; i < file_rest.size(); ++i) {
    // Among the mesh vertices at this rest position (coincident ones too), the one it follows best; of
    // those that follow it equally (a socket's rim on the lips), one not yet covered.
    double best = INFINITY;
    size_t best_vertex = 0;
    std::vector<std::pair<size_t, double>> candidates;
    for (size_t v = 0; v < rest.size(); ++v) {
      if (glm::distance(rest[v], file_rest[i]) > gltf_float) continue;
      double error = 0.0;
      for (int f = 0; f < count; ++f)
        error = std::max(
            error, glm::distance(file_frames[static_cast<size_t>(f)][i], gltf_expected[static_cast<size_t>(f)][v]));
      candidates.emplace_back(v, error);
      if (error < best) {
        best = error;
        best_vertex = v;
      }
    }
    for (const auto& [v, error] : candidates)
      if (error <= best + gltf_float && !covered[v]) {
        best_vertex = v;
        break;
      }
    if (std::isinf(best)) {
      ++unmatched;
      continue;
    }
    covered[best_vertex] = true;
    worst = std::max(worst, best);
  }
  EXPECT_EQ(unmatched, 0u) << "glTF vertices at no mesh vertex's rest position";
  EXPECT_EQ(std::count(covered.begin(), covered.end(), false), 0) << "mesh vertices the glTF leaves out";
  EXPECT_LE(worst, max_error + gltf_float) << "stated max_error " << max_error << " m";
  std::printf("Blender %s: glTF %d targets, stated max_error %.3g m, measured %.3g m (diagonal %.3g m)\n",
              read["blender"].get<std::string>().c_str(), gltf["shape_keys"].get<int>(), max_error, worst,
              gltf_diagonal);
}

}  // namespace
}  // namespace facewarp
