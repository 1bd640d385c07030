// Head stabilisation by per-frame Kabsch on the stable markers.
#include "geometry/head_stabilisation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

namespace facewarp {
namespace {

std::string squeezed_lower(const std::string& name) {
  std::string result;
  for (char c : name)
    if (c != '_' && c != '-' && c != '.' && c != ' ')
      result += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return result;
}

}  // namespace

std::vector<int> default_stable_markers(const std::vector<std::string>& names) {
  std::vector<int> stable;
  for (size_t m = 0; m < names.size(); ++m) {
    std::string name = squeezed_lower(names[m]);
    for (const char* word : {"forehead", "temple", "nosebridge", "nosetop", "noseroot"})
      if (name.find(word) != std::string::npos) {
        stable.push_back(static_cast<int>(m));
        break;
      }
  }
  return stable;
}

double rotation_degrees(const RigidTransform& transform) {
  const glm::dmat3& r = transform.rotation;
  double cosine = std::clamp((r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(cosine) * 180.0 / std::numbers::pi;
}

Expected<HeadMotion> stabilise_head(MarkerTake& take, const std::vector<int>& stable_markers,
                                    int reference_frame_index) {
  const int frame_count = static_cast<int>(take.frames.size());
  if (reference_frame_index < 0 || reference_frame_index >= frame_count)
    return Error{fmt::format("head stabilisation: reference frame {} is outside the take's frames {}-{}",
                             take.first_frame + reference_frame_index, take.first_frame,
                             take.first_frame + frame_count - 1)};
  if (stable_markers.size() < 3)
    return Error{fmt::format("head stabilisation needs at least 3 stable markers, {} given", stable_markers.size())};
  for (int m : stable_markers)
    if (m < 0 || m >= static_cast<int>(take.names.size()))
      return Error{fmt::format("head stabilisation: stable marker index {} is outside the take's {} markers", m,
                               take.names.size())};
  const std::vector<glm::dvec3> reference = take.frames[static_cast<size_t>(reference_frame_index)];
  HeadMotion motion;
  motion.reference_frame_index = reference_frame_index;
  motion.stable_markers = stable_markers;
  motion.head.reserve(take.frames.size());
  double translation_sum = 0.0, rotation_sum = 0.0;
  for (int f = 0; f < frame_count; ++f) {
    auto& frame = take.frames[static_cast<size_t>(f)];
    std::vector<glm::dvec3> from, to;
    std::vector<int> used;
    for (int m : stable_markers)
      if (is_measured(reference[m]) && is_measured(frame[m])) {
        from.push_back(reference[m]);
        to.push_back(frame[m]);
        used.push_back(m);
      }
    if (from.size() < 3)
      return Error{fmt::format("head stabilisation: frame {} has {} of the stable markers measured; 3 are needed",
                               take.first_frame + f, from.size())};
    if (f == 0 || from.size() != stable_markers.size()) {
      // Collinear stable markers leave the rotation about their line undetermined.
      glm::dvec3 a = from[0], b = from[1];
      double largest = 0.0;
      for (size_t i = 2; i < from.size(); ++i) largest = std::max(largest, glm::length(glm::cross(b - a, from[i] - a)));
      double span = glm::length(b - a);
      for (const auto& p : from) span = std::max(span, glm::length(p - a));
      if (!(largest > 1e-9 * span * span))
        return Error{
            fmt::format("head stabilisation: the stable markers used at frame {} are collinear", take.first_frame + f)};
    }
    RigidTransform head = best_rigid_transform(from, to);
    glm::dmat3 inverse_rotation = glm::transpose(head.rotation);
    for (auto& p : frame)
      if (is_measured(p)) p = inverse_rotation * (p - head.translation);
    glm::dvec3 centre(0.0);
    for (const auto& p : from) centre += p;
    centre /= static_cast<double>(from.size());
    double translation = glm::length(head.apply(centre) - centre);
    double rotation = rotation_degrees(head);
    motion.max_translation = std::max(motion.max_translation, translation);
    motion.max_rotation_degrees = std::max(motion.max_rotation_degrees, rotation);
    translation_sum += translation;
    rotation_sum += rotation;
    for (int m : used) {
      double residual = glm::length(frame[m] - reference[m]);
      if (residual > motion.max_stable_residual) {
        motion.max_stable_residual = residual;
        motion.max_stable_residual_frame_index = f;
      }
    }
    motion.head.push_back(head);
  }
  motion.mean_translation = translation_sum / frame_count;
  motion.mean_rotation_degrees = rotation_sum / frame_count;
  return motion;
}

}  // namespace facewarp
