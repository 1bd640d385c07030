// facewarp strain, normals and wrinkles: the commands of the wrinkle tier (Sect. 3).
#include "app/cli_wrinkles.h"

#include <algorithm>
#include <chrono>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/cli_support.h"
#include "app/image_files.h"
#include "app/scene_animation.h"
#include "app/scene_deformer.h"
#include "app/scene_wrinkles.h"
#include "geometry/file_io.h"
#include "geometry/photometric_stereo.h"

namespace facewarp {
namespace {

using namespace cli;

// Chosen on the ICT expressions (docs/ACCURACY.md): per-texel fits from a few tens of poses need a
// strong ridge to predict poses they were not fitted to; pooling neighbours made no difference there.
constexpr double default_regularisation = 3.0;
constexpr int default_window = 0;

std::optional<int> parse_size(const Arguments& arguments, int fallback) {
  if (!arguments.has("size")) return fallback;
  try {
    int size = std::stoi(arguments.options.at("size"));
    if (size >= 8 && size <= 16384) return size;
  } catch (const std::exception&) {
  }
  fmt::print(stderr, "facewarp: --size needs a texture size from 8 to 16384\n");
  return std::nullopt;
}

int strain_command(const std::vector<std::string>& words) {
  const char* usage = "usage: facewarp strain SCENE --frame N --out DIR [--size 1024] [--deformer bids|shell|rbf]\n";
  auto arguments = parse_arguments(words, {"frame", "out", "size", "deformer"});
  if (!arguments) return usage_error;
  if (arguments->positional.size() != 1 || !arguments->has("frame") || !arguments->has("out")) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  auto size = parse_size(*arguments, 1024);
  if (!size) return usage_error;
  DeformerOption deformer_choice = deformer_option(*arguments);
  if (!deformer_choice.ok) return usage_error;
  auto pipeline = pipeline_or_report(arguments->positional[0], Stage::binding);
  if (!pipeline) return failed;
  auto animation = load_scene_animation(pipeline->scene, pipeline->topology.markers.positions);
  if (!animation) return report_error(animation.error());
  int frame = 0;
  try {
    frame = std::stoi(arguments->options["frame"]);
  } catch (const std::exception&) {
  }
  if (frame < 1 || frame > animation->frame_count())
    return report_error(
        Error{fmt::format("{}: frame '{}' is not in the take's frames 1..{}", pipeline->scene.path.string(),
                          arguments->options["frame"], animation->frame_count())});
  WrinkleSpace space = make_wrinkle_space(*pipeline, *size);
  auto deformer = make_scene_deformer(*pipeline, deformer_choice.apply(pipeline->scene.deformer));
  if (!deformer) return report_error(deformer.error());
  PoseBake pose = bake_pose(space, **deformer, animation->take.frames[frame - 1]);
  std::filesystem::path out = arguments->options["out"];
  if (auto saved = save_strain_maps(out, space, pose); !saved) return report_error(saved.error());
  double largest = 0.0;
  for (const auto& s : pose.vertex_strain)
    largest = std::max(largest, -(0.5 * (s.ss + s.tt) - std::hypot(0.5 * (s.ss - s.tt), 0.5 * s.st)));
  fmt::print("frame {}: strain maps {}² in {} ({} UVs), largest compression {:.3f}\n", frame, *size, out.string(),
             space.projected_uvs ? "projection" : "mesh", largest);
  return ok;
}

// One line of numbers per entry; a first line holding only the entry count is skipped (as in the UW
// sets' lights.txt). Errors name the file and line.
Expected<std::vector<glm::dvec3>> read_triples(const std::filesystem::path& path, size_t expected) {
  auto text = read_file(path);
  if (!text) return text.error();
  std::vector<glm::dvec3> values;
  std::istringstream lines(*text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    std::vector<double> numbers;
    std::string field;
    while (fields >> field) {
      try {
        size_t used = 0;
        numbers.push_back(std::stod(field, &used));
        if (used != field.size()) throw std::invalid_argument(field);
      } catch (const std::exception&) {
        return Error{fmt::format("{}:{}: '{}' is not a number", path.string(), number, field)};
      }
    }
    if (values.empty() && numbers.size() == 1 && numbers[0] == static_cast<double>(expected)) continue;
    if (numbers.size() != 3)
      return Error{fmt::format("{}:{}: expected three numbers, found {}", path.string(), number, numbers.size())};
    values.push_back({numbers[0], numbers[1], numbers[2]});
  }
  if (values.size() != expected)
    return Error{fmt::format("{}: {} lines for {} images", path.string(), values.size(), expected)};
  return values;
}

int normals_command(const std::vector<std::string>& words) {
  const char* usage =
      "usage: facewarp normals --images IMAGE... --lights FILE [--intensities FILE] [--mask FILE] --out DIR\n";
  // --images takes every word up to the next option.
  std::vector<std::string> images, rest;
  for (size_t i = 0; i < words.size(); ++i) {
    if (words[i] == "--images") {
      while (i + 1 < words.size() && !words[i + 1].starts_with("--")) images.push_back(words[++i]);
      continue;
    }
    rest.push_back(words[i]);
  }
  auto arguments = parse_arguments(rest, {"lights", "intensities", "mask", "out", "shadow", "saturation"});
  if (!arguments) return usage_error;
  if (!arguments->positional.empty() || images.empty() || !arguments->has("lights") || !arguments->has("out")) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  PhotometricInput input;
  for (const auto& path : images) {
    auto image = load_rgb_image(path);
    if (!image) return report_error(image.error());
    if (!input.images.empty() && (image->width != input.images[0].width || image->height != input.images[0].height))
      return report_error(Error{fmt::format("{}: {}×{}, {} is {}×{}", path, image->width, image->height, images[0],
                                            input.images[0].width, input.images[0].height)});
    input.images.push_back(std::move(*image));
  }
  auto lights = read_triples(arguments->options["lights"], images.size());
  if (!lights) return report_error(lights.error());
  input.light_directions = *lights;
  if (arguments->has("intensities")) {
    auto intensities = read_triples(arguments->options["intensities"], images.size());
    if (!intensities) return report_error(intensities.error());
    input.light_intensities = *intensities;
  }
  const int width = input.images[0].width, height = input.images[0].height;
  if (arguments->has("mask")) {
    auto mask = load_mask(arguments->options["mask"], width, height);
    if (!mask) return report_error(mask.error());
    input.mask = *mask;
  }
  PhotometricOptions options;
  try {
    if (arguments->has("shadow")) options.shadow_fraction = std::stod(arguments->options["shadow"]);
    if (arguments->has("saturation")) options.saturation = std::stod(arguments->options["saturation"]);
  } catch (const std::exception&) {
    fmt::print(stderr, "facewarp: --shadow and --saturation take numbers\n");
    return usage_error;
  }
  auto result = photometric_stereo(input, options);
  if (!result) return report_error(result.error());
  const size_t pixels = result->normals.size();
  FloatImage normal{width, height, 3, std::vector<float>(3 * pixels)},
      albedo{width, height, 3, std::vector<float>(3 * pixels)};
  std::vector<unsigned char> normal_bytes(3 * pixels, 0), albedo_bytes(3 * pixels, 0);
  float brightest = 0.0f;
  for (const auto& a : result->albedo) brightest = std::max({brightest, a.x, a.y, a.z});
  size_t solved = 0;
  for (size_t i = 0; i < pixels; ++i) {
    solved += result->solved[i];
    for (int k = 0; k < 3; ++k) {
      normal.values[3 * i + k] = result->normals[i][k];
      albedo.values[3 * i + k] = result->albedo[i][k];
      if (!result->solved[i]) continue;
      normal_bytes[3 * i + k] = static_cast<unsigned char>(std::lround(127.5 * (result->normals[i][k] + 1.0)));
      albedo_bytes[3 * i + k] = static_cast<unsigned char>(
          std::lround(255.0 * std::clamp(result->albedo[i][k] / std::max(brightest, 1e-12f), 0.0f, 1.0f)));
    }
  }
  std::filesystem::path out = arguments->options["out"];
  for (auto saved :
       {save_png(out / "normal.png", width, height, 3, normal_bytes), save_float_image(out / "normal.exr", normal),
        save_png(out / "albedo.png", width, height, 3, albedo_bytes), save_float_image(out / "albedo.exr", albedo)})
    if (!saved) return report_error(saved.error());
  fmt::print("{} images, {}×{}: {} pixels solved; wrote normal.png, normal.exr, albedo.png, albedo.exr in {}\n",
             images.size(), width, height, solved, out.string());
  return ok;
}

int poses_command(const std::vector<std::string>& words) {
  const char* usage = "usage: facewarp wrinkles poses SCENE --expressions DIR --out DIR [--size 512]\n";
  auto arguments = parse_arguments(words, {"expressions", "out", "size"});
  if (!arguments) return usage_error;
  if (arguments->positional.size() != 1 || !arguments->has("expressions") || !arguments->has("out")) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  auto size = parse_size(*arguments, 512);
  if (!size) return usage_error;
  auto pipeline = pipeline_or_report(arguments->positional[0], Stage::binding);
  if (!pipeline) return failed;
  auto set = make_expression_poses(*pipeline, arguments->options["expressions"], arguments->options["out"], *size);
  if (!set) return report_error(set.error());
  fmt::print("{} poses, normal maps {}² in {}\n", set->poses.size(), *size, arguments->options["out"]);
  return ok;
}

Expected<PoseBake> bake_set_pose(const WrinkleSpace& space, MeshDeformer& deformer,
                                 const std::filesystem::path& folder, const WrinklePose& pose,
                                 std::vector<glm::vec3>& target) {
  auto image = load_float_image(folder / pose.normal_map);
  if (!image) return image.error();
  if (image->width != space.coverage.width || image->height != space.coverage.height || image->channels != 3)
    return Error{
        fmt::format("{}: expected a {}² three-channel map", (folder / pose.normal_map).string(), space.coverage.width)};
  target.resize(static_cast<size_t>(image->width) * image->height);
  for (size_t i = 0; i < target.size(); ++i)
    target[i] = {image->values[3 * i], image->values[3 * i + 1], image->values[3 * i + 2]};
  return bake_pose(space, deformer, pose.markers);
}

int fit_command(const std::vector<std::string>& words) {
  const char* usage =
      "usage: facewarp wrinkles fit SCENE --poses FILE --out DIR [--hold-out NAME,...] [--degrees L,M,N]\n"
      "       [--max-degree 3] [--regularisation 3] [--window 0] [--threads N]\n";
  auto arguments = parse_arguments(
      words, {"poses", "out", "hold-out", "degrees", "max-degree", "regularisation", "window", "threads"});
  if (!arguments) return usage_error;
  if (arguments->positional.size() != 1 || !arguments->has("poses") || !arguments->has("out")) {
    fmt::print(stderr, "{}", usage);
    return usage_error;
  }
  WrinkleFitOptions options;
  options.regularisation = default_regularisation;
  options.window = default_window;
  int max_degree = 3;
  std::optional<WrinkleDegrees> fixed;
  try {
    if (arguments->has("regularisation")) options.regularisation = std::stod(arguments->options["regularisation"]);
    if (arguments->has("window")) options.window = std::stoi(arguments->options["window"]);
    if (arguments->has("threads")) options.threads = std::stoi(arguments->options["threads"]);
    if (arguments->has("max-degree")) max_degree = std::stoi(arguments->options["max-degree"]);
    if (arguments->has("degrees")) {
      auto parts = split_list(arguments->options["degrees"]);
      if (parts.size() != 3) throw std::invalid_argument("degrees");
      fixed = WrinkleDegrees{std::stoi(parts[0]), std::stoi(parts[1]), std::stoi(parts[2])};
      if (std::min({fixed->ss, fixed->tt, fixed->st}) < 1 || fixed->terms() > max_wrinkle_terms)
        throw std::invalid_argument("degrees");
    }
  } catch (const std::exception&) {
    fmt::print(stderr, "facewarp: bad number in the options\n{}", usage);
    return usage_error;
  }
  if (max_degree < 1 || max_degree > 6 || options.window < 0 || options.regularisation < 0.0) {
    fmt::print(stderr, "facewarp: --max-degree must be 1..6, --window and --regularisation not negative\n");
    return usage_error;
  }
  const std::filesystem::path poses_path = arguments->options["poses"], out = arguments->options["out"];
  auto set = load_pose_set(poses_path);
  if (!set) return report_error(set.error());
  auto pipeline = pipeline_or_report(arguments->positional[0], Stage::binding);
  if (!pipeline) return failed;
  if (set->marker_names != pipeline->topology.markers.names)
    return report_error(Error{
        fmt::format("{}: its markers are not the scene's ({})", poses_path.string(), pipeline->scene.path.string())});
  std::set<std::string> held_out;
  for (const auto& name : split_list(arguments->options["hold-out"])) {
    if (std::none_of(set->poses.begin(), set->poses.end(), [&](const WrinklePose& p) { return p.name == name; }))
      return report_error(Error{fmt::format("{}: no pose named '{}'", poses_path.string(), name)});
    held_out.insert(name);
  }
  std::vector<const WrinklePose*> training, validation;
  for (const auto& pose : set->poses) (held_out.count(pose.name) ? validation : training).push_back(&pose);
  if (training.empty()) return report_error(Error{fmt::format("{}: no poses left to fit", poses_path.string())});

  WrinkleSpace space = make_wrinkle_space(*pipeline, set->size);
  auto made = make_scene_deformer(*pipeline);
  if (!made) return report_error(made.error());
  MeshDeformer& deformer = **made;
  const std::filesystem::path folder = poses_path.parent_path();
  WrinkleTrainingSet data(set->size, set->size, static_cast<int>(training.size()));
  data.mask = space.scored;
  std::vector<glm::vec3> target;
  for (size_t p = 0; p < training.size(); ++p) {
    auto pose = bake_set_pose(space, deformer, folder, *training[p], target);
    if (!pose) return report_error(pose.error());
    for (size_t texel = 0; texel < data.texels(); ++texel)
      data.set(texel, static_cast<int>(p),
               {pose->strain[3 * texel], pose->strain[3 * texel + 1], pose->strain[3 * texel + 2]},
               {target[texel].x, target[texel].y});
    fmt::print(stderr, "facewarp: training pose {}/{} {}\n", p + 1, training.size(), training[p]->name);
  }
  DegreeSelection selection;
  if (fixed) {
    options.degrees = *fixed;
  } else {
    size_t masked = static_cast<size_t>(std::count(data.mask.begin(), data.mask.end(), 1));
    selection = select_wrinkle_degrees(data, max_degree, options, std::max<size_t>(1, masked / 4000));
    options.degrees = selection.chosen;
    if (auto saved = save_degree_table(out / "degrees.csv", out / "degrees.png", selection); !saved)
      return report_error(saved.error());
  }
  auto start = std::chrono::steady_clock::now();
  WrinkleModel model = fit_wrinkle_model(data, options);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<std::string> training_names;
  for (const auto* pose : training) training_names.push_back(pose->name);
  nlohmann::json fit = {{"poses", poses_path.string()},
                        {"uvs", set->projected_uvs ? "projection" : "mesh"},
                        {"training_poses", training_names},
                        {"held_out", std::vector<std::string>(held_out.begin(), held_out.end())},
                        {"regularisation", options.regularisation},
                        {"window", options.window},
                        {"training_ratio", error_variance_ratio(model, data, {})},
                        {"seconds", seconds}};
  if (auto saved = save_wrinkle_model(out, model, fit); !saved) return report_error(saved.error());
  fmt::print("degrees {{{}, {}, {}}}, {} training poses, fit in {:.2f} s, training error/variance {:.3f}\n",
             options.degrees.ss, options.degrees.tt, options.degrees.st, training.size(), seconds,
             fit["training_ratio"].get<double>());

  // Held-out poses: angle errors, and pictures.
  std::string table =
      "| expression | warp only (°) | warp + wrinkles (°) | detail texels | detail: warp only (°) | detail: warp + "
      "wrinkles (°) |\n|---|---|---|---|---|---|\n";
  nlohmann::json scores = nlohmann::json::array();
  for (const auto* held : validation) {
    auto pose = bake_set_pose(space, deformer, folder, *held, target);
    if (!pose) return report_error(pose.error());
    PoseScore score = score_pose(held->name, space, *pose, model, target);
    table += fmt::format("| {} | {:.3f} | {:.3f} | {:.1f} % | {:.2f} | {:.2f} |\n", score.name, score.warp_degrees,
                         score.wrinkles_degrees, 100.0 * score.detail_share, score.warp_detail_degrees,
                         score.wrinkles_detail_degrees);
    scores.push_back({{"name", score.name},
                      {"warp_degrees", score.warp_degrees},
                      {"wrinkles_degrees", score.wrinkles_degrees},
                      {"detail_share", score.detail_share},
                      {"warp_detail_degrees", score.warp_detail_degrees},
                      {"wrinkles_detail_degrees", score.wrinkles_detail_degrees}});
    if (auto saved = save_comparison_picture(out / fmt::format("compare_{}.png", held->name), *pipeline, space, *pose,
                                             model, target);
        !saved)
      return report_error(saved.error());
    fmt::print("{}: warp only {:.3f}°, warp + wrinkles {:.3f}°; on the {:.1f} % detail texels {:.2f}° and {:.2f}°\n",
               score.name, score.warp_degrees, score.wrinkles_degrees, 100.0 * score.detail_share,
               score.warp_detail_degrees, score.wrinkles_detail_degrees);
  }
  if (!validation.empty()) {
    if (auto saved = write_file_atomically(out / "evaluation.md", table); !saved) return report_error(saved.error());
    if (auto saved = write_file_atomically(out / "evaluation.json", scores.dump(2) + "\n"); !saved)
      return report_error(saved.error());
  }
  return ok;
}

int wrinkles_command(const std::vector<std::string>& words) {
  if (!words.empty() && words[0] == "poses") return poses_command({words.begin() + 1, words.end()});
  if (!words.empty() && words[0] == "fit") return fit_command({words.begin() + 1, words.end()});
  fmt::print(stderr,
             "usage: facewarp wrinkles poses SCENE ... | facewarp wrinkles fit SCENE ... | "
             "facewarp wrinkles compare SCENE ...\n");
  return usage_error;
}

}  // namespace

std::vector<CliCommand> wrinkle_commands() {
  return {{"strain",
           "  strain SCENE --frame N --out DIR [--size 1024]\n"
           "      Strain maps of frame N (1 = the take's first) in the mesh's UV space: strain_ss.exr,\n"
           "      strain_tt.exr, strain_st.exr (float) and compression.png (|largest compression|, 0..0.2).\n",
           strain_command},
          {"normals",
           "  normals --images IMAGE... --lights FILE [--intensities FILE] [--mask FILE] --out DIR\n"
           "      Lambertian photometric stereo: normal.png (RGB = (n+1)/2; x right, y up, z to the camera),\n"
           "      albedo.png and their float versions (.exr). One 'x y z' (or 'r g b') line per image.\n",
           normals_command},
          {"wrinkles",
           "  wrinkles poses SCENE --expressions DIR --out DIR [--size 512]\n"
           "      Training poses from expression meshes: markers and tangent-space normal maps relative\n"
           "      to the BIDS warp (poses.json, one EXR per pose).\n"
           "  wrinkles fit SCENE --poses FILE --out DIR [--hold-out NAME,...] [--degrees L,M,N]\n"
           "      [--max-degree 3] [--regularisation 3] [--window 0]\n"
           "      Fits the wrinkle model: coefficient textures, degree table, held-out errors.\n",
           wrinkles_command}};
}

}  // namespace facewarp
