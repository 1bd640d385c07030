// The procedural head of the embedded default scene: a smooth face shell (forehead to chin, ear to ear)
// with a mouth and two eye openings, texture coordinates, and a marker template laid out the way a
// facial motion-capture session places markers (mask ring, brows, eyelids, lips, cheeks, nose, midline).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace facewarp {

struct HeadOptions {
  double spacing_cm = 0.45;  // target edge length of the shell
  double lip_gap_cm = 0.12;  // half-height of the mouth opening at its centre
  // The mouth's hole closed, the lips touching along a contact line, so that they are one surface (as
  // closed-mouth scans are): the open head's vertices first, in order, then the contact line's; the
  // open head's triangles first, then those that close the mouth.
  bool closed_mouth = false;
  // A simple mouth interior behind the open mouth, appended after the face: a socket whose rim has its own
  // vertices at the places (and texture coordinates) of the lips' border, so the mouth stays open and the
  // socket can follow the lips, and two dental arches, closed bands behind the upper and the lower lip.
  // The mesh then names its parts as materials (face_groups): face, mouth_socket, upper_teeth, lower_teeth.
  bool mouth_interior = false;
};

struct TemplateMarker {
  std::string name;     // unique; left/right partners end in _L / _R (performer's left = +x)
  glm::dvec3 position;  // on the surface of the generated mesh, cm
};

struct TemplateBoundary {
  std::string name;
  std::string kind;                  // "mask", "mouth", "eye" or "midline"
  std::vector<std::string> markers;  // in order; loops are closed implicitly, the midline is open
};

struct ProceduralHead {
  Mesh mesh;                          // with per-corner UVs
  int face_vertices = 0;              // the face's vertices come first
  std::array<int, 2> socket{-1, -1};  // the mouth interior's vertex ranges [first, last]; -1 without one
  std::array<int, 2> upper_teeth{-1, -1}, lower_teeth{-1, -1};
  std::vector<TemplateMarker> markers;
  std::vector<TemplateBoundary> boundaries;
};

// Deterministic: the same options give bit-identical output on every run and machine.
ProceduralHead make_procedural_head(const HeadOptions& options = {});

}  // namespace facewarp
