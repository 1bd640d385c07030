// Coordinate conventions: which signed axis points up and which points forward (the way the face looks).
// Y-up files (Maya, OBJ from most tools, glTF) look along +z; Z-up files (Blender, Houdini's Z-up
// preference, Vicon and Motive set up Z-up) usually look along -y. Right is up × forward, so every
// convention is right-handed, and converting between two is a rotation.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <glm/common.hpp>
#include <glm/mat3x3.hpp>

namespace facewarp {

struct Axes {
  glm::ivec3 up{0, 1, 0};       // a signed unit axis
  glm::ivec3 forward{0, 0, 1};  // a signed unit axis, not parallel to up
  bool operator==(const Axes&) const = default;
};

// "x", "y", "z", "+y", "-z", ... (either case) as a signed unit axis; nullopt otherwise.
std::optional<glm::ivec3> parse_axis(std::string_view text);
std::string to_string(const glm::ivec3& axis);  // "y", "-z"

// The usual forward axis for an up axis: +z for ±y up, -y for +z up, +y for -z up, +z for ±x up.
glm::ivec3 default_forward(const glm::ivec3& up);

// The rotation taking coordinates in `from`'s convention to `to`'s: up onto up, forward onto forward.
glm::dmat3 axes_rotation(const Axes& from, const Axes& to);

}  // namespace facewarp
