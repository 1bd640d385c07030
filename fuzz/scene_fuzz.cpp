// Fuzz target: the scene reader on arbitrary text (JSON of any shape and depth). A scene it accepts must
// be written and read back as the same scene.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "app/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto scene = facewarp::parse_scene(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json");
  if (!scene) return 0;
  auto again = facewarp::parse_scene(facewarp::scene_json(*scene), "fuzz.json");
  if (!again || !(*again == *scene)) std::abort();
  return 0;
}
