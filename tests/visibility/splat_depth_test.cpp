// The row runs of a splat disk must be exactly the pixels the per-pixel disk test accepts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "test_support.h"
#include "pointvis/visibility.h"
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

// splat_disk_rows runs each row of a disk as 4-lane (or, in the fast path's AVX2 clone, 8-lane)
// vectors; the buffer it leaves must be the per-pixel rule's, to the bit: for narrow and wide disks,
// tilted and flat, near the image's right edge (where the lanes would leave the row), clipped to a
// band of rows.
template <int kRun>
void expect_rows_leave_the_per_pixel_rules_depths() {
  std::mt19937 rng(5);
  const int w = 37, h = 29;
  // Centres inside the image, as the callers splat only points in view (their own pixel is
  // written); the disks still reach past every edge.
  std::uniform_real_distribution<float> pos_x(0, static_cast<float>(w)), pos_y(0, static_cast<float>(h)),
      radius(0.001f, 0.12f), depth(0.5f, 5), slope(-0.3f, 0.3f);
  std::vector<float> fast(static_cast<std::size_t>(w) * h), rule(fast.size());
  std::size_t narrow = 0, wide = 0, at_edge = 0, changed = 0;  // one run of lanes, several, the scalar loop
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
    splat_disk_rows<kRun>(fast.data(), static_cast<std::size_t>(w), d, z, s, y0, y1);
    const bool fits =
        static_cast<std::size_t>(d.x0) + static_cast<std::size_t>(((d.x1 - d.x0) / kRun + 1) * kRun) <= static_cast<std::size_t>(w);
    (!fits ? at_edge : d.x1 - d.x0 < kRun ? narrow : wide) += 1;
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

TEST(SplatDisk, RowsLeaveThePerPixelRulesDepths) { expect_rows_leave_the_per_pixel_rules_depths<4>(); }
TEST(SplatDisk, RowsOf8LanesLeaveThePerPixelRulesDepths) { expect_rows_leave_the_per_pixel_rules_depths<8>(); }

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// The splat's slope is the depth gradient of the point's tangent plane on screen: a pixel's
// offset from the point, times the gradient, is how much deeper the plane lies along that pixel's
// ray, to first order (the plane's depth along the rays is c / (a u + b v + d), whose second-order
// term is about change^2 / depth). The depth there is the plane's, found by intersecting the ray
// (unproject, in double) with it. With
// lens distortion the slope is a secant over one disk radius, so it is compared over the same
// small offsets with a looser bound. Grazing planes are clamped to kMaxSplatRise disk radii of
// rise; no normal (zero or NaN) and no radius give no slope.
TEST(SplatSlope, IsTheTangentPlanesDepthGradientOnScreen) {
  std::vector<Camera> cameras = {test::look_at({0.3, 0.2, 3}, {0, 0, 0}, 640, 480),
                                 test::look_at({2.5, 1.5, 0.2}, {0, 0, 0}, 320, 240, 70)};
  Camera ortho = cameras[0];
  ortho.projection = Projection::orthographic;
  ortho.fx = ortho.fy = 200;
  cameras.push_back(ortho);
  Camera distorted = cameras[0];
  distorted.distortion = {0.05, -0.01, 0.001, 0.002, -0.001};
  cameras.push_back(distorted);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> coord(-1, 1), unit(-1, 1), offset(-1.5f, 1.5f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t compared = 0, clamped = 0, none = 0;
  for (const Camera& camera : cameras) {
    const detail::ProjectionMatrix P = detail::projection_matrix(camera);
    const bool orthographic = camera.projection == Projection::orthographic;
    const float f = static_cast<float>(std::min(camera.fx, camera.fy));
    const TowardsCamera towards = towards_camera(camera);
    for (int k = 0; k < 4000; ++k) {
      const Vec3f p{coord(rng), coord(rng), coord(rng)};
      float u, v, z;
      if (!detail::project_image(P, p, u, v, z)) continue;
      Vec3f n{unit(rng), unit(rng), unit(rng)};
      if (!(length(n) > 0.1f)) continue;
      n = normalize(n);
      // Small disks (a pixel or two across), as the dense clouds' where the secant and the
      // tangent meet.
      const float r_world = static_cast<float>(orthographic ? 1.5 / f : 1.5 * z / f);
      const float r = disk_radius_pixels(r_world, f, orthographic, z);
      const float r_pixels = std::sqrt(r * r);
      const Vec3f to_eye = normalize(towards(p));
      const double c = std::abs(dot(to_eye, n));
      const SplatSlope slope = splat_slope(P, orthographic, p, n, u, v, z, r_world, r_pixels);
      const float rise = std::sqrt(slope.gu * slope.gu + slope.gv * slope.gv) * r_pixels;
      if (c < 0.15) {
        // Steeper than the clamp allows (tan > 6.6 against a limit of 4 radii): held to it.
        ASSERT_NEAR(rise, kMaxSplatRise * r_world, 1e-4 * kMaxSplatRise * r_world) << "camera " << &camera - cameras.data();
        ++clamped;
        continue;
      }
      if (c < 0.4) continue;  // near the clamp: either side of it
      const Vec3d pd = to_double(p), nd = to_double(n);
      for (int t = 0; t < 4; ++t) {
        const double du = offset(rng), dv = offset(rng);
        // The plane's depth along the ray of (u + du, v + dv): unproject is affine in the depth.
        const auto off_plane = [&](double depth) { return dot(nd, unproject(camera, u + du, v + dv, depth) - pd); };
        const double a = off_plane(0), b = off_plane(1);
        const double plane_depth = -a / (b - a);
        const double linear = z + slope.gu * du + slope.gv * dv;
        const double change = std::abs(plane_depth - z);
        // The plane's depth is c / (a u + b v + d) along the rays: its second-order term is
        // about change^2 / depth. The secant with distortion also has the lens's curvature, and
        // the float rounding of its depth differences.
        const double bound = 2 * change * change / z + (P.distorted ? 0.05 * change + 4e-6 * z : 0.0) + 2e-6 * z;
        ASSERT_NEAR(linear, plane_depth, bound) << "camera " << &camera - cameras.data() << " point " << k;
        ++compared;
      }
    }
    // No normal, or no radius: a flat disk.
    const Vec3f p{0.1f, 0.2f, 0.1f};
    float u, v, z;
    ASSERT_TRUE(detail::project_image(P, p, u, v, z));
    for (const Vec3f n : {Vec3f{}, Vec3f{nan, 0, 1}}) {
      const SplatSlope s = splat_slope(P, orthographic, p, n, u, v, z, 0.01f, 2.0f);
      EXPECT_EQ(s.gu, 0.0f);
      EXPECT_EQ(s.gv, 0.0f);
      ++none;
    }
    const SplatSlope s = splat_slope(P, orthographic, p, Vec3f{1, 1, 0}, u, v, z, 0.0f, 2.0f);
    EXPECT_EQ(s.gu, 0.0f);
    EXPECT_EQ(s.gv, 0.0f);
  }
  EXPECT_GT(compared, 5000u);
  EXPECT_GT(clamped, 100u);
  EXPECT_EQ(none, 8u);
}

// The block loop (splat_slopes, vectorised) gives each point the slope splat_slope gives it alone,
// bit for bit, for the points that splat.
TEST(SplatSlope, BlockLoopMatchesThePointByPointSlope) {
  const Camera camera = test::look_at({0.3, 0.2, 3}, {0, 0, 0}, 640, 480);
  for (const bool orthographic : {false, true}) {
    Camera c = camera;
    if (orthographic) {
      c.projection = Projection::orthographic;
      c.fx = c.fy = 200;
    }
    const detail::ProjectionMatrix P = detail::projection_matrix(c);
    const float f = static_cast<float>(std::min(c.fx, c.fy));
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> coord(-1, 1);
    constexpr std::size_t n = 1000;
    std::vector<Vec3f> positions(n), normals(n);
    std::vector<std::uint32_t> pixel(n);
    std::vector<float> u(n), v(n), z(n), radii(n), gu(n), gv(n);
    for (std::size_t i = 0; i < n; ++i) {
      positions[i] = {coord(rng), coord(rng), coord(rng)};
      normals[i] = i % 17 == 0 ? Vec3f{} : Vec3f{coord(rng), coord(rng), coord(rng)};
      ASSERT_TRUE(detail::project_image(P, positions[i], u[i], v[i], z[i]));
      pixel[i] = i % 5 == 0 ? kNoPoint : 0;
      radii[i] = 0.002f * static_cast<float>(1 + i % 7);
    }
    splat_slopes(P, orthographic, f, positions.data(), normals.data(), pixel.data(), false, u.data(), v.data(), z.data(),
                 radii.data(), n, gu.data(), gv.data());
    for (std::size_t i = 0; i < n; ++i) {
      if (pixel[i] == kNoPoint) continue;
      const float r = disk_radius_pixels(radii[i], f, orthographic, z[i]);
      const SplatSlope s = splat_slope(P, orthographic, positions[i], normals[i], u[i], v[i], z[i], radii[i], std::sqrt(r * r));
      ASSERT_EQ(bits(gu[i]), bits(s.gu)) << "point " << i;
      ASSERT_EQ(bits(gv[i]), bits(s.gv)) << "point " << i;
    }
  }
}

}  // namespace
}  // namespace pointvis
