// Pictures of the 2-D domain of a control topology: markers with names, boundaries coloured by kind,
// inserted points, triangles. PNG (OpenCV) or SVG, chosen by the file extension.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "app/scene_topology.h"

namespace facewarp {

struct DomainPicture {
  std::vector<glm::dvec2> points;
  std::vector<std::string> labels;  // empty label: an inserted point
  std::vector<std::array<int, 3>> triangles;
  struct Line {
    std::vector<int> vertices;
    BoundaryKind kind;
  };
  std::vector<Line> boundaries;
  std::string title;
};

DomainPicture domain_picture(const SceneTopology& topology, const Scene& scene);

std::string domain_svg(const DomainPicture& picture);
// Writes .png or .svg; `width` in pixels (the height follows the domain's aspect).
Expected<bool> save_domain_picture(const std::filesystem::path& path, const DomainPicture& picture, int width = 1600);

}  // namespace facewarp
