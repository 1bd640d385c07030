#include "app/cli.h"

#include <cstdio>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/default_scene.h"
#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "app/topology_picture.h"
#include "geometry/deformer.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"

namespace facewarp {
namespace {

constexpr int ok = 0, failed = 1, usage_error = 2;

const char* usage_text = R"(usage: facewarp <command> [options]

commands:
  topology SCENE [--out control.obj] [--picture FILE.png|.svg] [--report FILE.json]
      Place the scene's markers, fit the projection, build the control topology and report it.
      --out writes the control polyhedron (markers in scene order, then inserted points);
      --picture draws the 2-D domain; --report writes the figures as JSON.
  surface SCENE [--obj surface.obj] [--subdivisions N] [--report FILE.json]
      Build the control surface (cubic Bézier micro-patches over the control topology) and report its
      G1 defect: the largest normal-angle jump sampled along the macro-edges and inside macro-patches.
      --obj writes it tessellated (N subdivisions per micro-patch edge, default 6) with normals.
  bind SCENE [--report report.json] [--colored FILE.ply] [--picture FILE.png]
      Bind every vertex of the scene's region to the control surface and report how: counts per
      status (bound, outside the coverage, singular, rigid), the singular and outside vertices, folds.
      --colored writes the mesh with the status and |h| as vertex colours, --picture a front view of it.
  bake SCENE --out DIR [--format obj|ply|pc2] [--frames A:B]
      Play the scene's take through the deformer: DIR/frame_NNNN.obj (or .ply) per frame, with the
      input mesh's vertex count and order, faces and UVs, or one PC2 point cache DIR/take.pc2.
  make-default DIR
      Write the embedded default scene (procedural head, marker template, boundaries) into DIR.
  help
      Show this text.
)";

// Options of the form --name value after the positional arguments.
struct Arguments {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
};

std::optional<Arguments> parse_arguments(const std::vector<std::string>& words, const std::vector<std::string>& known) {
  Arguments result;
  for (size_t i = 0; i < words.size(); ++i) {
    if (words[i].starts_with("--")) {
      std::string name = words[i].substr(2);
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        fmt::print(stderr, "facewarp: unknown option '{}'\n", words[i]);
        return std::nullopt;
      }
      if (i + 1 >= words.size()) {
        fmt::print(stderr, "facewarp: option '{}' needs a value\n", words[i]);
        return std::nullopt;
      }
      result.options[name] = words[++i];
    } else {
      result.positional.push_back(words[i]);
    }
  }
  return result;
}

int report_error(const Error& error) {
  fmt::print(stderr, "facewarp: error: {}\n", error.message);
  return failed;
}

// Runs the pipeline, printing its warnings; reports the error and returns nullopt on failure.
std::optional<ScenePipeline> pipeline_or_report(const std::string& scene, Stage last, const BindOptions& options = {}) {
  if (last == Stage::binding) fmt::print(stderr, "facewarp: binding the mesh to the control surface...\n");
  auto pipeline = run_pipeline(scene, last, options);
  if (!pipeline) {
    report_error(pipeline.error());
    return std::nullopt;
  }
  for (const auto& warning : pipeline->warnings) fmt::print(stderr, "facewarp: warning: {}\n", warning);
  return std::move(*pipeline);
}

int topology_command(const std::vector<std::string>& words) {
  auto arguments = parse_arguments(words, {"out", "picture", "report"});
  if (!arguments || arguments->positional.size() != 1) {
    fmt::print(stderr, "usage: facewarp topology SCENE [--out control.obj] [--picture FILE.png|.svg] "
                       "[--report FILE.json]\n");
    return usage_error;
  }
  auto loaded = pipeline_or_report(arguments->positional[0], Stage::topology);
  if (!loaded) return failed;
  const SceneTopology& result = loaded->topology;
  const ControlTopology& topology = result.topology;

  fmt::print("mesh: {} ({} vertices, {} triangles)\n", loaded->scene.mesh, loaded->mesh.positions.size(),
             loaded->mesh.triangles.size());
  for (const auto& line : result.projection_report) fmt::print("{}\n", line);
  fmt::print("topology: {}{}, {} markers, {} inserted points, {} triangles, {} boundary loops, Euler characteristic {}\n",
             to_string(loaded->scene.topology_mode), loaded->scene.mirror ? " (mirrored)" : "", topology.marker_count,
             topology.steiner.size(), topology.triangles.size(), topology.boundary_loop_count(),
             topology.euler_characteristic());
  if (arguments->options.count("out")) {
    if (auto saved = write_file_atomically(arguments->options["out"], control_obj_text(result)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["out"]);
  }
  if (arguments->options.count("picture")) {
    if (auto saved = save_domain_picture(arguments->options["picture"], domain_picture(result, loaded->scene)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["picture"]);
  }
  if (arguments->options.count("report")) {
    nlohmann::json report = {
        {"scene", arguments->positional[0]},
        {"projection", {{"type", to_string(result.projection.type)},
                        {"description", result.projection_report},
                        {"distortion", result.projection.distortion},
                        {"rms_residual", result.projection.rms_residual}}},
        {"mode", to_string(loaded->scene.topology_mode)},
        {"mirrored", loaded->scene.mirror},
        {"markers", topology.marker_count},
        {"inserted_points", topology.steiner.size()},
        {"triangles", topology.triangles.size()},
        {"boundary_loops", topology.boundary_loop_count()},
        {"euler_characteristic", topology.euler_characteristic()},
        {"warnings", result.warnings}};
    nlohmann::json steiner = nlohmann::json::array();
    for (const auto& s : topology.steiner) steiner.push_back({{"parent", {s.a, s.b}}, {"t", s.t}});
    report["inserted"] = steiner;
    if (auto saved = write_file_atomically(arguments->options["report"], report.dump(2) + "\n"); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["report"]);
  }
  return ok;
}

std::string vertex_label(const SceneTopology& topology, int v) {
  if (v < topology.topology.marker_count) return topology.markers.names[v];
  const auto& s = topology.topology.steiner[v - topology.topology.marker_count];
  return fmt::format("midpoint({}, {})", vertex_label(topology, s.a), vertex_label(topology, s.b));
}

int surface_command(const std::vector<std::string>& words) {
  auto arguments = parse_arguments(words, {"obj", "subdivisions", "report"});
  if (!arguments || arguments->positional.size() != 1) {
    fmt::print(stderr, "usage: facewarp surface SCENE [--obj surface.obj] [--subdivisions N] [--report FILE.json]\n");
    return usage_error;
  }
  int subdivisions = 6;
  if (arguments->options.count("subdivisions")) {
    try {
      subdivisions = std::stoi(arguments->options["subdivisions"]);
    } catch (const std::exception&) {
      subdivisions = 0;
    }
    if (subdivisions < 1 || subdivisions > 64) {
      fmt::print(stderr, "facewarp: --subdivisions takes a whole number from 1 to 64\n");
      return usage_error;
    }
  }
  auto loaded = pipeline_or_report(arguments->positional[0], Stage::surface);
  if (!loaded) return failed;
  const SceneTopology* topology = &loaded->topology;
  const SceneSurface* built = &*loaded->surface;
  const G1Defect& defect = built->defect;
  const ControlMesh& mesh = built->surface.mesh();
  fmt::print("control surface: {} macro-triangles, {} micro-patches, {} edges\n", mesh.triangles.size(),
             built->surface.micro_patches().size(), mesh.edges.size());
  std::string worst = "none";
  if (defect.worst_edge >= 0)
    worst = fmt::format("{}–{}", vertex_label(*topology, mesh.edges[defect.worst_edge][0]),
                        vertex_label(*topology, mesh.edges[defect.worst_edge][1]));
  fmt::print("G1 defect: {:.4f}° max across macro-edges (edge {}), {:.2e}° max across split edges\n",
             defect.max_macro_edge_degrees, worst, defect.max_split_edge_degrees);
  if (arguments->options.count("obj")) {
    if (auto saved = write_file_atomically(arguments->options["obj"], tessellation_obj_text(built->surface, subdivisions));
        !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["obj"]);
  }
  if (arguments->options.count("report")) {
    nlohmann::json edges = nlohmann::json::array();
    for (size_t e = 0; e < mesh.edges.size(); ++e)
      edges.push_back({{"from", vertex_label(*topology, mesh.edges[e][0])},
                       {"to", vertex_label(*topology, mesh.edges[e][1])},
                       {"border", mesh.edge_triangles[e][1] < 0},
                       {"g1_defect_degrees", defect.per_edge_degrees[e]}});
    nlohmann::json report = {{"scene", arguments->positional[0]},
                             {"macro_triangles", mesh.triangles.size()},
                             {"micro_patches", built->surface.micro_patches().size()},
                             {"g1_defect_macro_edges_degrees", defect.max_macro_edge_degrees},
                             {"g1_defect_split_edges_degrees", defect.max_split_edge_degrees},
                             {"edges", edges}};
    if (auto saved = write_file_atomically(arguments->options["report"], report.dump(2) + "\n"); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["report"]);
  }
  return ok;
}

int bind_command(const std::vector<std::string>& words) {
  auto arguments = parse_arguments(words, {"report", "colored", "picture"});
  if (!arguments || arguments->positional.size() != 1) {
    fmt::print(stderr, "usage: facewarp bind SCENE [--report report.json] [--colored FILE.ply] [--picture FILE.png]\n");
    return usage_error;
  }
  auto loaded = pipeline_or_report(arguments->positional[0], Stage::binding);
  if (!loaded) return failed;
  const SceneTopology* topology = &loaded->topology;
  const SceneBinding* bound = &*loaded->binding;
  const auto& counts = bound->binding.counts;
  fmt::print("bound {} vertices in {:.3f} s: {} bound, {} outside the coverage, {} singular, {} rigid; {} folded triangles\n",
             loaded->mesh.positions.size(), bound->seconds, counts[0], counts[1], counts[2], counts[3],
             bound->binding.folded_triangles.size());
  if (arguments->options.count("report")) {
    if (auto saved = write_file_atomically(arguments->options["report"], binding_report_json(*bound, loaded->mesh)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["report"]);
  }
  if (arguments->options.count("colored")) {
    if (auto saved = write_file_atomically(arguments->options["colored"], binding_colored_ply(bound->binding, loaded->mesh));
        !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["colored"]);
  }
  if (arguments->options.count("picture")) {
    if (auto saved = save_binding_picture(arguments->options["picture"], bound->binding, loaded->mesh, *topology); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", arguments->options["picture"]);
  }
  return ok;
}

int bake_command(const std::vector<std::string>& words) {
  auto arguments = parse_arguments(words, {"out", "format", "frames"});
  const char* usage = "usage: facewarp bake SCENE --out DIR [--format obj|ply|pc2] [--frames A:B]\n";
  if (!arguments || arguments->positional.size() != 1 || !arguments->options.count("out")) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  std::string format_name = arguments->options.count("format") ? arguments->options["format"] : "obj";
  static const std::map<std::string, BakeFormat> formats = {
      {"obj", BakeFormat::obj}, {"ply", BakeFormat::ply}, {"pc2", BakeFormat::pc2}};
  if (!formats.count(format_name)) {
    fmt::print(stderr, "facewarp: unknown format '{}'\n{}", format_name, usage);
    return usage_error;
  }
  auto loaded = pipeline_or_report(arguments->positional[0], Stage::binding);
  if (!loaded) return failed;
  auto animation = load_scene_animation(loaded->scene);
  if (!animation) return report_error(animation.error());
  for (const auto& line : describe_gaps(*animation, loaded->scene)) fmt::print(stderr, "facewarp: filled gap: {}\n", line);
  if (!animation->unused.empty())
    fmt::print(stderr, "facewarp: warning: take markers not in the scene, ignored: {}\n", fmt::join(animation->unused, ", "));
  BakeRange range;
  if (arguments->options.count("frames")) {
    auto parsed = parse_frame_range(arguments->options["frames"], *animation);
    if (!parsed) return report_error(parsed.error());
    range = *parsed;
  }
  Deformer deformer(loaded->surface->surface, loaded->binding->binding, loaded->mesh, loaded->surface->offsets);
  FrameDeform deform = [&](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    deformer.deform(markers);
    return deformer.positions();
  };
  int reported = -1;
  auto progress = [&](int done, int total) {
    int percent = 100 * done / total;
    if (percent / 10 == reported / 10 && done != total) return;
    reported = percent;
    fmt::print(stderr, "facewarp: baking frame {}/{} ({}%)\n", done, total, percent);
  };
  auto baked = bake(loaded->mesh, *animation, deform, arguments->options["out"], formats.at(format_name), range, progress);
  if (!baked) return report_error(baked.error());
  fmt::print("baked {} frames of {} vertices into {}\n", *baked, loaded->mesh.positions.size(), arguments->options["out"]);
  return ok;
}

int make_default_command(const std::vector<std::string>& words) {
  if (words.size() != 1) {
    fmt::print(stderr, "usage: facewarp make-default DIR\n");
    return usage_error;
  }
  if (auto written = write_default_scenes(words[0]); !written) return report_error(written.error());
  fmt::print("wrote {}/default.json, default_mirrored.json and default_head.obj\n", words[0]);
  return ok;
}

}  // namespace

int run_cli(const std::vector<std::string>& arguments) {
  if (arguments.empty() || arguments[0] == "help" || arguments[0] == "--help" || arguments[0] == "-h") {
    fmt::print(arguments.empty() ? stderr : stdout, "{}", usage_text);
    return arguments.empty() ? usage_error : ok;
  }
  std::vector<std::string> rest(arguments.begin() + 1, arguments.end());
  try {
    if (arguments[0] == "topology") return topology_command(rest);
    if (arguments[0] == "surface") return surface_command(rest);
    if (arguments[0] == "bind") return bind_command(rest);
    if (arguments[0] == "bake") return bake_command(rest);
    if (arguments[0] == "make-default") return make_default_command(rest);
  } catch (const std::exception& e) {
    fmt::print(stderr, "facewarp: internal error: {}\n", e.what());
    return failed;
  }
  fmt::print(stderr, "facewarp: unknown command '{}'\n\n{}", arguments[0], usage_text);
  return usage_error;
}

}  // namespace facewarp
