#include "app/cli.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "app/bake_setup.h"
#include "app/cli_support.h"
#include "app/default_scene.h"
#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "app/scene_deformer.h"
#include "app/studio_session.h"
#include "app/topology_picture.h"
#include "app/version.h"
#include "geometry/bids_deformer.h"
#include "geometry/file_io.h"
#include "geometry/medial_surface.h"
#include "geometry/mesh_io.h"
#include "geometry/rbf_deformer.h"
#include "geometry/shell_deformer.h"

namespace facewarp {
namespace {

using namespace cli;

int topology_command(const std::vector<std::string>& words) {
  std::string scene;
  std::optional<std::string> out, picture, report_path;
  CommandLine command_line("topology",
                           "Place the scene's markers, fit the projection, build the control topology and report it.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--out", out, "write the control polyhedron (markers in scene order, then inserted points)")
      .value_name("FILE.obj");
  command_line.option("--picture", picture, "draw the 2-D domain").value_name("FILE.png|.svg");
  command_line.option("--report", report_path, "write the figures as JSON (facewarp-topology-report)")
      .value_name("FILE.json");
  if (auto exit = command_line.parse(words)) return *exit;
  auto loaded = pipeline_or_report(scene, Stage::topology);
  if (!loaded) return failed;
  const SceneTopology& result = loaded->topology;
  const ControlTopology& topology = result.topology;

  fmt::print("mesh: {} ({} vertices, {} triangles)\n", loaded->scene.mesh, loaded->mesh.positions.size(),
             loaded->mesh.triangles.size());
  for (const auto& line : result.projection_report) fmt::print("{}\n", line);
  fmt::print(
      "topology: {}{}, {} markers, {} inserted points, {} triangles, {} boundary loops, Euler characteristic {}\n",
      to_string(loaded->scene.topology_mode), loaded->scene.mirror ? " (mirrored)" : "", topology.marker_count,
      topology.steiner.size(), topology.triangles.size(), topology.boundary_loop_count(),
      topology.euler_characteristic());
  if (out) {
    if (auto saved = write_file_atomically(*out, control_obj_text(result)); !saved) return report_error(saved.error());
    fmt::print("wrote {}\n", *out);
  }
  if (picture) {
    if (auto saved = save_domain_picture(*picture, domain_picture(result, loaded->scene)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *picture);
  }
  if (report_path) {
    nlohmann::json report = {{"scene", scene},
                             {"projection",
                              {{"type", to_string(result.projection.type)},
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
    if (auto saved = write_file_atomically(*report_path, report_text("topology-report", report)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *report_path);
  }
  return ok;
}

std::string vertex_label(const SceneTopology& topology, int v) {
  if (v < topology.topology.marker_count) return topology.markers.names[v];
  const auto& s = topology.topology.steiner[v - topology.topology.marker_count];
  return fmt::format("midpoint({}, {})", vertex_label(topology, s.a), vertex_label(topology, s.b));
}

int surface_command(const std::vector<std::string>& words) {
  std::string scene;
  std::optional<std::string> obj, report_path;
  int subdivisions = 6;
  CommandLine command_line(
      "surface",
      "Build the control surface (cubic Bezier micro-patches over the control topology) and report its "
      "G1 defect.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--obj", obj, "write the surface tessellated, with normals").value_name("FILE.obj");
  command_line.option("--subdivisions", subdivisions, "subdivisions per micro-patch edge for --obj").range(1, 64);
  command_line.option("--report", report_path, "write the figures as JSON (facewarp-surface-report)")
      .value_name("FILE.json");
  if (auto exit = command_line.parse(words)) return *exit;
  auto loaded = pipeline_or_report(scene, Stage::surface);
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
  if (obj) {
    if (auto saved = write_file_atomically(*obj, tessellation_obj_text(built->surface, subdivisions)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *obj);
  }
  if (report_path) {
    nlohmann::json edges = nlohmann::json::array();
    for (size_t e = 0; e < mesh.edges.size(); ++e)
      edges.push_back({{"from", vertex_label(*topology, mesh.edges[e][0])},
                       {"to", vertex_label(*topology, mesh.edges[e][1])},
                       {"border", mesh.edge_triangles[e][1] < 0},
                       {"g1_defect_degrees", defect.per_edge_degrees[e]}});
    nlohmann::json report = {{"scene", scene},
                             {"macro_triangles", mesh.triangles.size()},
                             {"micro_patches", built->surface.micro_patches().size()},
                             {"g1_defect_macro_edges_degrees", defect.max_macro_edge_degrees},
                             {"g1_defect_split_edges_degrees", defect.max_split_edge_degrees},
                             {"edges", edges}};
    if (auto saved = write_file_atomically(*report_path, report_text("surface-report", report)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *report_path);
  }
  return ok;
}

int bind_command(const std::vector<std::string>& words) {
  std::string scene;
  std::optional<std::string> report_path, colored, picture, medial_path;
  CommandLine command_line("bind", "Bind every vertex of the scene's region to the control surface and report how.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line
      .option("--report", report_path,
              "write the counts, singular and outside vertices, folds as JSON "
              "(facewarp-bind-report)")
      .value_name("FILE.json");
  command_line.option("--colored", colored, "write the mesh with the status and |h| as vertex colours")
      .value_name("FILE.ply");
  command_line.option("--picture", picture, "draw a front view of the coloured mesh").value_name("FILE.png");
  command_line
      .option("--medial", medial_path, "write the medial-surface approximation (Voronoi poles of a sampling of S)")
      .value_name("FILE.ply");
  if (auto exit = command_line.parse(words)) return *exit;
  auto loaded = pipeline_or_report(scene, Stage::binding, {}, false);  // the example shapes are not needed
  if (!loaded) return failed;
  const SceneTopology* topology = &loaded->topology;
  const SceneBinding* bound = &*loaded->binding;
  const auto& counts = bound->binding.counts;
  fmt::print(
      "bound {} vertices in {:.3f} s: {} bound, {} outside the coverage, {} singular, {} rigid; {} folded triangles\n",
      loaded->mesh.positions.size(), bound->seconds, counts[0], counts[1], counts[2], counts[3],
      bound->binding.folded_triangles.size());
  MedialSurface medial = approximate_medial_surface(loaded->surface->surface);
  std::vector<int> beyond = vertices_beyond_medial_surface(bound->binding, medial);
  fmt::print("{} bound vertices lie beyond the medial surface of S (|h| larger than the medial radius at their foot)\n",
             beyond.size());
  // How the scene's pieces move.
  auto pieces = make_scene_piece_motions(loaded->scene, loaded->mesh, topology->markers.positions);
  if (!pieces) return report_error(pieces.error());
  nlohmann::ordered_json piece_report = nlohmann::ordered_json::array();
  for (const auto& piece : pieces->report().pieces) {
    fmt::print("piece '{}' ({} vertices): {}\n", piece.name, piece.vertices, piece.how);
    piece_report.push_back({{"name", piece.name}, {"vertices", piece.vertices}, {"motion", piece.how}});
  }
  // The mesh file's named groups, which a piece's "groups" can name.
  nlohmann::ordered_json group_report = nlohmann::ordered_json::array();
  std::vector<std::string> group_lines;
  for (const VertexGroup& group : vertex_groups(loaded->mesh)) {
    group_lines.push_back(fmt::format("{} ({} vertices)", group.name, group.vertices.size()));
    group_report.push_back({{"name", group.name}, {"vertices", group.vertices.size()}});
  }
  if (!group_lines.empty())
    fmt::print("the mesh file's groups (a piece's \"groups\"): {}\n", fmt::join(group_lines, ", "));
  if (medial_path) {
    if (auto saved = write_file_atomically(*medial_path, medial_surface_ply(medial)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *medial_path);
  }
  if (report_path) {
    auto report = nlohmann::ordered_json::parse(binding_report_json(*bound, loaded->mesh, beyond));
    report["pieces"] = piece_report;
    report["groups"] = group_report;
    if (auto saved = write_file_atomically(*report_path, report.dump(2) + "\n"); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *report_path);
  }
  if (colored) {
    if (auto saved = write_file_atomically(*colored, binding_colored_ply(bound->binding, loaded->mesh)); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *colored);
  }
  if (picture) {
    if (auto saved = save_binding_picture(*picture, bound->binding, loaded->mesh, *topology); !saved)
      return report_error(saved.error());
    fmt::print("wrote {}\n", *picture);
  }
  return ok;
}

int bake_command(const std::vector<std::string>& words) {
  std::vector<std::string> format_names;
  for (const BakeFormatInfo& format : bake_formats()) format_names.push_back(format.name);
  BakeRequest request;
  std::string scene, out, format_name = "obj", weights_file, take, names, frames;
  std::optional<double> tolerance;
  bool force = false;
  DeformerOption deformer_choice;
  CommandLine command_line(
      "bake",
      "Play the scene's take through the deformer into files other applications read: DIR/frame_NNNN.obj or "
      ".ply per frame (the input mesh's vertex count and order, polygons and UVs), one point cache "
      "DIR/take.pc2, take.mdd or take.usda, or DIR/take.glb (glTF 2.0, the take as morph targets); "
      "DIR/bake.json and DIR/take_report.json describe them (docs/INTERCHANGE.md).");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--out", out, "the output folder (created)").required().value_name("DIR");
  command_line.option("--format", format_name, "what to write").choices(format_names);
  command_line.option("--frames", frames, "the take's frames, inclusive (A:, :B)").value_name("A:B");
  take_options(command_line, take, names);
  command_line.flag("--binary", request.binary, "PLY frames in binary (little-endian) instead of text");
  command_line.flag("--force", force,
                    "bake into a folder that holds files no bake wrote (they are left as they are; one the bake "
                    "would write over is still refused)");
  command_line
      .option("--up", request.up,
              "write for a Y-up (forward +z) or Z-up (forward -y) application; default: the "
              "scene's axes")
      .choices({"y", "z"});
  command_line
      .option("--units", request.units, "write in these units; default: the scene's, m for glb (glTF is in metres)")
      .choices({"mm", "cm", "m", "in"});
  command_line.option("--tolerance", tolerance,
                      "glb: the largest position error of the morph-target basis, in the written units "
                      "(default 0.05 mm)");
  command_line.option("--max-targets", request.max_targets, "glb: at most this many morph targets").range(1, 1024);
  command_line
      .option("--weights", weights_file,
              "the example shapes' weights per frame as CSV (frame, gate, explained, one column per example)")
      .value_name("FILE.csv");
  deformer_option(command_line, deformer_choice);
  if (auto exit = command_line.parse(words)) return *exit;
  request.scene = scene;
  request.take = take;
  request.names = names;
  request.frames = frames;
  request.format = *parse_bake_format(format_name);
  request.tolerance = tolerance;
  request.deformer = deformer_choice.kind;
  request.examples = deformer_choice.examples;
  const BakeFormatInfo& format = bake_format_info(request.format);
  if (request.binary && !format.binary) {
    std::vector<std::string> binary_formats;
    for (const BakeFormatInfo& row : bake_formats())
      if (row.binary) binary_formats.push_back(row.name);
    fmt::print(stderr, "facewarp bake: --binary is for --format {}\n", fmt::join(binary_formats, ", "));
    return usage_error;
  }
  if (tolerance && !(*tolerance > 0.0)) {
    fmt::print(stderr, "facewarp bake: --tolerance must be positive\n");
    return usage_error;
  }
  fmt::print(stderr, "facewarp: binding the mesh to the control surface...\n");
  auto setup = set_up_bake(request);
  if (!setup) return report_error(setup.error());
  for (const auto& line : setup->notes) fmt::print(stderr, "facewarp: {}\n", line);
  if (!setup->examples && !weights_file.empty()) {
    fmt::print(stderr, "facewarp bake: --weights: the scene has no example shapes (or --examples off)\n");
    return usage_error;
  }
  if (setup->examples && !weights_file.empty())
    if (auto saved = write_file_atomically(
            weights_file, example_weights_csv(*setup->examples, setup->example_weights, setup->first_frame));
        !saved)
      return report_error(saved.error());
  setup->options.force = force;
  Progress progress(format.passes > 1 ? fmt::format("baking ({} passes over the frames), step", format.passes)
                                      : std::string("baking frame"));
  const ExportFrame& frame = setup->options.frame;
  auto baked = bake(
      setup->pipeline.mesh, setup->animation, [&](int f) -> const std::vector<glm::dvec3>& { return setup->deform(f); },
      out, setup->options, [&](int done, int total) { progress(done, total); }, setup->about);
  if (!baked) return report_error(baked.error());
  if (const auto& gltf = baked->gltf)
    fmt::print(
        "glTF: {} morph targets for {} frames; position error max {:.3g} {} (frame {}), RMS {:.3g} {}{}\n",
        gltf->targets, gltf->frames, gltf->max_error, frame.units, setup->first_frame + gltf->worst_frame,
        gltf->rms_error, frame.units,
        gltf->max_error > setup->options.gltf.tolerance
            ? fmt::format(" (above the tolerance {:.3g}: --max-targets caps the basis)", setup->options.gltf.tolerance)
            : "");
  fmt::print("baked {} frames of {} vertices into {}\n", baked->frames, setup->pipeline.mesh.positions.size(), out);
  return ok;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

template <class Body>
double milliseconds(Body&& body) {
  auto start = std::chrono::steady_clock::now();
  body();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

int bench_command(const std::vector<std::string>& words) {
  std::string scene_path;
  int threads = 0, frames = 200, subdivide = 0;
  bool json = false;
  DeformerOption only;
  CommandLine command_line(
      "bench",
      "Time binding (median of 3) and per-frame deformation (median over N frames of the scene's take) "
      "of every deformer, or the one --deformer names.");
  command_line.positional("SCENE", scene_path, "the scene file (.json)");
  command_line.option("--threads", threads, "worker threads (0: all)").range(0, 4096);
  command_line.option("--frames", frames, "frames timed per deformer").range(1, 1000000);
  command_line.option("--subdivide", subdivide, "split every mesh triangle in four K times first")
      .range(0, 4)
      .value_name("K");
  deformer_option(command_line, only);
  command_line.flag("--json", json, "print the figures as JSON (facewarp-bench)");
  if (auto exit = command_line.parse(words)) return *exit;
  auto loaded = pipeline_or_report(scene_path, Stage::surface);
  if (!loaded) return failed;
  Mesh mesh = loaded->mesh;
  for (int k = 0; k < subdivide; ++k) mesh = subdivide_midpoint(mesh);
  Scene scene = loaded->scene;
  if (subdivide > 0) scene.region.clear();  // ranges name the original vertices only

  BindOptions options;
  options.threads = threads;
  std::vector<double> bind_times;
  std::optional<SceneBinding> bound;
  for (int run = 0; run < 3; ++run) {
    auto result = build_scene_binding(scene, mesh, loaded->topology, *loaded->surface, options);
    if (!result) return report_error(result.error());
    bind_times.push_back(1000.0 * result->seconds);
    bound.emplace(std::move(*result));
  }
  // The scene's example shapes, unless --examples off (or the mesh is subdivided: they are of the scene's).
  std::optional<ExampleMeshes> examples;
  if (only.apply(scene.deformer).examples && subdivide == 0 && !scene.examples.meshes.empty()) {
    auto read = load_example_meshes(scene, mesh);
    if (!read) return report_error(read.error());
    examples = std::move(*read);
  }
  // Frames: the scene's take when it has one, otherwise mixtures of two of its examples (the examples'
  // correction then applies), otherwise the rest pose with a smooth wobble.
  std::vector<std::vector<glm::dvec3>> poses;
  if (!scene.animation.empty()) {
    auto animation = load_scene_animation(scene);
    if (!animation) return report_error(animation.error());
    poses = animation->take.frames;
  } else if (examples) {
    const size_t n = examples->positions.size();
    Mesh shape = mesh;
    for (size_t f = 0; f < 60; ++f) {
      const auto &a = examples->positions[f % n], &b = examples->positions[(7 * f + 3) % n];
      for (size_t v = 0; v < mesh.positions.size(); ++v) shape.positions[v] = 0.5 * (a[v] + b[v]);
      std::vector<glm::dvec3> markers;
      for (const auto& p : loaded->topology.markers.points) markers.push_back(evaluate(shape, p));
      poses.push_back(std::move(markers));
    }
  } else {
    for (int f = 0; f < 60; ++f) {
      auto markers = loaded->topology.markers.positions;
      for (size_t m = 0; m < markers.size(); ++m)
        markers[m] += 0.3 * std::sin(0.1 * f + static_cast<double>(m)) * loaded->topology.markers.normals[m];
      poses.push_back(markers);
    }
  }
  // Every deformer (or the one --deformer names) in the same run: set-up and per-frame times, and the
  // ratio of each frame time to BIDS's.
  nlohmann::json result = {{"scene", scene_path},
                           {"vertices", mesh.positions.size()},
                           {"markers", loaded->topology.markers.size()},
                           {"micro_patches", loaded->surface->surface.micro_patches().size()},
                           {"bind_ms", median(bind_times)},
                           {"frames", frames}};
  std::vector<std::string> lines;
  double bids_ms = 0.0;
  for (int layer = 0; layer < (examples ? 2 : 1) * 3; ++layer) {
    const DeformerKind kind = deformer_kinds[static_cast<size_t>(layer / (examples ? 2 : 1))];
    const bool with_examples = examples && layer % 2 == 1;
    if (only.kind && *only.kind != kind) continue;
    std::unique_ptr<MeshDeformer> deformer;
    double setup_ms = milliseconds([&] {
      DeformerSpec spec = scene.deformer;  // the scene's shell parameters, each kind in turn
      spec.kind = kind;
      spec.examples = with_examples;
      auto made = make_deformer(spec,
                                {scene, mesh, loaded->topology, &*loaded->surface, &bound->binding,
                                 subdivide > 0 ? &loaded->mesh : nullptr, examples ? &*examples : nullptr},
                                threads);
      if (made)
        deformer = std::move(*made);
      else
        fmt::print(stderr, "facewarp: {}: {}\n", to_string(kind), made.error().message);
    });
    if (!deformer) continue;
    std::vector<double> times;
    const std::string name = std::string(to_string(kind)) + (with_examples ? "_examples" : "");
    Progress progress(fmt::format("timing {} frame", name));
    for (int f = 0; f < frames; ++f) {
      times.push_back(milliseconds([&] { deformer->deform(poses[f % poses.size()]); }));
      progress(f + 1, frames);
    }
    double ms = median(times);
    if (kind == DeformerKind::bids && !with_examples) bids_ms = ms;
    result[name] = {{"setup_ms", setup_ms}, {"deform_ms_median", ms}, {"threads", deformer->threads()}};
    if (bids_ms > 0.0) result[name]["over_bids"] = ms / bids_ms;
    // The shell's set-up is its weights' and the pieces' (on a thread beside them); its weights alone too.
    std::string own;
    if (kind == DeformerKind::shell) {
      const double weights_ms = static_cast<const ShellDeformer&>(deformer->base()).report().precompute_ms;
      result[name]["shell_weights_ms"] = weights_ms;
      own = fmt::format(" (its weights {:.1f} ms)", weights_ms);
    }
    lines.push_back(fmt::format(
        "{}: set-up {:.1f} ms{}, deform {:.3f} ms per frame{}", name, setup_ms, own, ms,
        bids_ms > 0.0 && kind != DeformerKind::bids ? fmt::format(" ({:.2f}x BIDS)", ms / bids_ms) : std::string()));
    if (with_examples && result.contains(to_string(kind))) {
      const double alone_ms = result[to_string(kind)]["deform_ms_median"].get<double>();
      result[name]["added_ms"] = ms - alone_ms;
      lines.back() += fmt::format(": the examples add {:.3f} ms a frame and {:.0f} ms of set-up", ms - alone_ms,
                                  setup_ms - result[to_string(kind)]["setup_ms"].get<double>());
    }
    // The shell's truncated weights against all of them, on the same frames.
    if (kind == DeformerKind::shell && !with_examples && scene.deformer.weights_per_vertex > 0) {
      DeformerSpec full = scene.deformer;
      full.kind = DeformerKind::shell;
      full.weights_per_vertex = 0;
      auto all = make_deformer(
          full,
          {scene, mesh, loaded->topology, &*loaded->surface, &bound->binding, subdivide > 0 ? &loaded->mesh : nullptr},
          threads);
      if (!all) return report_error(all.error());
      double sum = 0.0, worst = 0.0, moved = 0.0;
      size_t count = 0;
      for (size_t f = 0; f < std::min<size_t>(poses.size(), 60); ++f) {
        deformer->deform(poses[f]);
        (*all)->deform(poses[f]);
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
          const double error = glm::distance(deformer->positions()[v], (*all)->positions()[v]);
          sum += error;
          worst = std::max(worst, error);
          moved += glm::distance((*all)->positions()[v], mesh.positions[v]);
          ++count;
        }
      }
      result[name]["truncation_error_mean"] = sum / static_cast<double>(count);
      result[name]["truncation_error_max"] = worst;
      result[name]["mean_displacement"] = moved / static_cast<double>(count);
      lines.push_back(
          fmt::format("shell: {} weights per vertex against all: mean {:.3g}, largest {:.3g} scene units (mean "
                      "displacement {:.3g})",
                      scene.deformer.weights_per_vertex, sum / static_cast<double>(count), worst,
                      moved / static_cast<double>(count)));
    }
  }
  if (json) {
    fmt::print("{}", report_text("bench", result));
  } else {
    fmt::print("{} vertices, {} markers: bind {:.1f} ms; median of {} frames\n", mesh.positions.size(),
               loaded->topology.markers.size(), median(bind_times), frames);
    for (const auto& line : lines) fmt::print("  {}\n", line);
  }
  return ok;
}

int make_default_command(const std::vector<std::string>& words) {
  std::string folder;
  CommandLine command_line("make-default",
                           "Write the embedded default scene (procedural head, marker template, boundaries) into DIR.");
  command_line.positional("DIR", folder, "the folder to write into (created)");
  if (auto exit = command_line.parse(words)) return *exit;
  if (auto written = write_default_scenes(folder); !written) return report_error(written.error());
  fmt::print("wrote {}/default.json, default_mirrored.json and default_head.obj\n", folder);
  return ok;
}

// Every mouth and eye loop of the scene without an opening in the mesh is cut open (the scene's mesh
// replaced by the cut one, saved beside it), and the scene saved (in place, or to --out).
int cut_openings_command(const std::vector<std::string>& words) {
  std::string scene;
  std::optional<std::string> out_path;
  CommandLine command_line(
      "cut-openings",
      "Cut open every mouth and eye loop that has no opening in the mesh; the cut mesh is written as "
      "MESH_open.obj beside it and the scene, using it, saved in place or to --out.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--out", out_path, "save the scene here instead of in place").value_name("SCENE.json");
  if (auto exit = command_line.parse(words)) return *exit;
  auto session = StudioSession::open(scene);
  if (!session) return report_error(session.error());
  StudioSession& s = **session;
  s.update();
  if (s.marker_error()) return report_error(*s.marker_error());
  int cut = 0;
  // Checked before any cut (a cut changes the mesh, and with it the session's checks).
  const std::vector<OpeningCheck> checks = s.opening_checks();
  for (const auto& opening : checks) {
    if (opening.open) {
      fmt::print("boundary '{}': the mesh is open inside\n", opening.boundary);
      continue;
    }
    auto ran = s.run({"cut_opening", nlohmann::json({{"boundary", opening.boundary}}).dump()});
    if (!ran) return report_error(ran.error());
    fmt::print("{}\n", *ran);
    ++cut;
  }
  std::string out = out_path ? *out_path : s.scene().path.string();
  if (cut == 0 && !out_path) {
    fmt::print("nothing to cut: every mouth and eye loop has its opening\n");
    return ok;
  }
  if (auto saved = s.save(out); !saved) return report_error(saved.error());
  fmt::print("wrote {} (mesh {})\n", out, s.scene().mesh);
  return ok;
}

}  // namespace

std::vector<CliCommand> app_commands() {
  return {
      {"topology",
       "  topology SCENE [--out control.obj] [--picture FILE.png|.svg] [--report FILE.json]\n"
       "      Place the scene's markers, fit the projection, build the control topology and report it.\n"
       "      --out writes the control polyhedron (markers in scene order, then inserted points);\n"
       "      --picture draws the 2-D domain; --report writes the figures as JSON.\n",
       topology_command},
      {"surface",
       "  surface SCENE [--obj surface.obj] [--subdivisions N] [--report FILE.json]\n"
       "      Build the control surface (cubic Bézier micro-patches over the control topology) and report its\n"
       "      G1 defect: the largest normal-angle jump sampled along the macro-edges and inside macro-patches.\n"
       "      --obj writes it tessellated (N subdivisions per micro-patch edge, default 6) with normals.\n",
       surface_command},
      {"bind",
       "  bind SCENE [--report report.json] [--colored FILE.ply] [--picture FILE.png] [--medial FILE.ply]\n"
       "      Bind every vertex of the scene's region to the control surface and report how: counts per\n"
       "      status (bound, outside the coverage, singular, rigid), the singular and outside vertices, folds.\n"
       "      --colored writes the mesh with the status and |h| as vertex colours, --picture a front view of it;\n"
       "      --medial writes the medial-surface approximation (Voronoi poles of a dense sampling of S).\n",
       bind_command},
      {"bake",
       "  bake SCENE --out DIR [--format obj|ply|pc2|mdd|usda|glb] [--frames A:B] [--take FILE]\n"
       "       [--names FILE.json] [--deformer bids|shell|rbf] [--examples on|off] [--weights FILE.csv]\n"
       "      Play the scene's take (or --take, another of its marker set) through the deformer:\n"
       "      DIR/frame_NNNN.obj (or .ply) per frame, with the input mesh's vertex count and order, faces and\n"
       "      UVs, one point cache DIR/take.pc2, .mdd or .usda, or DIR/take.glb (the take as morph targets).\n",
       bake_command},
      {"bench",
       "  bench SCENE [--threads N] [--frames N] [--subdivide K] [--deformer bids|shell|rbf] [--json]\n"
       "      Time binding (median of 3) and per-frame deformation (median over N frames of the scene's take)\n"
       "      with N threads (0: all); --subdivide splits every mesh triangle in four K times first.\n",
       bench_command},
      {"cut-openings",
       "  cut-openings SCENE [--out SCENE.json]\n"
       "      Cut open every mouth and eye loop that has no opening in the mesh (a closed mouth): the mesh is\n"
       "      split from corner to corner through the loop and written as MESH_open.obj beside it (its\n"
       "      vertices first, in order, the cut's copies appended); the scene, using it, saved in place or to --out.\n",
       cut_openings_command},
      {"make-default",
       "  make-default DIR\n"
       "      Write the embedded default scene (procedural head, marker template, boundaries) into DIR.\n",
       make_default_command}};
}

namespace {

std::string usage_text(const std::vector<CliCommand>& commands) {
  std::string text = "usage: facewarp <command> [options]\n\ncommands:\n";
  for (const auto& command : commands) text += command.usage;
  text += "  help, --help\n      Show this text; 'facewarp COMMAND --help' shows a command's options.\n";
  text += "  version, --version\n      Show the version of facewarp.\n";
  return text;
}

std::string version_text() {
  std::string commit = FACEWARP_GIT_COMMIT;
  return fmt::format("facewarp {}{}\n", FACEWARP_VERSION, commit.empty() ? "" : " (" + commit + ")");
}

}  // namespace

int run_cli(const std::vector<std::string>& arguments, const std::vector<CliCommand>& commands) {
  if (arguments.empty() || arguments[0] == "help" || arguments[0] == "--help" || arguments[0] == "-h") {
    fmt::print(arguments.empty() ? stderr : stdout, "{}", usage_text(commands));
    return arguments.empty() ? usage_error : ok;
  }
  if (arguments[0] == "version" || arguments[0] == "--version") {
    fmt::print("{}", version_text());
    return ok;
  }
  // A two-word name ("wrinkles compare") takes precedence over its first word.
  size_t words = 1;
  auto command = commands.end();
  if (arguments.size() > 1) {
    const std::string two = arguments[0] + " " + arguments[1];
    command = std::find_if(commands.begin(), commands.end(), [&](const CliCommand& c) { return c.name == two; });
    if (command != commands.end()) words = 2;
  }
  if (command == commands.end())
    command =
        std::find_if(commands.begin(), commands.end(), [&](const CliCommand& c) { return c.name == arguments[0]; });
  std::vector<std::string> rest(arguments.begin() + static_cast<std::ptrdiff_t>(words), arguments.end());
  // A group of two-word commands ("mocap info", "mocap convert"): without a known second word, its
  // commands' help (asked for, or after an unknown word).
  std::string group;
  for (const auto& c : commands)
    if (c.name.starts_with(arguments[0] + " ")) group += c.usage;
  if (command == commands.end() && !group.empty()) {
    const bool asked = arguments.size() > 1 && (arguments[1] == "--help" || arguments[1] == "-h");
    if (!asked)
      fmt::print(stderr, "facewarp: {}\n\n",
                 arguments.size() > 1 ? fmt::format("unknown command '{} {}'", arguments[0], arguments[1])
                                      : fmt::format("'{}' needs a command", arguments[0]));
    fmt::print(asked ? stdout : stderr, "usage:\n{}", group);
    return asked ? ok : usage_error;
  }
  if (command == commands.end()) {
    fmt::print(stderr, "facewarp: unknown command '{}'\n\n{}", arguments[0], usage_text(commands));
    return usage_error;
  }
  try {
    return command->run(rest);
  } catch (const std::exception& e) {
    fmt::print(stderr, "facewarp: internal error: {}\n", e.what());
    return failed;
  }
}

}  // namespace facewarp
