// The procedural head of the embedded default scene: a smooth face shell (forehead to chin, ear to ear)
// with a mouth and two eye openings, texture coordinates, and a marker template laid out the way a
// facial motion-capture session places markers (mask ring, brows, eyelids, lips, cheeks, nose, midline).
#pragma once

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
  Mesh mesh;  // with per-corner UVs
  std::vector<TemplateMarker> markers;
  std::vector<TemplateBoundary> boundaries;
};

// Deterministic: the same options give bit-identical output on every run and machine.
ProceduralHead make_procedural_head(const HeadOptions& options = {});

}  // namespace facewarp
