// The heat map's colours: viridis at its published stops, lightness rising all the way (the property
// that makes it readable), the packing both rasters unpack, the auto scale, and state colours winning.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/render/heat_map.h"
#include "shared.h"

namespace engine {
namespace {

std::array<int, 3> bytes(const std::array<float, 3>& c) {
  return {static_cast<int>(std::lround(c[0] * 255)), static_cast<int>(std::lround(c[1] * 255)),
          static_cast<int>(std::lround(c[2] * 255))};
}

TEST(HeatMap, ViridisAtItsStops) {
  EXPECT_EQ(bytes(viridis(0.0)), (std::array<int, 3>{0x44, 0x01, 0x54}));
  EXPECT_EQ(bytes(viridis(0.5)), (std::array<int, 3>{0x21, 0x91, 0x8c}));
  EXPECT_EQ(bytes(viridis(1.0)), (std::array<int, 3>{0xfd, 0xe7, 0x25}));
  EXPECT_EQ(bytes(viridis(0.25)), (std::array<int, 3>{0x3b, 0x52, 0x8b}));
  EXPECT_EQ(bytes(viridis(-3.0)), bytes(viridis(0.0)));
  EXPECT_EQ(bytes(viridis(7.0)), bytes(viridis(1.0)));
  EXPECT_EQ(bytes(viridis(std::nan(""))), bytes(viridis(0.0)));
}

TEST(HeatMap, LightnessRisesFromRigidToTheTop) {
  double last = -1;
  for (int k = 0; k <= 256; ++k) {
    const std::array<float, 3> c = viridis(k / 256.0);
    const double luminance = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    EXPECT_GT(luminance, last) << "at t = " << k / 256.0;
    last = luminance;
  }
}

TEST(HeatMap, ColoursPackIntoTheFlagsAndStateWins) {
  const std::uint32_t f = coloured_flags({1.0f, 0.5f, 0.0f});
  EXPECT_EQ(f & 0xffu, VERTEX_COLOURED);
  EXPECT_EQ((f >> 8) & 0xffu, 255u);
  EXPECT_EQ((f >> 16) & 0xffu, 128u);
  EXPECT_EQ(f >> 24, 0u);
  std::vector<std::uint32_t> flags = {0, VERTEX_FIXED, VERTEX_HANDLE, VERTEX_HOVERED, 0};
  colour_vertices({0.0, 1.0, 1.0, 1.0, 2.0}, 2.0, flags);
  EXPECT_EQ(flags[0], coloured_flags(viridis(0.0)));
  EXPECT_EQ(flags[1], VERTEX_FIXED);
  EXPECT_EQ(flags[2], VERTEX_HANDLE);
  EXPECT_EQ(flags[3], VERTEX_HOVERED);
  EXPECT_EQ(flags[4], coloured_flags(viridis(1.0)));
}

TEST(HeatMap, AutoScaleIsThe99thPercentile) {
  std::vector<double> v;
  for (int k = 100; k >= 1; --k) v.push_back(k);
  EXPECT_EQ(auto_scale(v), 99.0);
  v.push_back(1e9);  // one spike does not set the scale
  EXPECT_LT(auto_scale(v), 101.0);
  EXPECT_GT(auto_scale(std::vector<double>(10, 0.0)), 0.0) << "a rigid pose still has a scale to divide by";
}

}  // namespace
}  // namespace engine
