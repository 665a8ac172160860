// viridis, finite_range, colors_for_values and colors_for_mask against the map's published samples
// and values chosen so that each rule (ends, middle, clamping, non-finite) is hit exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "pointvis/color_map.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

double luma(Rgb8 c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

TEST(Viridis, EndsAndSamplesAreThePublishedColours) {
  EXPECT_EQ(viridis(0), (Rgb8{0x44, 0x01, 0x54}));
  EXPECT_EQ(viridis(1), (Rgb8{0xfd, 0xe7, 0x25}));
  EXPECT_EQ(viridis(4.0 / 9), (Rgb8{0x26, 0x82, 0x8e}));
  // Halfway between the samples at 4/9 and 5/9 (#26828e, #1f9e89): 34.5, 144, 139.5 rounded.
  EXPECT_EQ(viridis(0.5), (Rgb8{35, 144, 140}));
}

TEST(Viridis, ClampsAndMapsNaNToTheLowEnd) {
  EXPECT_EQ(viridis(-3), viridis(0));
  EXPECT_EQ(viridis(7), viridis(1));
  EXPECT_EQ(viridis(kNaN), viridis(0));
}

TEST(Viridis, LightnessRisesAlongTheMap) {
  // The property that makes it readable: brighter always means larger.
  double previous = -1;
  for (int i = 0; i <= 90; ++i) {
    const double l = luma(viridis(i / 90.0));
    EXPECT_GT(l, previous) << "t = " << i / 90.0;
    previous = l;
  }
}

TEST(FiniteRange, IgnoresValuesThatAreNotNumbers) {
  const std::vector<double> v{kNaN, 3, -2, kInf, 7, -kInf};
  const ValueRange r = finite_range(v);
  EXPECT_EQ(r.lo, -2);
  EXPECT_EQ(r.hi, 7);
  EXPECT_EQ(r.finite, 3u);
  EXPECT_EQ(finite_range(std::vector<double>{kNaN}).finite, 0u);
}

TEST(ColorsForValues, EndsMiddleAndMissingValues) {
  const std::vector<double> v{10, 20, 15, kNaN, 25};
  const std::vector<Rgb8> c = colors_for_values(v, {10, 20, 4});
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c[0], viridis(0));
  EXPECT_EQ(c[1], viridis(1));
  EXPECT_EQ(c[2], viridis(0.5));
  EXPECT_EQ(c[3], kNoValueColor);
  EXPECT_EQ(c[4], viridis(1));  // beyond the range: clamped
}

TEST(ColorsForValues, OneValueEverywhereGetsTheMiddleColour) {
  const std::vector<double> v{4, 4};
  EXPECT_EQ(colors_for_values(v, finite_range(v))[1], viridis(0.5));
}

TEST(ColorsForValues, RefusesABadRange) {
  const std::vector<double> v{1};
  EXPECT_THROW(colors_for_values(v, {2, 1, 1}), Error);
  EXPECT_THROW(colors_for_values(v, {0, kInf, 1}), Error);
}

TEST(ColorsForMask, SetAndUnset) {
  const std::vector<std::uint8_t> m{1, 0, 2};
  const std::vector<Rgb8> c = colors_for_mask(m);
  EXPECT_EQ(c[0], kVisibleColor);
  EXPECT_EQ(c[1], kHiddenColor);
  EXPECT_EQ(c[2], kVisibleColor);
}

}  // namespace
}  // namespace pointvis
