// libFuzzer target for constraint files: each input is refused with arap::Error or gives constraints
// whose indices lie in the mesh and whose targets are finite.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "arap/constraints.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr int vertices = 100;
  arap::Constraints c;
  try {
    c = arap::parse_constraints(std::string(reinterpret_cast<const char*>(data), size), vertices, "fuzz");
  } catch (const arap::Error&) {
    return 0;
  }
  for (int v : c.fixed)
    if (v < 0 || v >= vertices) std::abort();
  for (const arap::HandleTarget& h : c.handles)
    if (h.vertex < 0 || h.vertex >= vertices || !h.position.allFinite()) std::abort();
  return 0;
}
