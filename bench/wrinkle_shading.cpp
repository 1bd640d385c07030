// Per-frame cost of the wrinkle tier on the GPU, same run, same scene and take, interleaved frame by
// frame: the deformer and skin shader without strain (the baseline), with the vertex stage's strain
// and texture axes, and with the wrinkle model evaluated in the fragment shader at degrees {1,1,1}
// (2 coefficient textures) and {3,3,3} (5), coefficient maps of 2048² by default; then the strain from
// the thin shell's field (its weights attached, as the wrinkle tier plays BIDS) with the guarded
// {1,1,1} model (2 more layers for its strain boxes). The face fills the frame, so the fragment shader
// runs for most pixels.
//   facewarp_wrinkle_bench [SCENE] [--size WxH] [--frames N] [--model-size 2048] [--json FILE]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_wrinkles.h"
#include "bench/bench_support.h"
#include "geometry/file_io.h"
#include "gpu/gl_context.h"
#include "gpu/gpu_deformer.h"
#include "gpu/renderer.h"

using namespace facewarp;
using facewarp::bench::median;

namespace {

int fail(const std::string& message) {
  fmt::print(stderr, "facewarp_wrinkle_bench: {}\n", message);
  return 1;
}

WrinkleModel random_model(int size, const WrinkleDegrees& degrees) {
  WrinkleModel model;
  model.width = model.height = size;
  model.degrees = degrees;
  std::mt19937 random(1);
  std::uniform_real_distribution<float> coefficient(-3.0f, 3.0f);
  model.coefficients.resize(static_cast<size_t>(size) * size * 2 * static_cast<size_t>(degrees.terms()));
  for (float& c : model.coefficients) c = coefficient(random);
  return model;
}

// Random boxes around the neutral: most strains of a take fall inside some, beyond others.
void add_random_guard(WrinkleModel& model) {
  std::mt19937 random(2);
  std::uniform_real_distribution<float> reach(0.02f, 0.3f);
  model.ranges.resize(static_cast<size_t>(model.width) * model.height * 6);
  for (size_t i = 0; i < model.ranges.size(); ++i) model.ranges[i] = (i % 6 < 3 ? -1.0f : 1.0f) * reach(random);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = std::string(FACEWARP_SOURCE_DIR) + "/scenes/default.json", json_path;
  int width = 1920, height = 1080, frames = 60, model_size = 2048;
  int i = 1;
  if (argc > 1 && argv[1][0] != '-') scene_path = argv[i++];
  for (; i + 1 < argc; i += 2) {
    std::string option = argv[i], value = argv[i + 1];
    if (option == "--size") {
      if (std::sscanf(value.c_str(), "%dx%d", &width, &height) != 2) return fail("--size takes WxH");
    } else if (option == "--frames") {
      frames = std::stoi(value);
    } else if (option == "--model-size") {
      model_size = std::stoi(value);
    } else if (option == "--json") {
      json_path = value;
    } else {
      return fail("unknown option " + option);
    }
  }
  auto context = GlContext::headless();
  if (!context) return fail(context.error().message);
  auto pipeline = run_pipeline(scene_path, Stage::binding);
  if (!pipeline) return fail(pipeline.error().message);
  std::vector<std::vector<glm::dvec3>> take{pipeline->topology.markers.positions};
  if (!pipeline->scene.animation.empty()) {
    auto animation = load_scene_animation(pipeline->scene, pipeline->topology.markers.positions);
    if (!animation) return fail(animation.error().message);
    take = animation->take.frames;
  }
  const Mesh mesh = wrinkle_mesh(*pipeline);
  const ControlSurface& surface = pipeline->surface->surface;
  const Binding& binding = pipeline->binding->binding;
  auto plain = GpuDeformer::create(mesh, surface, binding, pipeline->surface->offsets);
  auto strained = GpuDeformer::create(mesh, surface, binding, pipeline->surface->offsets);
  if (!plain || !strained) return fail(!plain ? plain.error().message : strained.error().message);
  (*strained)->set_texture_directions(vertex_texture_directions(mesh, surface, binding));
  auto field = GpuDeformer::create(mesh, surface, binding, pipeline->surface->offsets);
  if (!field) return fail(field.error().message);
  (*field)->set_texture_directions(vertex_texture_directions(mesh, surface, binding));
  auto warp = make_wrinkle_warp(*pipeline, DeformerSpec{DeformerKind::bids});
  if (!warp) return fail(warp.error().message);
  (*field)->attach_shell(*warp->shell(), vertex_texture_derivatives(mesh));

  struct Configuration {
    std::string name;
    GpuDeformer* deformer;
    std::unique_ptr<Renderer> renderer;
    std::vector<double> ms;
  };
  std::vector<Configuration> configurations;
  for (const char* name : {"baseline (no strain)", "strain in the vertex stage", "wrinkles {1,1,1}", "wrinkles {3,3,3}",
                           "shell strain, guarded {1,1,1}"}) {
    GpuDeformer* deformer = configurations.empty()       ? plain->get()
                            : configurations.size() == 4 ? field->get()
                                                         : strained->get();
    auto renderer = Renderer::create(*deformer);
    if (!renderer) return fail(renderer.error().message);
    configurations.push_back({name, deformer, std::move(*renderer), {}});
  }
  fmt::print("OpenGL: {}\n{} ({} vertices), {}x{}, {} frames, coefficient maps {}², medians per frame\n",
             (*context)->description(), pipeline->scene.path.filename().string(), mesh.positions.size(), width, height,
             frames, model_size);
  {
    WrinkleModel low = random_model(model_size, {1, 1, 1});
    configurations[2].renderer->set_wrinkle_model(&low);
  }
  {
    WrinkleModel high = random_model(model_size, {3, 3, 3});
    configurations[3].renderer->set_wrinkle_model(&high);
  }
  {
    WrinkleModel guarded = random_model(model_size, {1, 1, 1});
    add_random_guard(guarded);
    configurations[4].renderer->set_wrinkle_model(&guarded);
  }
  auto target = OffscreenTarget::create(width, height);
  if (!target) return fail(target.error().message);
  RenderSettings settings;
  settings.width = width;
  settings.height = height;
  // The face fills the frame.
  glm::dvec3 lo(1e300), hi(-1e300);
  for (size_t v = 0; v < binding.vertices.size(); ++v)
    if (binding.vertices[v].status != BindStatus::rigid)
      lo = glm::min(lo, mesh.positions[v]), hi = glm::max(hi, mesh.positions[v]);
  glm::dvec3 forward = pipeline->topology.projection.forward;
  settings.camera.yaw = glm::degrees(std::atan2(forward.x, forward.z));
  settings.camera.frame((lo + hi) / 2.0, 0.35 * glm::length(hi - lo), static_cast<double>(width) / height);
  (*target)->bind();

  for (int f = 0; f < frames + 2; ++f) {  // two warm-up frames
    const auto& markers = take[static_cast<size_t>(f) % take.size()];
    for (auto& c : configurations) {
      auto start = std::chrono::steady_clock::now();
      c.deformer->deform(markers);
      c.renderer->draw(settings);
      (*context)->finish();
      if (f >= 2)
        c.ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
  }
  const double baseline = median(configurations[0].ms);
  fmt::print("{:<28} {:>10} {:>12}\n", "configuration", "ms", "/ baseline");
  nlohmann::json results = nlohmann::json::array();
  for (const auto& c : configurations) {
    double m = median(c.ms);
    fmt::print("{:<28} {:>10.2f} {:>12.3f}\n", c.name, m, m / baseline);
    results.push_back({{"configuration", c.name}, {"ms", m}, {"over_baseline", m / baseline}});
  }
  if (!json_path.empty()) {
    nlohmann::json document = {{"renderer", (*context)->description()},
                               {"scene", scene_path},
                               {"width", width},
                               {"height", height},
                               {"frames", frames},
                               {"model_size", model_size},
                               {"results", results}};
    if (auto saved = write_file_atomically(json_path, document.dump(2)); !saved) return fail(saved.error().message);
  }
  return 0;
}
