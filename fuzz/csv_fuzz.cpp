// Fuzz target: the CSV take reader on arbitrary text. A take it accepts must be consistent, and when it
// can be written, writing it and reading it back must give it again.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "fuzz/take_checks.h"
#include "geometry/mocap_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto take = facewarp::parse_csv_take(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.csv");
  if (!take) return 0;
  facewarp::fuzz::check_consistent(*take);
  std::string text;
  try {
    text = facewarp::csv_take_text(*take);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  auto again = facewarp::parse_csv_take(text, "again.csv");
  if (!again) std::abort();
  facewarp::fuzz::check_same(*take, *again);
  return 0;
}
