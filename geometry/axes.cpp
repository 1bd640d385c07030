#include "geometry/axes.h"

#include <cctype>

#include <glm/geometric.hpp>

namespace facewarp {

std::optional<glm::ivec3> parse_axis(std::string_view text) {
  int sign = 1;
  if (!text.empty() && (text[0] == '+' || text[0] == '-')) {
    sign = text[0] == '-' ? -1 : 1;
    text.remove_prefix(1);
  }
  if (text.size() != 1) return std::nullopt;
  switch (std::tolower(static_cast<unsigned char>(text[0]))) {
    case 'x':
      return glm::ivec3(sign, 0, 0);
    case 'y':
      return glm::ivec3(0, sign, 0);
    case 'z':
      return glm::ivec3(0, 0, sign);
    default:
      return std::nullopt;
  }
}

std::string to_string(const glm::ivec3& axis) {
  int k = axis.x != 0 ? 0 : axis.y != 0 ? 1 : 2;
  return std::string(axis[k] < 0 ? "-" : "") + "xyz"[k];
}

glm::ivec3 default_forward(const glm::ivec3& up) {
  if (up.z != 0) return {0, -up.z, 0};
  return {0, 0, 1};
}

glm::dmat3 axes_rotation(const Axes& from, const Axes& to) {
  // Columns: right, up, forward of each convention in its own coordinates.
  auto frame = [](const Axes& axes) {
    glm::dvec3 up(axes.up), forward(axes.forward);
    return glm::dmat3(glm::cross(up, forward), up, forward);
  };
  // Orthonormal frames: the inverse is the transpose.
  return frame(to) * glm::transpose(frame(from));
}

}  // namespace facewarp
