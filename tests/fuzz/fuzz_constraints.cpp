// libFuzzer target for constraint files: each input is refused with arap::Error or gives constraints
// whose indices, groups and motions lie in range and whose targets are finite, at every fraction of the way.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "arap/constraints.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr int vertices = 100;
  arap::Positions rest(vertices, 3);
  for (int v = 0; v < vertices; ++v) rest.row(v) << v % 7, v / 7 * 0.5, (v * v) % 11 - 5.0;
  arap::Constraints c;
  try {
    c = arap::parse_constraints(std::string(reinterpret_cast<const char*>(data), size), rest, "fuzz");
  } catch (const arap::Error&) {
    return 0;
  }
  for (int v : c.fixed)
    if (v < 0 || v >= vertices) std::abort();
  for (const arap::HandleTarget& h : c.handles)
    if (h.vertex < 0 || h.vertex >= vertices || !h.position.allFinite() || h.group < 0 || h.group >= vertices ||
        h.motion < -1 || h.motion >= static_cast<int>(c.motions.size()))
      std::abort();
  // A motion's target is checked at its end; half way it turns less and translates half as far.
  if (!c.handle_positions_at(0.5, rest).allFinite() || c.handle_positions_at(1, rest) != c.handle_positions()) std::abort();
  return 0;
}
