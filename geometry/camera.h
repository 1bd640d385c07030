// An orbit camera: a target point, a direction given by yaw and pitch, a distance, a vertical field of
// view. Scene units; angles in degrees; y is up, yaw 0 and pitch 0 look along -z (a front view of a
// face that looks along +z). Plain math, shared by the scene file, the renderer and the studio.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace facewarp {

struct OrbitCamera {
  glm::dvec3 target{0.0};
  double yaw = 0.0;    // about +y; positive turns the eye towards +x
  double pitch = 0.0;  // positive looks down from above
  double distance = 1.0;
  double fov_y = 30.0;

  glm::dvec3 eye() const {
    double y = glm::radians(yaw), p = glm::radians(pitch);
    return target + distance * glm::dvec3(std::sin(y) * std::cos(p), std::sin(p), std::cos(y) * std::cos(p));
  }
  glm::dmat4 view() const { return glm::lookAt(eye(), target, glm::dvec3(0, 1, 0)); }
  // Near and far planes follow the distance, so that depth precision stays usable at every zoom.
  glm::dmat4 projection(double aspect) const {
    return glm::perspective(glm::radians(fov_y), aspect, distance * 0.01, distance * 100.0);
  }

  // Turns the camera so that a sphere of `radius` around `centre` fills the view, keeping yaw and pitch.
  void frame(const glm::dvec3& centre, double radius, double aspect = 1.0) {
    target = centre;
    double half = glm::radians(fov_y) / 2.0;
    double fit = std::min(half, std::atan(std::tan(half) * aspect));
    distance = radius / std::sin(fit) * 1.05;
  }

  bool operator==(const OrbitCamera&) const = default;
};

}  // namespace facewarp
