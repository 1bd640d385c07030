#include "app/topology_picture.h"

#include <algorithm>

#include <fmt/format.h>
#include <glm/common.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/file_io.h"

namespace facewarp {

DomainPicture domain_picture(const SceneTopology& topology, const Scene& scene) {
  DomainPicture picture;
  picture.points = topology.topology.domain_points;
  picture.labels = topology.markers.names;
  picture.labels.resize(picture.points.size());
  picture.triangles = topology.topology.triangles;
  for (size_t k = 0; k < scene.boundaries.size(); ++k)
    picture.boundaries.push_back({topology.topology.boundary_vertices[k], scene.boundaries[k].kind});
  picture.title =
      fmt::format("{}: {} projection, {} topology{}, {} markers, {} inserted, {} triangles, chi = {}",
                  scene.path.filename().string(), to_string(topology.projection.type), to_string(scene.topology_mode),
                  scene.mirror ? " (mirrored)" : "", topology.topology.marker_count, topology.topology.steiner.size(),
                  topology.topology.triangles.size(), topology.topology.euler_characteristic());
  return picture;
}

namespace {

struct Colour {
  int r, g, b;
};
Colour kind_colour(BoundaryKind kind) {
  switch (kind) {
    case BoundaryKind::mask:
      return {40, 90, 200};
    case BoundaryKind::mouth:
      return {210, 40, 40};
    case BoundaryKind::eye:
      return {20, 150, 60};
    case BoundaryKind::midline:
      return {230, 140, 0};
  }
  return {0, 0, 0};
}

// Domain → picture coordinates, v up, with a margin.
struct Frame {
  glm::dvec2 lo, hi;
  double scale;
  int width, height, margin, top;
  glm::dvec2 operator()(const glm::dvec2& p) const {
    return {margin + (p.x - lo.x) * scale, top + (hi.y - p.y) * scale};
  }
};

Frame make_frame(const DomainPicture& picture, int width) {
  Frame f;
  f.lo = f.hi = picture.points.empty() ? glm::dvec2(0.0) : picture.points[0];
  for (const auto& p : picture.points) {
    f.lo = glm::min(f.lo, p);
    f.hi = glm::max(f.hi, p);
  }
  f.margin = width / 16;
  f.top = f.margin + 30;
  f.width = width;
  glm::dvec2 size = glm::max(f.hi - f.lo, glm::dvec2(1e-12));
  f.scale = (width - 2.0 * f.margin) / size.x;
  f.height = static_cast<int>(f.top + size.y * f.scale + f.margin);
  return f;
}

std::vector<std::pair<int, int>> boundary_pieces(const DomainPicture::Line& line) {
  std::vector<std::pair<int, int>> pieces;
  size_t n = line.vertices.size();
  bool closed = line.kind != BoundaryKind::midline;
  for (size_t i = 0; i + (closed ? 0 : 1) < n; ++i) pieces.push_back({line.vertices[i], line.vertices[(i + 1) % n]});
  return pieces;
}

}  // namespace

std::string domain_svg(const DomainPicture& picture) {
  Frame f = make_frame(picture, 1600);
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"20\">{}</text>\n",
      f.width, f.height, f.width, f.height, f.margin, f.margin, picture.title);
  for (const auto& t : picture.triangles) {
    glm::dvec2 a = f(picture.points[t[0]]), b = f(picture.points[t[1]]), c = f(picture.points[t[2]]);
    svg += fmt::format(
        "<polygon points=\"{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}\" fill=\"#f4f4f8\" "
        "stroke=\"#9a9aa8\" stroke-width=\"1\"/>\n",
        a.x, a.y, b.x, b.y, c.x, c.y);
  }
  for (const auto& line : picture.boundaries) {
    Colour c = kind_colour(line.kind);
    for (auto [i, j] : boundary_pieces(line)) {
      glm::dvec2 a = f(picture.points[i]), b = f(picture.points[j]);
      svg += fmt::format(
          "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"rgb({},{},{})\" "
          "stroke-width=\"3\"{}/>\n",
          a.x, a.y, b.x, b.y, c.r, c.g, c.b, line.kind == BoundaryKind::midline ? " stroke-dasharray=\"8,5\"" : "");
    }
  }
  for (size_t v = 0; v < picture.points.size(); ++v) {
    glm::dvec2 p = f(picture.points[v]);
    if (picture.labels[v].empty()) {
      svg += fmt::format(
          "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"8\" height=\"8\" fill=\"none\" "
          "stroke=\"rgb(200,0,200)\" stroke-width=\"2\"/>\n",
          p.x - 4, p.y - 4);
    } else {
      svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"4\" fill=\"black\"/>\n", p.x, p.y);
      svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-family=\"sans-serif\" font-size=\"11\">{}</text>\n",
                         p.x + 6, p.y - 5, picture.labels[v]);
    }
  }
  return svg + "</svg>\n";
}

Expected<bool> save_domain_picture(const std::filesystem::path& path, const DomainPicture& picture, int width) {
  std::string extension = path.extension().string();
  if (extension == ".svg") return write_file_atomically(path, domain_svg(picture));
  if (extension != ".png") return Error{path.string() + ": picture must be .png or .svg"};
  Frame f = make_frame(picture, width);
  cv::Mat image(f.height, f.width, CV_8UC3, cv::Scalar(255, 255, 255));
  auto at = [&](int v) {
    glm::dvec2 p = f(picture.points[v]);
    return cv::Point(static_cast<int>(std::lround(p.x * 16)), static_cast<int>(std::lround(p.y * 16)));
  };
  const int shift = 4;  // sub-pixel precision for OpenCV's drawing
  for (const auto& t : picture.triangles) {
    cv::Point corners[3] = {at(t[0]), at(t[1]), at(t[2])};
    cv::fillConvexPoly(image, corners, 3, cv::Scalar(248, 244, 244), cv::LINE_AA, shift);
  }
  for (const auto& t : picture.triangles)
    for (int i = 0; i < 3; ++i)
      cv::line(image, at(t[i]), at(t[(i + 1) % 3]), cv::Scalar(168, 154, 154), 1, cv::LINE_AA, shift);
  for (const auto& line : picture.boundaries) {
    Colour c = kind_colour(line.kind);
    for (auto [i, j] : boundary_pieces(line))
      cv::line(image, at(i), at(j), cv::Scalar(c.b, c.g, c.r), 3, cv::LINE_AA, shift);
  }
  for (size_t v = 0; v < picture.points.size(); ++v) {
    cv::Point p = at(static_cast<int>(v));
    cv::Point pixel(p.x / 16, p.y / 16);
    if (picture.labels[v].empty()) {
      cv::rectangle(image, pixel - cv::Point(4, 4), pixel + cv::Point(4, 4), cv::Scalar(200, 0, 200), 2);
    } else {
      cv::circle(image, p, 4 * 16, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA, shift);
      cv::putText(image, picture.labels[v], pixel + cv::Point(6, -5), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                  cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
    }
  }
  cv::putText(image, picture.title, cv::Point(f.margin, f.margin), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) return Error{path.string() + ": PNG encoding failed"};
  return write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace facewarp
