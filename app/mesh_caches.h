// Baked takes as point caches that other applications read, written frame by frame while baking (memory
// independent of the take's length; the file appears, whole, when the last frame is in):
//   PC2  (Blender's Mesh Cache modifier, 3ds Max, Maya through a plug-in): "POINTCACHE2\0", version 1,
//        vertex count, start frame, frames between samples (1), sample count; then float x y z per vertex
//        per frame, little-endian. The format has no field for the frame rate.
//   MDD  (Houdini, Blender, 3ds Max, LightWave): big-endian int frame count, int vertex count, one float
//        time in seconds per frame (frame i at i / rate), then float x y z per vertex per frame.
//   USDA (Houdini, Maya-USD, Omniverse, Unreal): a text USD layer with upAxis, metersPerUnit, the take's
//        frame range and rate, one Mesh prim holding the rest topology (the input's polygons and, when the
//        mesh has them, face-varying UVs) and its points as time samples keyed by the take's frame numbers.
#pragma once

#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include <glm/vec3.hpp>

#include "geometry/expected.h"
#include "geometry/mesh.h"

namespace facewarp {

enum class CacheFormat { pc2, mdd, usda };

// What a cache says about its take, beyond the positions.
struct CacheInfo {
  int frames = 0;       // how many frames will be added
  int first_frame = 1;  // the take's frame number of the first one
  double rate = 30.0;   // frames per second
  char up_axis = 'Y';   // 'Y' or 'Z' (USD's upAxis)
  double meters_per_unit = 0.01;
};

class PointCacheWriter {
 public:
  virtual ~PointCacheWriter() = default;
  // One frame's positions, the mesh's vertex count of them, in the order given by the mesh.
  virtual Expected<bool> add(std::span<const glm::dvec3> positions) = 0;
  // After the last frame: checks that `frames` frames came and puts the file in place.
  virtual Expected<bool> finish() = 0;
};

// Opens PATH (written as PATH.tmp-PID until finish()). `mesh` gives the vertex count and, for USD, the
// topology and the rest positions.
Expected<std::unique_ptr<PointCacheWriter>> open_point_cache(CacheFormat format, const std::filesystem::path& path,
                                                             const Mesh& mesh, const CacheInfo& info);

// The cache's file name in a bake folder: take.pc2, take.mdd, take.usda.
const char* cache_file_name(CacheFormat format);

}  // namespace facewarp
