#include "cli/wrinkle_compare.h"

#include <cmath>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "app/cli_support.h"
#include "app/image_files.h"
#include "app/mesh_picture.h"
#include "app/scene_wrinkles.h"
#include "geometry/file_io.h"
#include "geometry/mesh_io.h"
#include "scene_gpu/gpu_scene.h"

namespace facewarp {
namespace {

using namespace cli;

constexpr double detail_degrees = 2.0;  // "detail" pixels: where the warp alone is off by more
constexpr double error_range = 5.0;     // degrees drawn red in the error maps

glm::dvec3 decoded_normal(const float* pixel) {
  return {2.0 * pixel[0] - 1.0, 2.0 * pixel[1] - 1.0, 2.0 * pixel[2] - 1.0};
}

double angle_degrees(const glm::dvec3& a, const glm::dvec3& b) {
  return glm::degrees(std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)));
}

// The renders of one expression: skin shading for the eye, and float passes for the numbers.
struct ExpressionRenders {
  RgbaImage truth, warp, wrinkles, compression;
  RgbaFloatImage truth_normals, warp_normals, wrinkle_normals, truth_uv, warp_uv;
};

class Comparer {
 public:
  Comparer(const ScenePipeline& pipeline, GpuScene& gpu, const WrinkleSpace& space, int width, int height)
      : pipeline_(pipeline), gpu_(gpu), space_(space) {
    settings_.width = width;
    settings_.height = height;
    // Framed on the scored skin (the face), from the scene's camera direction.
    settings_.camera = scene_camera(pipeline, static_cast<double>(width) / height);
    glm::dvec3 lo(1e300), hi(-1e300);
    for (size_t texel = 0; texel < space.scored.size(); ++texel)
      if (space.scored[texel])
        for (int corner : space.mesh.triangles[space.coverage.texels[texel].triangle])
          lo = glm::min(lo, space.mesh.positions[corner]), hi = glm::max(hi, space.mesh.positions[corner]);
    // The radius of the face's outline (not of its bounding box, whose depth would leave a margin).
    const glm::dvec3 extent = hi - lo;
    if (lo.x <= hi.x)
      settings_.camera.frame((lo + hi) / 2.0, 0.55 * std::max({extent.x, extent.y, extent.z}),
                             static_cast<double>(width) / height);
  }

  Expected<bool> make_targets() {
    auto skin = OffscreenTarget::create(settings_.width, settings_.height);
    if (!skin) return skin.error();
    skin_ = std::move(*skin);
    auto exact = OffscreenTarget::create(settings_.width, settings_.height, 1, true);
    if (!exact) return exact.error();
    exact_ = std::move(*exact);
    return true;
  }

  ExpressionRenders render(const Mesh& expression, std::span<const glm::dvec3> markers) {
    ExpressionRenders r;
    // Ground truth: the expression mesh itself, its own normals, through the same renderer.
    gpu_.deformer->upload_predeformed(expression.positions, vertex_normals(expression));
    r.truth = draw(Shading::skin, false);
    r.truth_normals = draw_exact(Shading::normals, false);
    r.truth_uv = draw_exact(Shading::texcoords, false);
    gpu_.deform(markers);
    r.warp = draw(Shading::skin, false);
    r.wrinkles = draw(Shading::skin, true);
    r.compression = draw(Shading::compression, false);
    r.warp_normals = draw_exact(Shading::normals, false);
    r.wrinkle_normals = draw_exact(Shading::normals, true);
    r.warp_uv = draw_exact(Shading::texcoords, false);
    return r;
  }

  // Whether a pixel of a texture-coordinate pass shows a scored texel (a triangle that follows S).
  bool scored(const RgbaFloatImage& uv, size_t pixel) const {
    const float* p = &uv.pixels[4 * pixel];
    if (p[0] < 0.0f) return false;  // background
    const int w = space_.coverage.width, h = space_.coverage.height;
    int x = std::clamp(static_cast<int>(std::floor(double{p[0]} * w)), 0, w - 1);
    int y = std::clamp(static_cast<int>(std::floor((1.0 - double{p[1]}) * h)), 0, h - 1);
    return space_.scored[static_cast<size_t>(y) * w + x] != 0;
  }

 private:
  RgbaImage draw(Shading shading, bool wrinkles) {
    RenderSettings s = settings_;
    s.shading = shading;
    s.wrinkles = wrinkles;
    skin_->bind();
    gpu_.renderer->draw(s);
    return skin_->read();
  }
  RgbaFloatImage draw_exact(Shading shading, bool wrinkles) {
    RenderSettings s = settings_;
    s.shading = shading;
    s.wrinkles = wrinkles;
    s.background = glm::vec3(-1.0f);  // marks the pixels no surface covers
    exact_->bind();
    gpu_.renderer->draw(s);
    return exact_->read_float();
  }

  const ScenePipeline& pipeline_;
  GpuScene& gpu_;
  const WrinkleSpace& space_;
  RenderSettings settings_;
  std::unique_ptr<OffscreenTarget> skin_, exact_;
};

struct RenderedScore {
  std::string name;
  size_t pixels = 0;
  double warp_degrees = 0.0, wrinkles_degrees = 0.0;
  double detail_share = 0.0, warp_detail_degrees = 0.0, wrinkles_detail_degrees = 0.0;
};

// Per pixel shown as a scored texel in both the ground truth and the warp: the angle between the
// ground truth's shading normal and each method's. Error maps (the warp's, then with wrinkles) as a
// colour ramp, -1 elsewhere.
RenderedScore score_renders(const std::string& name, const Comparer& comparer, const ExpressionRenders& r,
                            std::vector<double>& warp_error, std::vector<double>& wrinkle_error) {
  RenderedScore score{name};
  const size_t pixels = r.truth_uv.pixels.size() / 4;
  warp_error.assign(pixels, -1.0);
  wrinkle_error.assign(pixels, -1.0);
  size_t detail = 0;
  for (size_t i = 0; i < pixels; ++i) {
    if (!comparer.scored(r.truth_uv, i) || !comparer.scored(r.warp_uv, i)) continue;
    glm::dvec3 truth = decoded_normal(&r.truth_normals.pixels[4 * i]);
    double warp = angle_degrees(truth, decoded_normal(&r.warp_normals.pixels[4 * i]));
    double wrinkles = angle_degrees(truth, decoded_normal(&r.wrinkle_normals.pixels[4 * i]));
    warp_error[i] = warp;
    wrinkle_error[i] = wrinkles;
    ++score.pixels;
    score.warp_degrees += warp;
    score.wrinkles_degrees += wrinkles;
    if (warp > detail_degrees) {
      ++detail;
      score.warp_detail_degrees += warp;
      score.wrinkles_detail_degrees += wrinkles;
    }
  }
  if (score.pixels > 0) {
    score.warp_degrees /= static_cast<double>(score.pixels);
    score.wrinkles_degrees /= static_cast<double>(score.pixels);
    score.detail_share = static_cast<double>(detail) / static_cast<double>(score.pixels);
  }
  if (detail > 0) {
    score.warp_detail_degrees /= static_cast<double>(detail);
    score.wrinkles_detail_degrees /= static_cast<double>(detail);
  }
  return score;
}

cv::Mat to_bgr(const RgbaImage& image) {
  cv::Mat rgba(image.height, image.width, CV_8UC4, const_cast<uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

cv::Mat error_picture(const std::vector<double>& error, int width, int height) {
  cv::Mat picture(height, width, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double e = error[static_cast<size_t>(y) * width + x];
      if (e < 0.0) continue;
      auto c = ramp_colour(e / error_range);
      picture.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(c[2]), static_cast<uchar>(c[1]), static_cast<uchar>(c[0]));
    }
  return picture;
}

// Top: ground truth, warp only, warp + wrinkles (skin shading); bottom: the warp's compression and
// the two methods' angle errors against the ground truth (0 to 5°), each panel labelled.
Expected<bool> save_side_by_side(const std::filesystem::path& path, const ExpressionRenders& r,
                                 const std::vector<double>& warp_error, const std::vector<double>& wrinkle_error,
                                 const RenderedScore& score) {
  const int w = r.truth.width, h = r.truth.height, label = 26;
  cv::Mat sheet(2 * (h + label), 3 * w, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat panels[6] = {to_bgr(r.truth),
                       to_bgr(r.warp),
                       to_bgr(r.wrinkles),
                       to_bgr(r.compression),
                       error_picture(warp_error, w, h),
                       error_picture(wrinkle_error, w, h)};
  const std::string labels[6] = {
      "ground truth: " + score.name,
      "warp only",
      "warp + wrinkles",
      "compression |lambda_min| 0-0.2",
      fmt::format("warp only: {:.2f} deg (detail {:.2f})", score.warp_degrees, score.warp_detail_degrees),
      fmt::format("warp + wrinkles: {:.2f} deg (detail {:.2f})", score.wrinkles_degrees,
                  score.wrinkles_detail_degrees)};
  for (int i = 0; i < 6; ++i) {
    int x = (i % 3) * w, y = (i / 3) * (h + label);
    panels[i].copyTo(sheet(cv::Rect(x, y + label, w, h)));
    cv::putText(sheet, labels[i], {x + 6, y + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return save_bgr_png(path, sheet);
}

Expected<std::filesystem::path> expression_file(const std::filesystem::path& folder, const std::string& name) {
  for (const char* extension : {".obj.gz", ".obj"})
    if (auto path = folder / (name + extension); std::filesystem::exists(path)) return path;
  return Error{fmt::format("{}: no expression mesh '{}' (.obj or .obj.gz)", folder.string(), name)};
}

int compare_command(const std::vector<std::string>& words) {
  std::string scene, model_file, expressions, out_path;
  std::optional<std::string> poses;
  std::pair<int, int> size{512, 512};
  CommandLine command_line("wrinkles compare",
                           "Render ground-truth expression meshes, the GPU warp of their markers and the warp with "
                           "the wrinkle model; mean angle between the rendered normals, render_<name>.png side by "
                           "side, render_evaluation.md/.json.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--model", model_file, "the wrinkle model ('wrinkles fit' folder)").required().value_name("DIR");
  command_line.option("--expressions", expressions, "the ground-truth expression meshes (.obj or .obj.gz)")
      .required()
      .value_name("DIR");
  command_line.option("--out", out_path, "the output folder (created)").required().value_name("DIR");
  command_line.option("--poses", poses, "the expressions to compare (default: the model's held-out poses)")
      .value_name("NAME,...");
  image_size_option(command_line, size);
  if (auto exit = command_line.parse(words)) return *exit;
  const std::filesystem::path model_path = model_file;
  // The expressions: those named, or the ones the model was not fitted to.
  std::vector<std::string> names;
  if (poses) {
    names = split_list(*poses);
  } else {
    auto text = read_file(wrinkle_model_file(model_path));
    if (!text) return report_error(text.error());
    auto json = nlohmann::json::parse(*text, nullptr, false);
    if (!json.is_discarded() && json.contains("fit") && json["fit"].contains("held_out"))
      for (const auto& name : json["fit"]["held_out"])
        if (name.is_string()) names.push_back(name.get<std::string>());
    if (names.empty())
      return report_error(Error{model_path.string() + ": the model records no held-out poses; name some with --poses"});
  }
  std::vector<std::filesystem::path> files;
  for (const auto& name : names) {
    auto file = expression_file(expressions, name);
    if (!file) return report_error(file.error());
    files.push_back(*file);
  }

  auto context = GlContext::headless();
  if (!context) return report_error(context.error());
  fmt::print(stderr, "facewarp: OpenGL: {}\n", (*context)->description());
  auto pipeline = pipeline_or_report(scene, Stage::binding);
  if (!pipeline) return failed;
  auto model = load_wrinkle_model(model_path, &*pipeline);
  if (!model) return report_error(model.error());
  auto gpu = make_gpu_scene(*pipeline, false);
  if (!gpu) return report_error(gpu.error());
  // The scene's deformer, as the poses the model was fitted to were made with.
  if (auto played = play_deformer(*gpu, *pipeline, pipeline->scene.deformer); !played)
    return report_error(played.error());
  gpu->renderer->set_wrinkle_model(&*model);
  const WrinkleSpace space = make_wrinkle_space(*pipeline, model->width);
  Comparer comparer(*pipeline, *gpu, space, size.first, size.second);
  if (auto made = comparer.make_targets(); !made) return report_error(made.error());

  std::filesystem::path out = out_path;
  std::error_code error;
  std::filesystem::create_directories(out, error);
  if (error) return report_error(Error{out.string() + ": cannot create the folder: " + error.message()});

  std::vector<RenderedScore> scores;
  Progress progress("rendering expression");
  for (size_t i = 0; i < names.size(); ++i) {
    progress(static_cast<int>(i), static_cast<int>(names.size()));
    auto expression = load_mesh(files[i]);
    if (!expression) return report_error(expression.error());
    if (expression->positions.size() != pipeline->mesh.positions.size())
      return report_error(Error{fmt::format("{}: {} vertices, the scene's mesh has {}", files[i].string(),
                                            expression->positions.size(), pipeline->mesh.positions.size())});
    std::vector<glm::dvec3> markers;
    for (const auto& p : pipeline->topology.markers.points) markers.push_back(evaluate(*expression, p));
    ExpressionRenders renders = comparer.render(*expression, markers);
    std::vector<double> warp_error, wrinkle_error;
    scores.push_back(score_renders(names[i], comparer, renders, warp_error, wrinkle_error));
    if (auto saved = save_side_by_side(out / fmt::format("render_{}.png", names[i]), renders, warp_error, wrinkle_error,
                                       scores.back());
        !saved)
      return report_error(saved.error());
  }
  progress(static_cast<int>(names.size()), static_cast<int>(names.size()));

  std::string table =
      "| expression | pixels | warp only (°) | warp + wrinkles (°) | detail pixels | detail: warp only (°) | "
      "detail: warp + wrinkles (°) |\n|---|---|---|---|---|---|---|\n";
  nlohmann::json json = nlohmann::json::array();
  double warp_sum = 0.0, wrinkles_sum = 0.0;
  for (const auto& s : scores) {
    table +=
        fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.1f} % | {:.2f} | {:.2f} |\n", s.name, s.pixels, s.warp_degrees,
                    s.wrinkles_degrees, 100.0 * s.detail_share, s.warp_detail_degrees, s.wrinkles_detail_degrees);
    json.push_back({{"name", s.name},
                    {"pixels", s.pixels},
                    {"warp_degrees", s.warp_degrees},
                    {"wrinkles_degrees", s.wrinkles_degrees},
                    {"detail_share", s.detail_share},
                    {"warp_detail_degrees", s.warp_detail_degrees},
                    {"wrinkles_detail_degrees", s.wrinkles_detail_degrees}});
    warp_sum += s.warp_degrees;
    wrinkles_sum += s.wrinkles_degrees;
  }
  table += fmt::format("| mean | | {:.3f} | {:.3f} | | | |\n", warp_sum / static_cast<double>(scores.size()),
                       wrinkles_sum / static_cast<double>(scores.size()));
  if (auto saved = write_file_atomically(out / "render_evaluation.md", table); !saved)
    return report_error(saved.error());
  const nlohmann::ordered_json evaluation = {{"format", "facewarp-render-evaluation"}, {"version", 1}, {"poses", json}};
  if (auto saved = write_file_atomically(out / "render_evaluation.json", evaluation.dump(2) + "\n"); !saved)
    return report_error(saved.error());
  fmt::print("{}", table);
  fmt::print("wrote {} side-by-side renders and render_evaluation.md/.json to {}\n", scores.size(), out.string());
  return ok;
}

}  // namespace

std::vector<CliCommand> wrinkle_compare_commands() {
  return {{"wrinkles compare",
           "  wrinkles compare SCENE --model DIR --expressions DIR --out DIR [--poses NAME,...] [--size 512x512]\n"
           "      Renders ground-truth expression meshes, the GPU warp of their markers and the warp with\n"
           "      the wrinkle model; mean angle between the rendered normals (default: the model's held-out\n"
           "      poses), render_<name>.png side by side, render_evaluation.md/.json.\n",
           compare_command}};
}

}  // namespace facewarp
