// The row runs of a splat disk must be exactly the pixels the per-pixel disk test accepts.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "visibility/splat_depth.h"

namespace pointvis {
namespace {

TEST(SplatDisk, RowRunsAreExactlyThePixelsInsideTheDisk) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-10, 74), radius(0.001f, 0.2f), depth(0.5f, 5);
  const int w = 64, h = 48;
  std::size_t disks = 0, pixels = 0;
  for (int k = 0; k < 20000; ++k) {
    const float u = pos(rng), v = pos(rng), z = depth(rng), r_world = radius(rng);
    Disk d;
    if (!disk_of(u, v, z, r_world, 100.0f, k % 7 == 0, w, h, d)) continue;
    ++disks;
    for (int y = d.y0; y <= d.y1; ++y) {
      int xa, xb;
      disk_row(d, y, xa, xb);
      const float dy = static_cast<float>(y) + 0.5f - v;
      for (int x = d.x0; x <= d.x1; ++x) {
        const float dx = static_cast<float>(x) + 0.5f - u;
        const bool expected = dx * dx + dy * dy <= d.r2 || (x == d.own_x && y == d.own_y);
        const bool in_run = x >= xa && x <= xb;
        ASSERT_EQ(in_run, expected) << "u " << u << " v " << v << " r2 " << d.r2 << " pixel " << x << "," << y;
        pixels += expected;
      }
    }
  }
  EXPECT_GT(disks, 10000u);
  EXPECT_GT(pixels, disks);  // most disks cover more than their own pixel
}

}  // namespace
}  // namespace pointvis
