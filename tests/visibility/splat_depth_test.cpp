// The row runs of a splat disk must be exactly the pixels the per-pixel disk test accepts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "test_support.h"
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

// splat_disk_rows runs each row of a disk as 4-lane vectors; the buffer it leaves must be the
// per-pixel rule's, to the bit: for narrow and wide disks, tilted and flat, near the image's right
// edge (where the lanes would leave the row), clipped to a band of rows.
TEST(SplatDisk, RowsLeaveThePerPixelRulesDepths) {
  std::mt19937 rng(5);
  const int w = 37, h = 29;
  // Centres inside the image, as the callers splat only points in view (their own pixel is
  // written); the disks still reach past every edge.
  std::uniform_real_distribution<float> pos_x(0, static_cast<float>(w)), pos_y(0, static_cast<float>(h)),
      radius(0.001f, 0.12f), depth(0.5f, 5), slope(-0.3f, 0.3f);
  std::vector<float> fast(static_cast<std::size_t>(w) * h), rule(fast.size());
  std::size_t narrow = 0, wide = 0, at_edge = 0, changed = 0;  // one run of 4 lanes, several, the scalar loop
  for (int k = 0; k < 5000; ++k) {
    const float u = pos_x(rng), v = pos_y(rng), z = depth(rng);
    Disk d;
    if (!disk_of(u, v, z, radius(rng), 100.0f, false, w, h, d)) continue;
    // Each disk on a buffer of its own, of depths around its own and some empty pixels, so that
    // every pixel it should or should not take shows.
    for (float& p : rule) p = k % 2 == 0 && rng() % 4 == 0 ? std::numeric_limits<float>::infinity() : depth(rng);
    fast = rule;
    const std::vector<float> before = rule;
    const SplatSlope s = k % 3 == 0 ? SplatSlope{} : SplatSlope{slope(rng), slope(rng)};
    const int y0 = k % 5 == 0 ? std::max(d.y0, 10) : d.y0, y1 = k % 7 == 0 ? std::min(d.y1, 20) : d.y1;
    splat_disk_rows(fast.data(), static_cast<std::size_t>(w), d, z, s, y0, y1);
    const bool fits = static_cast<std::size_t>(d.x0) + static_cast<std::size_t>(((d.x1 - d.x0) / 4 + 1) * 4) <= static_cast<std::size_t>(w);
    (!fits ? at_edge : d.x1 - d.x0 < 4 ? narrow : wide) += 1;
    for (int y = y0; y <= y1; ++y)
      for (int x = d.x0; x <= d.x1; ++x) {
        const float dx = static_cast<float>(x) + 0.5f - d.u, dy = static_cast<float>(y) + 0.5f - d.v;
        float& p = rule[static_cast<std::size_t>(y) * w + x];
        if (dx * dx + dy * dy <= d.r2) p = std::min(p, z + s.gu * dx + s.gv * dy);
      }
    if (d.own_y >= y0 && d.own_y <= y1) {
      float& own = rule[static_cast<std::size_t>(d.own_y) * w + d.own_x];
      own = std::min(own, z);
    }
    for (std::size_t p = 0; p < fast.size(); ++p) {
      ASSERT_EQ(std::memcmp(&fast[p], &rule[p], sizeof(float)), 0) << "disk " << k << " pixel " << p;
      changed += rule[p] != before[p];
    }
  }
  EXPECT_GT(narrow, 500u);
  EXPECT_GT(wide, 200u);
  EXPECT_GT(at_edge, 500u);
  EXPECT_GT(changed, 10000u);
}

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// The fast path works the slopes out for a block at once (splat_slope_lane, vectorised); the
// reference splat and the streamed path call splat_slope per point. They must agree to the bit,
// on ordinary normals and on the ones each early return of splat_slope is there for: zero, NaN,
// infinite, edge-on to the camera, tangent points behind it, rises that get clamped.
TEST(SplatSlope, BlockLanesMatchTheScalarSlopeBitForBit) {
  std::vector<Camera> cameras = {test::look_at({0.3, 0.2, 3}, {0, 0, 0}, 640, 480),
                                 test::look_at({2.5, 1.5, 0.2}, {0, 0, 0}, 320, 240, 70)};
  Camera ortho = cameras[0];
  ortho.projection = Projection::orthographic;
  cameras.push_back(ortho);
  Camera distorted = cameras[0];
  distorted.distortion = {0.05, -0.01, 0.001, 0.002, -0.001};
  cameras.push_back(distorted);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> coord(-1.5f, 1.5f), unit(-1, 1), radius(0.0005f, 0.6f);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::size_t sloped = 0, clamped = 0, zero = 0;
  for (const Camera& camera : cameras) {
    const detail::ProjectionMatrix P = detail::projection_matrix(camera);
    const bool orthographic = camera.projection == Projection::orthographic;
    const float f = static_cast<float>(std::min(camera.fx, camera.fy));
    const TowardsCamera towards = towards_camera(camera);
    for (int k = 0; k < 20000; ++k) {
      const Vec3f p{coord(rng), coord(rng), coord(rng)};
      Vec3f n{unit(rng), unit(rng), unit(rng)};
      switch (k % 10) {
        case 0: n = {}; break;
        case 1: n.y = nan; break;
        case 2: n.x = inf; break;
        case 3: n = cross(towards(p), Vec3f{0, 1, 0}); break;  // edge-on: the ray lies in the plane
        case 4: n = {0, 0, 1}; break;                      // axis-aligned: ties in the axis choice
        case 5: n = {1, 1, 0}; break;
        default: break;
      }
      float u, v, z;
      if (!detail::project_image(P, p, u, v, z)) continue;
      const float r_world = k % 13 == 0 ? 0.0f : radius(rng);
      const float r = disk_radius_pixels(r_world, f, orthographic, z);
      const float r_pixels = std::sqrt(r * r);
      const SplatSlope scalar = splat_slope(P, p, n, u, v, z, r_world, r_pixels);
      float gu, gv;
      if (P.distorted)
        splat_slope_lane<true>(P, p, n, u, v, z, r_world, r_pixels, gu, gv);
      else
        splat_slope_lane<false>(P, p, n, u, v, z, r_world, r_pixels, gu, gv);
      ASSERT_EQ(bits(gu), bits(scalar.gu)) << "camera " << &camera - cameras.data() << " point " << k;
      ASSERT_EQ(bits(gv), bits(scalar.gv)) << "camera " << &camera - cameras.data() << " point " << k;
      const float rise = std::sqrt(gu * gu + gv * gv) * r_pixels;
      sloped += gu != 0 || gv != 0;
      zero += gu == 0 && gv == 0;
      clamped += rise > 0.999f * kMaxSplatRise * r_world && rise > 0;
    }
  }
  // Each kind of answer occurs, so the comparison covers every branch of splat_slope.
  EXPECT_GT(sloped, 10000u);
  EXPECT_GT(zero, 5000u);
  EXPECT_GT(clamped, 100u);
}

}  // namespace
}  // namespace pointvis
