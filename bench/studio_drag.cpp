// What dragging a marker in the studio costs per frame: each mouse move previews a move_marker
// command, and the session rebuilds what it invalidates (topology, surface, binding) before the frame
// is drawn. Median over a drag of one marker across the face.
//   facewarp_studio_drag SCENE MARKER [--steps N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "app/studio_session.h"

using namespace facewarp;

int main(int argc, char** argv) {
  if (argc < 3) {
    fmt::print(stderr, "usage: facewarp_studio_drag SCENE MARKER [--steps N]\n");
    return 2;
  }
  int steps = argc >= 5 && std::string(argv[3]) == "--steps" ? std::stoi(argv[4]) : 30;
  auto session = StudioSession::open(argv[1]);
  if (!session) {
    fmt::print(stderr, "facewarp_studio_drag: {}\n", session.error().message);
    return 1;
  }
  StudioSession& s = **session;
  s.update(true);
  if (s.stage_error()) {
    fmt::print(stderr, "facewarp_studio_drag: {}\n", s.stage_error()->message);
    return 1;
  }
  int marker = s.scene().marker_index(argv[2]);
  if (marker < 0) {
    fmt::print(stderr, "facewarp_studio_drag: no marker '{}'\n", argv[2]);
    return 1;
  }
  // Slide the marker along the surface towards its first neighbour in the marker list, in small steps
  // (each step snaps to the surface, as a drag does).
  glm::dvec3 start = s.pipeline().topology.markers.positions[marker];
  glm::dvec3 towards = s.pipeline().topology.markers.positions[(marker + 1) % s.pipeline().topology.markers.size()];
  std::vector<double> total, topology_ms, projected;
  for (int k = 1; k <= steps; ++k) {
    glm::dvec3 p = start + (towards - start) * (0.3 * k / steps);
    auto begin = std::chrono::steady_clock::now();
    auto previewed =
        s.stack().preview({"move_marker", nlohmann::json({{"name", argv[2]}, {"position", {p.x, p.y, p.z}}}).dump()});
    if (!previewed) {
      fmt::print(stderr, "facewarp_studio_drag: {}\n", previewed.error().message);
      return 1;
    }
    s.update();
    auto end = std::chrono::steady_clock::now();
    if (s.stage_error()) {
      fmt::print(stderr, "facewarp_studio_drag: step {}: {}\n", k, s.stage_error()->message);
      return 1;
    }
    total.push_back(std::chrono::duration<double, std::milli>(end - begin).count());
    topology_ms.push_back(1000.0 * s.last_bind_seconds());
    projected.push_back(s.last_projected_vertices());
  }
  s.stack().commit();
  // The baseline, same run: binding the last step's surface from scratch.
  std::vector<double> full;
  for (int k = 0; k < 5; ++k) {
    auto bound = build_scene_binding(s.scene(), s.pipeline().mesh, s.pipeline().topology, *s.pipeline().surface);
    if (!bound) {
      fmt::print(stderr, "facewarp_studio_drag: {}\n", bound.error().message);
      return 1;
    }
    full.push_back(1000.0 * bound->seconds);
  }
  std::sort(full.begin(), full.end());
  std::sort(total.begin(), total.end());
  std::sort(topology_ms.begin(), topology_ms.end());
  std::sort(projected.begin(), projected.end());
  fmt::print(
      "{}: {} vertices, dragging '{}' over {} steps: median {:.1f} ms per step (max {:.1f}), of which binding "
      "{:.1f} ms ({:.0f} vertices projected again, median); a full bind takes {:.1f} ms\n",
      argv[1], s.pipeline().mesh.positions.size(), argv[2], steps, total[total.size() / 2], total.back(),
      topology_ms[topology_ms.size() / 2], projected[projected.size() / 2], full[full.size() / 2]);
  return 0;
}
