// A contact sheet of a scene's animation: the scene's take cleaned up and retargeted as the scene says,
// played through BIDS, and chosen frames drawn front and side by the software rasteriser, coloured by
// how far each vertex moved from rest, in one PNG. Prints the animation stage's figures.
//   facewarp_mocap_contact_sheet SCENE OUT.png FRAME...
#include <algorithm>
#include <cstdio>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/mesh_picture.h"
#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "geometry/bids_deformer.h"

using namespace facewarp;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: facewarp_mocap_contact_sheet SCENE OUT.png FRAME...\n");
    return 2;
  }
  auto pipeline = run_pipeline(argv[1], Stage::binding);
  if (!pipeline) {
    std::fprintf(stderr, "%s\n", pipeline.error().message.c_str());
    return 1;
  }
  auto animation = load_scene_animation(pipeline->scene, pipeline->topology.markers.positions);
  if (!animation) {
    std::fprintf(stderr, "%s\n", animation.error().message.c_str());
    return 1;
  }
  for (const auto& line : describe_gaps(*animation, pipeline->scene)) fmt::print("filled gap: {}\n", line);
  for (const auto& line : describe_clean_up(*animation)) fmt::print("{}\n", line);

  const Mesh& rest = pipeline->mesh;
  BidsDeformer deformer(pipeline->surface->surface, pipeline->binding->binding, rest, pipeline->surface->offsets);
  // The largest vertex displacement over the chosen frames sets the colour scale.
  std::vector<int> frames;
  for (int a = 3; a < argc; ++a) {
    int number = std::stoi(argv[a]);
    int index = number - animation->take.first_frame;
    if (index < 0 || index >= animation->frame_count()) {
      std::fprintf(stderr, "frame %d is outside the take\n", number);
      return 2;
    }
    frames.push_back(index);
  }
  std::vector<std::vector<glm::dvec3>> shapes;
  double largest = 0.0;
  for (int index : frames) {
    deformer.deform(animation->take.frames[static_cast<size_t>(index)]);
    shapes.push_back(deformer.positions());
    for (size_t v = 0; v < rest.positions.size(); ++v)
      largest = std::max(largest, glm::distance(shapes.back()[v], rest.positions[v]));
  }
  fmt::print("largest vertex displacement over the chosen frames: {:.3f} {}\n", largest, pipeline->scene.units);

  const std::string temporary = std::string(argv[2]) + ".tile.png";
  std::vector<cv::Mat> rows(2);
  for (size_t k = 0; k < frames.size(); ++k) {
    Mesh frame = rest;
    frame.positions = shapes[k];
    std::vector<std::array<int, 3>> colours;
    for (size_t v = 0; v < rest.positions.size(); ++v)
      colours.push_back(ramp_colour(glm::distance(shapes[k][v], rest.positions[v]) / largest));
    const std::string title = fmt::format("frame {}", animation->take.first_frame + frames[k]);
    MeshView front;
    front.width = 360;
    front.title = title;
    MeshView side = front;
    side.right = {0, 0, -1};
    side.forward = {1, 0, 0};
    for (int row = 0; row < 2; ++row) {
      if (auto saved = save_mesh_picture(temporary, frame, colours, row == 0 ? front : side); !saved) {
        std::fprintf(stderr, "%s\n", saved.error().message.c_str());
        return 1;
      }
      cv::Mat tile = cv::imread(temporary);
      if (!rows[row].empty() && tile.rows != rows[row].rows)
        cv::copyMakeBorder(tile, tile, 0, std::max(0, rows[row].rows - tile.rows), 0, 0, cv::BORDER_CONSTANT,
                           cv::Scalar(255, 255, 255));
      if (!rows[row].empty() && tile.rows > rows[row].rows) tile = tile(cv::Rect(0, 0, tile.cols, rows[row].rows));
      rows[row] = rows[row].empty() ? tile : [&] {
        cv::Mat joined;
        cv::hconcat(rows[row], tile, joined);
        return joined;
      }();
    }
  }
  std::remove(temporary.c_str());
  cv::Mat sheet;
  cv::vconcat(rows[0], rows[1], sheet);
  cv::Mat legend(40, sheet.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int x = 0; x < 300; ++x) {
    auto c = ramp_colour(x / 299.0);
    cv::line(legend, cv::Point(20 + x, 8), cv::Point(20 + x, 24), cv::Scalar(c[2], c[1], c[0]));
  }
  cv::putText(legend,
              fmt::format("displacement from rest: 0 to {:.2f} {} ({}, BIDS)", largest, pipeline->scene.units,
                          pipeline->scene.path.filename().string()),
              cv::Point(330, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::vconcat(sheet, legend, sheet);
  if (!cv::imwrite(argv[2], sheet)) {
    std::fprintf(stderr, "%s: cannot write\n", argv[2]);
    return 1;
  }
  fmt::print("wrote {} ({} frames)\n", argv[2], frames.size());
  return 0;
}
