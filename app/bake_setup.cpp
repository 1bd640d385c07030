#include "app/bake_setup.h"

#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/scene_deformer.h"
#include "app/scene_examples.h"

namespace facewarp {

const std::vector<glm::dvec3>& BakeSetup::deform(int f) {
  deformer->deform(animation.take.frames[static_cast<size_t>(f)]);
  return deformer->positions();
}

Expected<BakeSetup> set_up_bake(const BakeRequest& request) {
  // The stages the deformer needs: BIDS binds the mesh to the control surface; the shell and the RBF map
  // need the markers' places (and the example meshes, read here when they are used).
  auto scene_file = load_scene(request.scene);
  if (!scene_file) return scene_file.error();
  DeformerSpec spec = scene_file->deformer;
  if (request.deformer) spec.kind = *request.deformer;
  if (request.examples) spec.examples = *request.examples;
  const bool binds = spec.kind == DeformerKind::bids;
  auto pipeline = run_pipeline(request.scene, binds ? Stage::binding : Stage::topology);
  if (!pipeline) return pipeline.error();
  BakeSetup setup;
  setup.pipeline = std::move(*pipeline);
  if (!binds && spec.examples && !setup.pipeline.scene.examples.meshes.empty()) {
    auto examples = load_example_meshes(setup.pipeline.scene, setup.pipeline.mesh);
    if (!examples) return examples.error();
    setup.pipeline.examples = std::make_shared<const ExampleMeshes>(std::move(*examples));
  }
  for (const auto& warning : setup.pipeline.warnings) setup.notes.push_back("warning: " + warning);
  Scene& scene = setup.pipeline.scene;
  if (auto used = use_take(scene, request.take, request.names); !used) return used.error();

  BakeOptions& options = setup.options;
  auto animation = load_scene_animation(scene, setup.pipeline.topology.markers.positions);
  if (!animation) return animation.error();
  setup.animation = std::move(*animation);
  const SceneAnimation& take = setup.animation;
  for (const auto& line : describe_gaps(take, scene)) setup.notes.push_back("filled gap: " + line);
  for (const auto& line : describe_clean_up(take)) setup.notes.push_back(line);
  if (!take.unused.empty())
    setup.notes.push_back(
        fmt::format("warning: take markers not in the scene, ignored: {}", fmt::join(take.unused, ", ")));
  if (!request.frames.empty()) {
    auto range = parse_frame_range(request.frames, take);
    if (!range) return range.error();
    options.range = *range;
  }
  const int last = options.range.last < 0 ? take.frame_count() - 1 : options.range.last;
  setup.first_frame = take.take.first_frame + options.range.first;
  setup.last_frame = take.take.first_frame + last;

  setup.deformer_spec = spec;
  if (request.deform || setup.pipeline.examples) {
    auto deformer = make_scene_deformer(setup.pipeline, spec, request.threads);
    if (!deformer) return deformer.error();
    setup.deformer = std::move(*deformer);
    for (const auto& line : describe_deformer(*setup.deformer, setup.pipeline)) setup.notes.push_back(line);
  }

  // The example shapes' weights per frame: in the take report, and in a glb as the weights of the
  // examples' own morph targets.
  setup.examples = setup.deformer ? example_shapes(*setup.deformer) : nullptr;
  if (setup.examples)
    setup.example_weights = example_weights(
        *setup.examples, std::span(take.take.frames).subspan(options.range.first, last - options.range.first + 1));
  setup.about = nlohmann::json({{"scene", std::filesystem::absolute(scene.path).string()},
                                {"deformer", to_string(spec.kind)},
                                {"take", std::filesystem::absolute(scene.resolve(scene.animation)).string()}})
                    .dump();
  // What the take's clean-up did (gaps, head motion and its per-frame transforms, retargeting): written with
  // the bake, in its manifest.
  setup.take_report = animation_report_json(take, scene);
  if (const ExampleShapes* examples = setup.examples) {
    const ExampleTakeSummary summary = summarise_example_weights(setup.example_weights);
    setup.notes.push_back(describe_example_take(*examples, summary));
    setup.take_report =
        with_example_weights(setup.take_report, *examples, setup.example_weights, summary, setup.first_frame);
  }
  if (auto chosen = choose_bake_format(setup, request); !chosen) return chosen.error();
  return setup;
}

Expected<bool> choose_bake_format(BakeSetup& setup, const BakeRequest& request) {
  BakeOptions& options = setup.options;
  const Scene& scene = setup.pipeline.scene;
  options.format = request.format;
  options.binary = request.binary;
  const BakeFormatInfo& format = bake_format_info(request.format);
  // A format with units of its own (glTF's metres) is converted unless told otherwise.
  std::string units = request.units;
  if (units.empty() && format.units) units.assign(format.units);
  auto frame = export_frame(scene, request.up, units);
  if (!frame) return frame.error();
  options.frame = *frame;
  options.gltf = GltfOptions{};
  options.gltf.max_targets = request.max_targets;
  options.gltf.tolerance = request.tolerance ? *request.tolerance : *unit_scale("mm", frame->units) * 0.05;
  if (const ExampleShapes* examples = setup.examples; examples && options.format == BakeFormat::glb) {
    const Mesh& mesh = setup.pipeline.mesh;
    for (size_t k = 0; k < examples->names().size(); ++k) {
      const auto& names = setup.pipeline.examples->names;
      const size_t j = std::find(names.begin(), names.end(), examples->names()[k]) - names.begin();
      NamedTarget target{examples->names()[k], {}, {}};
      for (size_t v = 0; v < mesh.positions.size(); ++v)
        target.displacement.push_back(
            frame->scale * (frame->rotation * (setup.pipeline.examples->positions[j][v] - mesh.positions[v])));
      for (const ExampleFrame& w : setup.example_weights) target.weights.push_back(w.gate * w.weights[k]);
      options.gltf.named_targets.push_back(std::move(target));
    }
  }
  options.extra_files = {{"take_report.json", setup.take_report}};
  return true;
}

}  // namespace facewarp
