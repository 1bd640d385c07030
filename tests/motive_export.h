// A take written as OptiTrack Motive (format version 1.23) exports it, for the tests of the Motive reader:
// the metadata row, a blank line, the Type, Name, ID and Position/Rotation rows, the column row, then one
// row per frame with empty cells for an occluded sample. Around the take's markers (named with a subject
// prefix) it puts what a real export holds besides: a rigid body with its rotation, position and mean
// marker error, the rigid body's markers as Motive expects them (Rigid Body Marker, with Marker
// Quality), and an unlabelled marker seen for the first half of the take.
#pragma once

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "geometry/trc.h"

namespace facewarp::test {

struct MotiveExportOptions {
  std::string prefix = "Subject:";  // before every marker name, as Motive names a markerset's markers
  bool extras = true;               // the rigid body, its markers and the unlabelled marker
};

// `text` with `from` replaced by `to`, at most `limit` times.
inline std::string replace_all(std::string text, const std::string& from, const std::string& to,
                               size_t limit = std::string::npos) {
  for (size_t at = text.find(from), done = 0; at != std::string::npos && done < limit; ++done) {
    text.replace(at, from.size(), to);
    at = text.find(from, at + to.size());
  }
  return text;
}

inline std::string motive_units(const std::string& units) {
  if (units == "mm") return "Millimeters";
  if (units == "cm") return "Centimeters";
  if (units == "m") return "Meters";
  throw std::invalid_argument("Motive exports no '" + units + "'");
}

inline std::string motive_csv(const MarkerTake& take, const MotiveExportOptions& options = {}) {
  const size_t frames = take.frames.size();
  std::string text = fmt::format(
      "Format Version,1.23,Take Name,facewarp_take,Take Notes,,Capture Frame Rate,{0:.6f},Export Frame Rate,{0:.6f},"
      "Capture Start Time,2026-01-01 10.00.00.000 AM,Capture Start Frame,{1},Total Frames in Take,{2},"
      "Total Exported Frames,{2},Rotation Type,Quaternion,Length Units,{3},Coordinate Space,Global\n\n",
      take.rate, take.first_frame, frames, motive_units(take.units));
  std::string type = ",Type", name = ",Name", id = ",ID", kind = ",", axes = "Frame,Time (Seconds)";
  auto column = [&](const std::string& t, const std::string& n, const std::string& i, const std::string& k,
                    const std::string& a) {
    type += "," + t;
    name += "," + n;
    id += "," + i;
    kind += "," + k;
    axes += "," + a;
  };
  const int body_markers = options.extras ? 3 : 0;
  if (options.extras) {
    for (const char* a : {"X", "Y", "Z", "W"}) column("Rigid Body", "Head", "1", "Rotation", a);
    for (const char* a : {"X", "Y", "Z"}) column("Rigid Body", "Head", "1", "Position", a);
    column("Rigid Body", "Head", "1", "Mean Marker Error", "");
    for (int k = 1; k <= body_markers; ++k) {
      for (const char* a : {"X", "Y", "Z"})
        column("Rigid Body Marker", fmt::format("Head:Marker{}", k), fmt::format("1:{}", k), "Position", a);
      column("Rigid Body Marker", fmt::format("Head:Marker{}", k), fmt::format("1:{}", k), "Marker Quality", "");
    }
  }
  for (size_t m = 0; m < take.names.size(); ++m)
    for (const char* a : {"X", "Y", "Z"})
      column("Marker", options.prefix + take.names[m], fmt::format("2:{}", m + 1), "Position", a);
  if (options.extras)
    for (const char* a : {"X", "Y", "Z"}) column("Marker", "Unlabeled 1000", "3:1000", "Position", a);
  text += type + "\n" + name + "\n" + id + "\n" + kind + "\n" + axes + "\n";

  for (size_t f = 0; f < frames; ++f) {
    const auto& frame = take.frames[f];
    text += fmt::format("{},{:.6f}", static_cast<long long>(take.first_frame) + static_cast<long long>(f),
                        static_cast<double>(f) / take.rate);
    auto sample = [&](const glm::dvec3& p) {
      text += is_measured(p) ? fmt::format(",{},{},{}", p.x, p.y, p.z) : std::string(",,,");
    };
    if (options.extras) {
      text += ",0,0,0,1";  // the head's rotation, a quaternion
      sample(frame[0]);
      text += ",0.000125";
      for (int k = 0; k < body_markers; ++k) {
        // Motive fills an asset's expected marker positions even where the marker is occluded.
        const glm::dvec3& p = frame[static_cast<size_t>(k) % frame.size()];
        sample(is_measured(p) ? p + glm::dvec3(0.5) : glm::dvec3(1.0, 2.0, 3.0));
        text += ",1";
      }
    }
    for (const auto& p : frame) sample(p);
    if (options.extras)
      sample(f < frames / 2 ? glm::dvec3(100.0, 200.0, 300.0) : glm::dvec3(std::numeric_limits<double>::quiet_NaN()));
    text += "\n";
  }
  return text;
}

}  // namespace facewarp::test
