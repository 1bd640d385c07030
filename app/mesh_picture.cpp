#include "app/mesh_picture.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/file_io.h"

namespace facewarp {

std::array<int, 3> ramp_colour(double t) {
  t = std::clamp(t, 0.0, 1.0);
  static const std::array<std::array<double, 3>, 4> stops = {
      {{20, 30, 140}, {40, 190, 220}, {250, 230, 60}, {220, 30, 30}}};
  double x = t * 3.0;
  int i = std::min(2, static_cast<int>(x));
  double f = x - i;
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::lround(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
  return c;
}

Expected<bool> save_mesh_picture(const std::filesystem::path& path, const Mesh& mesh,
                                 const std::vector<std::array<int, 3>>& colours, const MeshView& view) {
  if (colours.size() != mesh.positions.size()) return Error{"save_mesh_picture: one colour per vertex expected"};
  std::vector<glm::dvec3> screen(mesh.positions.size());  // x, y in the view plane, z towards the viewer
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const auto& p = mesh.positions[v];
    screen[v] = {glm::dot(p, view.right), glm::dot(p, view.up), glm::dot(p, view.forward)};
    if (colours[v][0] < 0) continue;
    lo = glm::min(lo, screen[v]);
    hi = glm::max(hi, screen[v]);
  }
  const int margin = view.width / 20, title_height = view.title.empty() ? 0 : 40;
  double extent = std::max(hi.x - lo.x, 1e-12);
  double scale = (view.width - 2.0 * margin) / extent;
  int height =
      static_cast<int>((hi.y - lo.y) * scale) + 2 * margin + title_height + 30 * static_cast<int>(view.legend.size());
  cv::Mat image(height, view.width, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<double> depth(static_cast<size_t>(height) * view.width, -std::numeric_limits<double>::infinity());
  auto to_pixel = [&](const glm::dvec3& s) {
    return glm::dvec3(margin + (s.x - lo.x) * scale, title_height + margin + (hi.y - s.y) * scale, s.z);
  };
  for (const auto& t : mesh.triangles) {
    if (colours[t[0]][0] < 0 || colours[t[1]][0] < 0 || colours[t[2]][0] < 0) continue;
    glm::dvec3 a = to_pixel(screen[t[0]]), b = to_pixel(screen[t[1]]), c = to_pixel(screen[t[2]]);
    glm::dvec3 normal = glm::cross(screen[t[1]] - screen[t[0]], screen[t[2]] - screen[t[0]]);
    double length = glm::length(normal);
    double light = length > 0.0 ? 0.35 + 0.65 * std::abs(normal.z) / length : 1.0;
    double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (std::abs(area) < 1e-12) continue;
    int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
    int x1 = std::min(view.width - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
    int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
    int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        double px = x + 0.5, py = y + 0.5;
        double w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
        double w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
        double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        double z = w0 * a.z + w1 * b.z + w2 * c.z;
        double& stored = depth[static_cast<size_t>(y) * view.width + x];
        if (z <= stored) continue;
        stored = z;
        cv::Vec3b& pixel = image.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) {
          double value = light * (w0 * colours[t[0]][k] + w1 * colours[t[1]][k] + w2 * colours[t[2]][k]);
          pixel[2 - k] = static_cast<uchar>(std::clamp(value, 0.0, 255.0));
        }
      }
  }
  if (!view.title.empty())
    cv::putText(image, view.title, cv::Point(margin, 28), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  int y = height - 30 * static_cast<int>(view.legend.size()) - margin / 2;
  for (const auto& [label, colour] : view.legend) {
    cv::rectangle(image, cv::Point(margin, y), cv::Point(margin + 18, y + 18),
                  cv::Scalar(colour[2], colour[1], colour[0]), cv::FILLED);
    cv::putText(image, label, cv::Point(margin + 26, y + 15), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    y += 30;
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) return Error{path.string() + ": PNG encoding failed"};
  return write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace facewarp
