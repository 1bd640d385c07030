#include "cli/render_command.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/cli_support.h"
#include "app/processes.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "app/scene_deformer.h"
#include "app/scene_wrinkles.h"
#include "geometry/file_io.h"
#include "geometry/shell_deformer.h"
#include "geometry/texture_space.h"
#include "scene_gpu/gpu_scene.h"

extern char** environ;

namespace facewarp {
namespace {

using namespace cli;

// Runs `program` (looked up on the PATH) with `arguments`, without a shell: no input, its output on
// stderr. Its exit status, or an error when it cannot be started (ENOENT: not on the PATH).
Expected<int> run_program(const std::string& program, const std::vector<std::string>& arguments) {
  std::vector<std::string> words = {program};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = 0;
  std::fflush(stdout);
  std::fflush(stderr);
  const int error = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error == ENOENT) return Error{program + " is not on the PATH"};
  if (error != 0) return Error{fmt::format("cannot start {}: {}", program, std::strerror(error))};
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return Error{fmt::format("waiting for {}: {}", program, std::strerror(errno))};
  if (WIFSIGNALED(status)) return Error{fmt::format("{} was killed by signal {}", program, WTERMSIG(status))};
  return WEXITSTATUS(status);
}

int render_command(const std::vector<std::string>& words) {
  std::string scene, out_path;
  std::optional<std::string> frames, overlay, shading, wrinkles, video;
  std::string take, names;
  std::pair<int, int> size{1280, 720};
  bool texture_space = false;
  DeformerOption deformer_choice;
  CommandLine command_line(
      "render",
      "Render the scene's take (or its rest pose) with the GPU deformer, headless (EGL), to DIR/frame_NNNN.png (the "
      "take's frame numbers, as bake) from the scene's camera, 4x MSAA.");
  command_line.positional("SCENE", scene, "the scene file (.json)");
  command_line.option("--out", out_path, "the output folder (created)").required().value_name("DIR");
  command_line.option("--frames", frames, "the take's frames, inclusive (A:, :B)").value_name("A:B");
  take_options(command_line, take, names);
  image_size_option(command_line, size);
  command_line
      .option("--overlay", overlay,
              "comma-separated: markers, polyhedron (control polyhedron), patches (micro-patch borders), binding "
              "(status and |h| colours), singular (singular vertices), wireframe")
      .value_name("LIST");
  command_line
      .option("--shading", shading, "how to shade; compression: the skin's compression (Fig. 8's colours, red at 0.2)")
      .choices({"skin", "flat", "normals", "compression", "texcoords"});
  command_line
      .option("--wrinkles", wrinkles,
              "the scene's wrinkle model (\"wrinkles\") is evaluated unless off; MODEL: a 'wrinkles fit' folder")
      .value_name("on|off|MODEL");
  command_line.flag(
      "--texture-space", texture_space,
      "render in the mesh's UV space instead (row 0 = t near 1), e.g. per-frame compression or normal maps");
  command_line.option("--video", video, "also encode the frames at the take's rate with ffmpeg").value_name("FILE.mp4");
  deformer_option(command_line, deformer_choice);
  if (auto exit = command_line.parse(words)) return *exit;
  auto context = GlContext::headless();
  if (!context) return report_error(context.error());
  fmt::print(stderr, "facewarp: OpenGL: {}\n", (*context)->description());

  auto pipeline = pipeline_or_report(scene, Stage::binding);
  if (!pipeline) return failed;
  if (auto used = use_take(pipeline->scene, take, names); !used) return report_error(used.error());
  std::optional<SceneAnimation> animation;
  if (!pipeline->scene.animation.empty()) {
    auto loaded = load_scene_animation(pipeline->scene, pipeline->topology.markers.positions);
    if (!loaded) return report_error(loaded.error());
    animation = std::move(*loaded);
  }
  // Frames as `bake` takes them: the take's frame numbers, inclusive.
  int first = 0, last = animation ? animation->frame_count() - 1 : 0;
  if (frames) {
    if (!animation) return command_line.usage_error("--frames needs a scene with an animation");
    auto range = parse_frame_range(*frames, *animation);
    if (!range) return command_line.usage_error(range.error().message);
    first = range->first;
    last = range->last < 0 ? animation->frame_count() - 1 : range->last;
  }

  auto gpu = make_gpu_scene(*pipeline);
  if (!gpu) return report_error(gpu.error());
  RenderSettings settings;
  settings.width = size.first;
  settings.height = size.second;
  settings.camera = scene_camera(*pipeline, static_cast<double>(size.first) / size.second);
  if (shading) {
    const std::string& mode = *shading;
    if (mode == "skin")
      settings.shading = Shading::skin;
    else if (mode == "flat")
      settings.shading = Shading::flat;
    else if (mode == "normals")
      settings.shading = Shading::normals;
    else if (mode == "compression")
      settings.shading = Shading::compression;
    else
      settings.shading = Shading::texcoords;
  }
  if (wrinkles) {
    const std::string& choice = *wrinkles;
    if (choice == "off") {
      settings.wrinkles = false;
    } else if (choice != "on") {
      if (auto set = set_gpu_wrinkle_model(*gpu, *pipeline, choice); !set) return report_error(set.error());
    } else if (!gpu->renderer->has_wrinkle_model()) {
      return report_error(Error{"--wrinkles on: the scene names no wrinkle model (its \"wrinkles\" key)"});
    }
  }
  if (texture_space) {
    // Texel for pixel in the mesh's UV space (the projection's where it has none), the region's
    // triangles owning it.
    if (overlay) return command_line.usage_error("--overlay draws over the view; it does not go with --texture-space");
    settings.texture_space = true;
    gpu->renderer->set_texture_space_triangles(region_triangles(*pipeline));
  }
  if (overlay)
    if (auto applied = apply_overlay_list(*overlay, *pipeline, *gpu, settings); !applied)
      return report_error(applied.error());
  auto target = OffscreenTarget::create(settings.width, settings.height);
  if (!target) return report_error(target.error());

  std::filesystem::path out = out_path;
  std::error_code error;
  std::filesystem::create_directories(out, error);
  if (error) return report_error(Error{out.string() + ": cannot create the folder: " + error.message()});
  // BIDS runs in the vertex shader, and so does the shell from its weights (only the markers' displacements
  // uploaded per frame); RBF on the CPU, its positions, normals, strain and texture axes uploaded per frame.
  if (auto played = play_deformer(*gpu, *pipeline, deformer_choice.apply(pipeline->scene.deformer)); !played)
    return report_error(played.error());
  int first_number = animation ? animation->take.first_frame : 0;
  auto start = std::chrono::steady_clock::now();
  Progress progress("rendering frame");
  for (int frame = first; frame <= last; ++frame) {
    const auto& markers = animation ? animation->take.frames[frame] : pipeline->topology.markers.positions;
    gpu->deform(markers);
    (*target)->bind();
    gpu->renderer->draw(settings);
    // Named by the take's frame numbers, as `bake` names its meshes.
    auto path = out / fmt::format("frame_{:04d}.png", first_number + frame);
    if (auto saved = save_png(path, (*target)->read()); !saved) return report_error(saved.error());
    progress(frame - first + 1, last - first + 1);
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("rendered {} frame(s) at {}x{} to {} in {:.2f} s ({:.1f} ms per frame incl. PNG)\n", last - first + 1,
             settings.width, settings.height, out.string(), seconds, 1000.0 * seconds / (last - first + 1));

  if (video) {
    double rate = animation && animation->take.rate > 0 ? animation->take.rate : 30.0;
    const auto command = video_command(out / "frame_%04d.png", rate, first_number + first, *video);
    auto encoded = run_program(command[0], std::vector<std::string>(command.begin() + 1, command.end()));
    if (!encoded) return report_error(Error{"--video: " + encoded.error().message + " (the PNG frames are written)"});
    if (*encoded != 0)
      return report_error(Error{fmt::format("ffmpeg failed (exit status {}) to write {}", *encoded, *video)});
    fmt::print("wrote {}\n", *video);
  }
  return ok;
}

}  // namespace

std::vector<CliCommand> render_commands() {
  return {{"render",
           "  render SCENE --out DIR [--frames A:B] [--size WxH] [--overlay LIST]\n"
           "         [--shading skin|flat|normals|compression|texcoords] [--wrinkles on|off|MODEL] [--video FILE.mp4]\n"
           "      Render the scene's take (or its rest pose) with the GPU deformer, headless (EGL), to\n"
           "      DIR/frame_NNNN.png (the take's frame numbers, as bake) at WxH (default 1280x720, 4x MSAA) from the "
           "scene's camera. LIST is\n"
           "      comma-separated: markers, polyhedron (control polyhedron), patches (micro-patch borders),\n"
           "      binding (status and |h| colours), singular (singular vertices), wireframe. Shading\n"
           "      compression: the skin's compression (Fig. 8's colours, red at 0.2). The scene's wrinkle\n"
           "      model (\"wrinkles\") is evaluated unless --wrinkles off; MODEL: a 'wrinkles fit' folder.\n"
           "      --texture-space renders in the mesh's UV space instead (row 0 = t near 1), e.g. per-frame\n"
           "      compression or normal maps.\n"
           "      --video also encodes the frames at the take's rate with ffmpeg.\n",
           render_command}};
}

}  // namespace facewarp
