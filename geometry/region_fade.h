// The band beyond a deformer's region over which its field fades to the head's rigid motion, so that no
// step shows where the region meets the rigid head (the jaw line, under-chin and neck move as skin does
// when the jaw opens, less the farther they are from the region). Distances are taken along the mesh's
// edges, UV seams joined, from the region and from the markers' own triangles (a marker on the region's
// border keeps its full pull); a vertex at distance d keeps the share 1 − smoothstep(d / width) of the
// field, which meets the region and the rigid head with zero slope.
//
// Through an opening (a mouth or an eye loop) the band is as deep as the opening is small: the region's
// border by a loop (its inner lips, its eyelids' rims) fades over a quarter of the loop's size, so that
// the band does not run on into the mouth's socket and join the upper lip to the lower one there.
#pragma once

#include <span>
#include <vector>

#include "geometry/mesh.h"

namespace facewarp {

struct RegionFade {
  std::vector<bool> covered;  // per file vertex: in the region, on a marker's triangle, or in the band
  std::vector<double> keep;   // per file vertex: 1 in the region and on the markers' triangles, 0 beyond the band
  int band_vertices = 0;      // covered vertices beyond the region and the markers' triangles
};

// region: per file vertex, or empty for every vertex (then nothing lies beyond it); width in mesh units,
// > 0. Markers' triangles must be on the mesh. openings: the mouth and eye loops, each its points in
// order (closed).
RegionFade fade_beyond_region(const Mesh& mesh, const std::vector<bool>& region, std::span<const SurfacePoint> markers,
                              double width, std::span<const std::vector<glm::dvec3>> openings = {});

}  // namespace facewarp
