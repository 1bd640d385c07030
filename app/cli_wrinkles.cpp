// facewarp strain, normals and wrinkles: the commands of the wrinkle tier (Sect. 3).
#include "app/cli_wrinkles.h"

#include <algorithm>
#include <charconv>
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

// What `wrinkles fit` cross-validates when --regularisation or --window is not given.
const std::vector<double> regularisation_grid = {0.3, 1.0, 3.0, 10.0, 30.0, 100.0};
const std::vector<int> window_grid = {0, 1, 2, 4};
// Texels of the training data the cross-validation and Eq. 9 score (every k-th masked texel).
constexpr size_t scored_texels = 4000;

// "L,M,N": the wrinkle polynomial's degrees in ss, tt and st, each from 1, within max_wrinkle_terms.
std::optional<WrinkleDegrees> parse_degrees(const std::string& text) {
  auto parts = split_list(text);
  if (parts.size() != 3) return std::nullopt;
  WrinkleDegrees degrees;
  int* fields[3] = {&degrees.ss, &degrees.tt, &degrees.st};
  for (int k = 0; k < 3; ++k) {
    const std::string& part = parts[static_cast<size_t>(k)];
    auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), *fields[k]);
    if (error != std::errc() || end != part.data() + part.size()) return std::nullopt;
  }
  if (std::min({degrees.ss, degrees.tt, degrees.st}) < 1 || degrees.terms() > max_wrinkle_terms) return std::nullopt;
  return degrees;
}

// --size N: a square texture's side.
void texture_size_option(CommandLine& command_line, int& size) {
  command_line.option("--size", size, "the texture's side in texels").range(8, 16384);
}

int strain_command(const std::vector<std::string>& words) {
  std::string scene, out_path;
  int frame = 0, size = 1024;
  DeformerOption deformer_choice;
  CommandLine command_line("strain",
                           "Strain maps of frame N (1 = the take's first) in the mesh's UV space: strain_ss.exr, "
                           "strain_tt.exr, strain_st.exr (float) and compression.png (|largest compression|, 0..0.2).");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--frame", frame, "the take's frame, 1 = its first").required().value_name("N");
  command_line.option("--out", out_path, "the output folder (created)").required().value_name("DIR");
  texture_size_option(command_line, size);
  deformer_option(command_line, deformer_choice);
  if (auto exit = command_line.parse(words)) return *exit;
  auto pipeline = pipeline_or_report(scene, Stage::binding);
  if (!pipeline) return failed;
  auto animation = load_scene_animation(pipeline->scene, pipeline->topology.markers.positions);
  if (!animation) return report_error(animation.error());
  if (frame < 1 || frame > animation->frame_count())
    return report_error(Error{fmt::format("{}: frame '{}' is not in the take's frames 1..{}",
                                          pipeline->scene.path.string(), frame, animation->frame_count())});
  WrinkleSpace space = make_wrinkle_space(*pipeline, size);
  auto warp = make_wrinkle_warp(*pipeline, deformer_choice.apply(pipeline->scene.deformer));
  if (!warp) return report_error(warp.error());
  if (!warp->strain_warning.empty()) fmt::print(stderr, "facewarp: warning: {}\n", warp->strain_warning);
  PoseBake pose = bake_pose(space, *warp, animation->take.frames[frame - 1]);
  std::filesystem::path out = out_path;
  if (auto saved = save_strain_maps(out, space, pose); !saved) return report_error(saved.error());
  double largest = 0.0;
  for (const auto& s : pose.vertex_strain)
    largest = std::max(largest, -(0.5 * (s.ss + s.tt) - std::hypot(0.5 * (s.ss - s.tt), 0.5 * s.st)));
  fmt::print("frame {}: strain maps {}² in {} ({} UVs), largest compression {:.3f}\n", frame, size, out.string(),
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
  std::vector<std::string> images;
  std::string lights_path, out_path;
  std::optional<std::string> intensities_path, mask_path;
  PhotometricOptions options;
  CommandLine command_line("normals",
                           "Lambertian photometric stereo: normal.png (RGB = (n+1)/2; x right, y up, z to the camera), "
                           "albedo.png and their float versions (.exr) in DIR.");
  command_line.option("--images", images, "the photographs, one per light (every word up to the next option)")
      .required()
      .value_name("IMAGE...");
  command_line.option("--lights", lights_path, "one 'x y z' line per image: the light's direction")
      .required()
      .value_name("FILE");
  command_line.option("--intensities", intensities_path, "one 'r g b' line per image: the light's intensity")
      .value_name("FILE");
  command_line.option("--mask", mask_path, "the pixels to solve (white)").value_name("FILE");
  command_line.option("--out", out_path, "the output folder (created)").required().value_name("DIR");
  command_line.option("--shadow", options.shadow_fraction,
                      "a sample below this share of the pixel's brightest is a shadow, left out");
  command_line.option("--saturation", options.saturation,
                      "a sample with a channel at this share of full scale is saturated, left out");
  if (auto exit = command_line.parse(words)) return *exit;
  PhotometricInput input;
  for (const auto& path : images) {
    auto image = load_rgb_image(path);
    if (!image) return report_error(image.error());
    if (!input.images.empty() && (image->width != input.images[0].width || image->height != input.images[0].height))
      return report_error(Error{fmt::format("{}: {}×{}, {} is {}×{}", path, image->width, image->height, images[0],
                                            input.images[0].width, input.images[0].height)});
    input.images.push_back(std::move(*image));
  }
  auto lights = read_triples(lights_path, images.size());
  if (!lights) return report_error(lights.error());
  input.light_directions = *lights;
  if (intensities_path) {
    auto intensities = read_triples(*intensities_path, images.size());
    if (!intensities) return report_error(intensities.error());
    input.light_intensities = *intensities;
  }
  const int width = input.images[0].width, height = input.images[0].height;
  if (mask_path) {
    auto mask = load_mask(*mask_path, width, height);
    if (!mask) return report_error(mask.error());
    input.mask = *mask;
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
  std::filesystem::path out = out_path;
  for (auto saved :
       {save_png(out / "normal.png", width, height, 3, normal_bytes), save_float_image(out / "normal.exr", normal),
        save_png(out / "albedo.png", width, height, 3, albedo_bytes), save_float_image(out / "albedo.exr", albedo)})
    if (!saved) return report_error(saved.error());
  fmt::print("{} images, {}×{}: {} pixels solved; wrote normal.png, normal.exr, albedo.png, albedo.exr in {}\n",
             images.size(), width, height, solved, out.string());
  return ok;
}

int poses_command(const std::vector<std::string>& words) {
  std::string scene, expressions, out;
  int size = 512;
  CommandLine command_line(
      "wrinkles poses",
      "Training poses from expression meshes: markers and tangent-space normal maps relative to the warp "
      "of the scene's deformer (poses.json, one EXR per pose).");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--expressions", expressions, "the expression meshes (.obj or .obj.gz)")
      .required()
      .value_name("DIR");
  command_line.option("--out", out, "the output folder (created)").required().value_name("DIR");
  texture_size_option(command_line, size);
  if (auto exit = command_line.parse(words)) return *exit;
  auto pipeline = pipeline_or_report(scene, Stage::binding);
  if (!pipeline) return failed;
  Progress progress("expression pose");
  auto set =
      make_expression_poses(*pipeline, expressions, out, size, [&](int done, int total) { progress(done, total); });
  if (!set) return report_error(set.error());
  for (const auto& warning : set->warnings) fmt::print(stderr, "facewarp: warning: {}\n", warning);
  fmt::print("{} poses, normal maps {}² in {}\n", set->poses.size(), size, out);
  return ok;
}

Expected<PoseBake> bake_set_pose(const WrinkleSpace& space, WrinkleWarp& warp, const std::filesystem::path& folder,
                                 const WrinklePose& pose, std::vector<glm::vec3>& target) {
  auto image = load_float_image(folder / pose.normal_map);
  if (!image) return image.error();
  if (image->width != space.coverage.width || image->height != space.coverage.height || image->channels != 3)
    return Error{
        fmt::format("{}: expected a {}² three-channel map", (folder / pose.normal_map).string(), space.coverage.width)};
  target.resize(static_cast<size_t>(image->width) * image->height);
  for (size_t i = 0; i < target.size(); ++i)
    target[i] = {image->values[3 * i], image->values[3 * i + 1], image->values[3 * i + 2]};
  return bake_pose(space, warp, pose.markers);
}

int fit_command(const std::vector<std::string>& words) {
  std::string scene, poses_file, out_path, hold_out;
  WrinkleFitOptions options;
  std::optional<double> regularisation;
  std::optional<int> window;
  int max_degree = 3;
  std::optional<WrinkleDegrees> fixed;
  CommandLine command_line(
      "wrinkles fit", "Fit the wrinkle model to training poses: coefficient textures, degree table, held-out errors.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--poses", poses_file, "the training poses ('wrinkles poses')")
      .required()
      .value_name("poses.json");
  command_line.option("--out", out_path, "the output folder (created)").required().value_name("DIR");
  command_line.option("--hold-out", hold_out, "poses left out of the fit and scored").value_name("NAME,...");
  command_line
      .option(
          "--degrees", [&](const std::string& text) { fixed = parse_degrees(text); },
          "the polynomial's degrees in ss, tt, st (default: chosen per texel up to --max-degree)", "L,M,N")
      .check([](const std::string& text) {
        return parse_degrees(text)
                   ? std::string()
                   : fmt::format("'{}' is not three degrees from 1 with at most {} terms", text, max_wrinkle_terms);
      });
  command_line.option("--max-degree", max_degree, "the largest degree tried").range(1, 6);
  command_line
      .option("--regularisation", regularisation,
              "ridge weight, relative to the normal equations' mean diagonal (default: cross-validated)")
      .range(0.0, 1e300);
  command_line.option("--window", window, "pool the texels this many texels away (default: cross-validated)")
      .range(0, 1 << 20);
  command_line
      .option("--fade", options.fade,
              "fade the model to nothing this many strain-box widths beyond the training strains (0: unguarded, "
              "the report's model)")
      .range(0.0, 1e6);
  command_line
      .option("--min-strain-range", options.min_strain_range,
              "texels whose training strains vary less than this get no model")
      .range(0.0, 10.0);
  bool uncalibrated = false;
  command_line.flag("--no-calibration", uncalibrated,
                    "keep each texel's fit as it is (default: scaled by how well it predicted left-out poses)");
  command_line
      .option("--calibration-window", options.calibration_window,
              "pool the calibration over the texels this many texels away")
      .range(0, 1 << 20);
  command_line
      .option("--calibration-tolerance", options.calibration_tolerance,
              "how much worse (a share of its squared tilt) the calibration lets a left-out pose get")
      .range(0.0, 1e6);
  command_line.option("--threads", options.threads, "worker threads (0: all)").range(0, 4096);
  if (auto exit = command_line.parse(words)) return *exit;
  options.calibrate = !uncalibrated;
  const std::filesystem::path poses_path = poses_file, out = out_path;
  auto set = load_pose_set(poses_path);
  if (!set) return report_error(set.error());
  auto pipeline = pipeline_or_report(scene, Stage::binding);
  if (!pipeline) return failed;
  if (set->marker_names != pipeline->topology.markers.names)
    return report_error(Error{
        fmt::format("{}: its markers are not the scene's ({})", poses_path.string(), pipeline->scene.path.string())});
  std::set<std::string> held_out;
  for (const auto& name : split_list(hold_out)) {
    if (std::none_of(set->poses.begin(), set->poses.end(), [&](const WrinklePose& p) { return p.name == name; }))
      return report_error(Error{fmt::format("{}: no pose named '{}'", poses_path.string(), name)});
    held_out.insert(name);
  }
  std::vector<const WrinklePose*> training, validation;
  for (const auto& pose : set->poses) (held_out.count(pose.name) ? validation : training).push_back(&pose);
  if (training.empty()) return report_error(Error{fmt::format("{}: no poses left to fit", poses_path.string())});

  WrinkleSpace space = make_wrinkle_space(*pipeline, set->size);
  auto made = make_wrinkle_warp(*pipeline);
  if (!made) return report_error(made.error());
  WrinkleWarp& warp = *made;
  if (!warp.strain_warning.empty()) fmt::print(stderr, "facewarp: warning: {}\n", warp.strain_warning);
  const std::filesystem::path folder = poses_path.parent_path();
  WrinkleTrainingSet data(set->size, set->size, static_cast<int>(training.size()));
  data.mask = space.scored;
  std::vector<glm::vec3> target;
  Progress progress("training pose");
  for (size_t p = 0; p < training.size(); ++p) {
    auto pose = bake_set_pose(space, warp, folder, *training[p], target);
    if (!pose) return report_error(pose.error());
    for (size_t texel = 0; texel < data.texels(); ++texel)
      data.set(texel, static_cast<int>(p),
               {pose->strain[3 * texel], pose->strain[3 * texel + 1], pose->strain[3 * texel + 2]},
               {target[texel].x, target[texel].y});
    progress(static_cast<int>(p + 1), static_cast<int>(training.size()));
  }
  std::vector<std::string> training_names;
  for (const auto* pose : training) training_names.push_back(pose->name);
  const size_t masked = static_cast<size_t>(std::count(data.mask.begin(), data.mask.end(), 1));
  const size_t stride = std::max<size_t>(1, masked / scored_texels);
  const bool cross_validated = !regularisation || !window;
  RegularisationSelection regularisation_table;
  // The ridge weight and the window by leave-one-pose-out (over what was not given), at the degrees
  // given or, before Eq. 9 chooses them, at {1, 1, 1}; again if Eq. 9 chooses others.
  auto cross_validate = [&] {
    if (!cross_validated) return;
    std::vector<double> weights = regularisation ? std::vector<double>{*regularisation} : regularisation_grid;
    std::vector<int> windows = window ? std::vector<int>{*window} : window_grid;
    regularisation_table = select_regularisation(data, weights, windows, options, stride, training_names);
    options.regularisation = regularisation_table.regularisation;
    options.window = regularisation_table.window;
  };
  if (regularisation) options.regularisation = *regularisation;
  if (window) options.window = *window;
  options.degrees = fixed ? *fixed : WrinkleDegrees{};
  cross_validate();
  DegreeSelection selection;
  if (!fixed) {
    selection = select_wrinkle_degrees(data, max_degree, options, stride);
    if (!(selection.chosen == options.degrees)) {
      options.degrees = selection.chosen;
      cross_validate();
    }
    if (auto saved = save_degree_table(out / "degrees.csv", out / "degrees.png", selection); !saved)
      return report_error(saved.error());
  }
  if (cross_validated) {
    if (auto saved = save_regularisation_table(out / "regularisation.csv", regularisation_table); !saved)
      return report_error(saved.error());
    fmt::print("cross-validated (leave one pose out, {} texels): regularisation {:g}, window {}\n",
               (masked + stride - 1) / stride, options.regularisation, options.window);
  }
  auto start = std::chrono::steady_clock::now();
  WrinkleModel model = fit_wrinkle_model(data, options);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const size_t modelled = model.modelled_texels();
  nlohmann::json fit = {
      {"poses", poses_path.string()},
      {"uvs", set->projected_uvs ? "projection" : "mesh"},
      {"training_poses", training_names},
      {"held_out", std::vector<std::string>(held_out.begin(), held_out.end())},
      {"regularisation", options.regularisation},
      {"window", options.window},
      {"chosen_by", cross_validated ? "leave-one-pose-out cross-validation" : "given"},
      {"fade", options.fade},
      {"min_strain_range", options.min_strain_range},
      {"calibration_window", options.fade > 0.0 && options.calibrate ? options.calibration_window : -1},
      {"texels", masked},
      {"modelled_texels", modelled},
      {"training_ratio", error_variance_ratio(model, data, {})},
      {"seconds", seconds}};
  if (auto saved = save_wrinkle_model(out, model, fit); !saved) return report_error(saved.error());
  fmt::print("degrees {{{}, {}, {}}}, {} training poses, fit in {:.2f} s, training error/variance {:.3f}\n",
             options.degrees.ss, options.degrees.tt, options.degrees.st, training.size(), seconds,
             fit["training_ratio"].get<double>());
  if (options.fade > 0.0)
    fmt::print("{} of {} texels modelled; {} strain too little in training (under {:g}) and get no model\n", modelled,
               masked, masked - std::min(masked, modelled), options.min_strain_range);

  // Held-out poses: angle errors, and pictures.
  std::string table =
      "| expression | warp only (°) | warp + wrinkles (°) | detail texels | detail: warp only (°) | detail: warp + "
      "wrinkles (°) |\n|---|---|---|---|---|---|\n";
  nlohmann::json scores = nlohmann::json::array();
  for (const auto* held : validation) {
    auto pose = bake_set_pose(space, warp, folder, *held, target);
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
    const nlohmann::ordered_json evaluation = {
        {"format", "facewarp-wrinkle-evaluation"}, {"version", 1}, {"poses", scores}};
    if (auto saved = write_file_atomically(out / "evaluation.json", evaluation.dump(2) + "\n"); !saved)
      return report_error(saved.error());
  }
  return ok;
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
          {"wrinkles poses",
           "  wrinkles poses SCENE --expressions DIR --out DIR [--size 512]\n"
           "      Training poses from expression meshes: markers and tangent-space normal maps relative\n"
           "      to the warp of the scene's deformer (poses.json, one EXR per pose).\n",
           poses_command},
          {"wrinkles fit",
           "  wrinkles fit SCENE --poses FILE --out DIR [--hold-out NAME,...] [--degrees L,M,N]\n"
           "      [--max-degree 3] [--regularisation W] [--window N] [--fade 1] [--min-strain-range 0.01]\n"
           "      [--no-calibration] [--calibration-window 4] [--calibration-tolerance 0.1] [--threads N]\n"
           "      Fits the wrinkle model: coefficient textures, degree table, held-out errors.\n",
           fit_command}};
}

}  // namespace facewarp
