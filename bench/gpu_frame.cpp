// Per-frame cost of the GPU deformer against the CPU one, same run, same renderer: procedural heads
// of about 12k, 100k and 1M vertices bound to the default scene's control surface, played through
// the default take. "GPU" = S' built on the CPU, its micro-patches uploaded, vertices placed by the
// vertex shader, drawn; "CPU" = the CPU deformer, every position and normal uploaded, drawn.
//   facewarp_gpu_bench [--sizes 12000,100000,1000000] [--size WxH] [--frames N] [--json FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "bench/bench_support.h"
#include "geometry/bids_deformer.h"
#include "geometry/bvh.h"
#include "geometry/file_io.h"
#include "geometry/procedural_head.h"
#include "gpu/gl_context.h"
#include "gpu/gpu_deformer.h"
#include "gpu/renderer.h"

using namespace facewarp;
using facewarp::bench::median;

namespace {

int fail(const std::string& message) {
  fmt::print(stderr, "facewarp_gpu_bench: {}\n", message);
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{12000, 100000, 1000000};
  int width = 640, height = 640, frames = 60;
  std::string json_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string option = argv[i], value = argv[i + 1];
    if (option == "--sizes") {
      sizes.clear();
      for (size_t begin = 0; begin < value.size();) {
        size_t end = value.find(',', begin);
        if (end == std::string::npos) end = value.size();
        sizes.push_back(std::stoi(value.substr(begin, end - begin)));
        begin = end + 1;
      }
    } else if (option == "--size") {
      if (std::sscanf(value.c_str(), "%dx%d", &width, &height) != 2) return fail("--size takes WxH");
    } else if (option == "--frames") {
      frames = std::stoi(value);
    } else if (option == "--json") {
      json_path = value;
    } else {
      return fail("unknown option " + option);
    }
  }
  auto context = GlContext::headless();
  if (!context) return fail(context.error().message);
  auto pipeline = run_pipeline(std::string(FACEWARP_SOURCE_DIR) + "/scenes/default.json", Stage::surface);
  if (!pipeline) return fail(pipeline.error().message);
  auto animation = load_scene_animation(pipeline->scene);
  if (!animation) return fail(animation.error().message);
  const auto& take = animation->take.frames;

  fmt::print("OpenGL: {}\n{}x{}, {} frames of the default take, medians per frame\n", (*context)->description(), width,
             height, frames);
  fmt::print("{:>9} {:>9} {:>12} {:>12} {:>8} {:>14} {:>14}\n", "vertices", "patches", "GPU ms", "CPU ms", "CPU/GPU",
             "GPU upload B", "CPU upload B");
  nlohmann::json results = nlohmann::json::array();
  for (int target_vertices : sizes) {
    // The procedural head's finest spacing gives about 40k vertices; beyond, midpoint subdivision.
    int subdivisions = 0;
    while (target_vertices / std::pow(4.0, subdivisions) > 40000.0) ++subdivisions;
    HeadOptions options;
    options.spacing_cm = 0.45 * std::sqrt(4590.0 / (target_vertices / std::pow(4.0, subdivisions)));
    Mesh mesh = make_procedural_head(options).mesh;
    for (int k = 0; k < subdivisions; ++k) mesh = subdivide_midpoint(mesh);
    TriangleBvh bvh(mesh);
    Scene scene = pipeline->scene;
    scene.region.clear();
    BindInput input = scene_bind_input(scene, mesh, pipeline->topology);
    for (size_t m = 0; m < input.marker_points.size(); ++m)
      input.marker_points[m] = bvh.closest_point(pipeline->topology.markers.positions[m]).point;
    Binding binding = bind(mesh, pipeline->surface->surface, input);
    BidsDeformer cpu(pipeline->surface->surface, binding, mesh, pipeline->surface->offsets);
    auto gpu = GpuDeformer::create(mesh, pipeline->surface->surface, binding, pipeline->surface->offsets);
    if (!gpu) return fail(gpu.error().message);
    auto renderer = Renderer::create(**gpu);
    if (!renderer) return fail(renderer.error().message);
    auto target = OffscreenTarget::create(width, height);
    if (!target) return fail(target.error().message);
    RenderSettings settings;
    settings.width = width;
    settings.height = height;
    settings.camera.yaw = 0.0;
    settings.camera.frame({0, 0, 0}, mesh.bounding_diagonal() / 2.0, static_cast<double>(width) / height);
    (*target)->bind();

    std::vector<double> gpu_ms, cpu_ms;
    size_t gpu_bytes = 0, cpu_bytes = 0;
    for (int f = 0; f < frames + 2; ++f) {  // two warm-up frames
      const auto& markers = take[f % take.size()];
      auto start = std::chrono::steady_clock::now();
      (*gpu)->deform(markers);
      (*renderer)->draw(settings);
      (*context)->finish();
      auto middle = std::chrono::steady_clock::now();
      cpu.deform(markers);
      (*gpu)->upload_predeformed(cpu.positions(), cpu.normals());
      cpu_bytes = (*gpu)->last_upload_bytes();
      (*renderer)->draw(settings);
      (*context)->finish();
      auto end = std::chrono::steady_clock::now();
      (*gpu)->deform(markers);  // back to the GPU path, for the byte count
      gpu_bytes = (*gpu)->last_upload_bytes();
      if (f < 2) continue;
      gpu_ms.push_back(std::chrono::duration<double, std::milli>(middle - start).count());
      cpu_ms.push_back(std::chrono::duration<double, std::milli>(end - middle).count());
    }
    double g = median(gpu_ms), c = median(cpu_ms);
    size_t patches = pipeline->surface->surface.micro_patches().size();
    fmt::print("{:>9} {:>9} {:>12.2f} {:>12.2f} {:>8.2f} {:>14} {:>14}\n", mesh.positions.size(), patches, g, c, c / g,
               gpu_bytes, cpu_bytes);
    results.push_back({{"vertices", mesh.positions.size()},
                       {"micro_patches", patches},
                       {"gpu_ms", g},
                       {"cpu_ms", c},
                       {"cpu_over_gpu", c / g},
                       {"gpu_upload_bytes", gpu_bytes},
                       {"cpu_upload_bytes", cpu_bytes}});
  }
  if (!json_path.empty()) {
    nlohmann::json document = {{"renderer", (*context)->description()},
                               {"width", width},
                               {"height", height},
                               {"frames", frames},
                               {"results", results}};
    if (auto saved = write_file_atomically(json_path, document.dump(2)); !saved) return fail(saved.error().message);
  }
  return 0;
}
