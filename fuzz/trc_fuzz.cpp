// Fuzz target: the TRC reader on arbitrary text. A take it accepts must be consistent, and when it can
// be written, writing it and reading it back must give it again.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "fuzz/take_checks.h"
#include "geometry/trc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto take = facewarp::parse_trc(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.trc");
  if (!take) return 0;
  facewarp::fuzz::check_consistent(*take);
  std::string text;
  try {
    text = facewarp::trc_text(*take, "fuzz.trc");
  } catch (const std::invalid_argument&) {
    return 0;  // e.g. a name with surrounding spaces, which the writer refuses
  }
  auto again = facewarp::parse_trc(text, "again.trc");
  if (!again) std::abort();
  facewarp::fuzz::check_same(*take, *again);
  return 0;
}
