// Internal: a depth buffer of screen-aligned disks, one per point.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/visibility.h"
#include "core/projection.h"

namespace pointvis {

/// Per pixel, the nearest depth any candidate point's splat writes there: its disk of
/// `world_radius` (or of `point_radii[i]` where given: one per point) projected at the point's
/// depth, at least half a pixel, covering the pixel centre, at the depth of the point's tangent
/// plane there when `normals` are given (splat_slope), else at the point's own depth; +inf elsewhere.
std::vector<float> splat_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                                      std::span<const std::uint8_t> candidates, float world_radius,
                                      std::span<const float> point_radii = {}, std::span<const Vec3f> normals = {});

/// The disk of one point, shared by splat_depth_buffer and the fast path so they cover the same
/// pixels: the pixels (x, y) whose centre lies within the disk of world radius `r_world` around the
/// image point (u, v) at depth z, i.e. (x + 0.5 - u)^2 + (y + 0.5 - v)^2 <= r^2 in float, plus the
/// point's own pixel whatever the radius. `f` = min(fx, fy); r = r_world f / z (r_world f for
/// orthographic), clamped to [0.5, 64] pixels.
struct Disk {
  float u, v, r2;
  int x0, x1, y0, y1;  ///< bounding square, clipped to the image
  int own_x, own_y;
};
/// The least and most radius of a disk in pixels (disk_radius_pixels).
inline constexpr float kMinSplatPixels = 0.5f, kMaxSplatPixels = 64.0f;
/// disk_of's radius in pixels: r_world f / z (r_world f for orthographic), clamped to [0.5, 64].
/// The projection is a template argument for the block loops: a division under a condition is a
/// branch the vectoriser will not take.
template <bool Orthographic>
inline float disk_radius_pixels(float r_world, float f, float z) {
  const float r = Orthographic ? r_world * f : r_world * f / z;
  return std::min(std::max(r, kMinSplatPixels), kMaxSplatPixels);
}
inline float disk_radius_pixels(float r_world, float f, bool orthographic, float z) {
  return orthographic ? disk_radius_pixels<true>(r_world, f, z) : disk_radius_pixels<false>(r_world, f, z);
}
inline bool disk_of(float u, float v, float z, float r_world, float f, bool orthographic, int w, int h, Disk& d) {
  const float r = disk_radius_pixels(r_world, f, orthographic, z);
  if (!(u > -r && v > -r && u < static_cast<float>(w) + r && v < static_cast<float>(h) + r)) return false;
  d.u = u;
  d.v = v;
  d.r2 = r * r;
  d.x0 = std::max(0, static_cast<int>(std::floor(u - r)));
  d.x1 = std::min(w - 1, static_cast<int>(std::floor(u + r)));
  d.y0 = std::max(0, static_cast<int>(std::floor(v - r)));
  d.y1 = std::min(h - 1, static_cast<int>(std::floor(v + r)));
  d.own_x = static_cast<int>(u);
  d.own_y = static_cast<int>(v);
  return true;
}

/// The disks (disk_of) of a block of at most kCapacity points, one array per field (block_disks).
struct BlockDisks {
  static constexpr std::size_t kCapacity = 256;
  float r2[kCapacity];
  std::int32_t x0[kCapacity], x1[kCapacity], y0[kCapacity], y1[kCapacity], own_x[kCapacity], own_y[kCapacity];
  std::int32_t splats[kCapacity];  ///< -1 where the point splats and its disk reaches the image, else 0
};

/// disk_of for points [0, n) of a block, n <= BlockDisks::kCapacity, as one loop that the compiler
/// vectorises: the same disks point by point, for the points that splat (pixel[k] != kNoPoint,
/// and with `back_points_in_view` also those whose u[k] is not NaN) at image coordinates u, v,
/// depth z and world radius radii[k]. The fast path's and the streamed pass's splat loops run it
/// before they take the disks one by one: worked out point by point inside those loops, where a
/// dense cloud's disks are a few pixels (their rows a few vector operations each), the disks took
/// about a third of the splat's time. GCC 12 (with its default -ftrapping-math) keeps a loop
/// scalar that selects floats on a float comparison or converts floor()s to int, so:
/// - the radius's clamp to [0.5, 64] (disk_radius_pixels) is an integer min and max of its bit
///   pattern, which orders like the float for the radii of the points that splat: never negative
///   nor NaN (their depth is positive, the splat radii in world units finite and not negative);
/// - floor becomes the conversion's truncation: max(0, floor(x)) is max(0, trunc(x)) for every
///   finite x (the two differ only below 0, where both clamp to 0), and u + r, v + r are positive
///   for a point in view (u, v >= 0), where truncation is floor;
/// - the selects are masks on the bit patterns: the others' u, v, r become +0 before their
///   conversions to int (undefined for a NaN).
template <bool Orthographic>
inline __attribute__((always_inline)) void block_disks_of(std::size_t n, const std::uint32_t* __restrict pixel,
                                                          bool back_points_in_view, const float* __restrict u_in,
                                                          const float* __restrict v_in, const float* __restrict z,
                                                          const float* __restrict radii, float f, int w, int h,
                                                          BlockDisks& __restrict out) {
  const std::int32_t back = back_points_in_view ? -1 : 0;
  const float W = static_cast<float>(w), H = static_cast<float>(h);
  const std::int32_t last_x = w - 1, last_y = h - 1;
  const std::int32_t least = std::bit_cast<std::int32_t>(kMinSplatPixels), most = std::bit_cast<std::int32_t>(kMaxSplatPixels);
  for (std::size_t k = 0; k < n; ++k) {
    const float u = u_in[k], cv = v_in[k];
    const float unclamped = Orthographic ? radii[k] * f : radii[k] * f / z[k];
    std::int32_t rb;
    std::memcpy(&rb, &unclamped, sizeof rb);
    rb = std::min(std::max(rb, least), most);
    float r;
    std::memcpy(&r, &rb, sizeof r);
    const std::int32_t candidate = pixel[k] != kNoPoint ? -1 : 0;
    const std::int32_t in_view = u == u ? -1 : 0;
    const std::int32_t reaches = (u > -r ? -1 : 0) & (cv > -r ? -1 : 0) & (u < W + r ? -1 : 0) & (cv < H + r ? -1 : 0);
    const std::int32_t ok = (candidate | (back & in_view)) & reaches;
    std::int32_t ub, vb;
    std::memcpy(&ub, &u, sizeof ub);
    std::memcpy(&vb, &cv, sizeof vb);
    ub &= ok;
    vb &= ok;
    rb &= ok;
    float us, vs, rs;
    std::memcpy(&us, &ub, sizeof us);
    std::memcpy(&vs, &vb, sizeof vs);
    std::memcpy(&rs, &rb, sizeof rs);
    out.r2[k] = r * r;
    out.x0[k] = std::max(std::int32_t{0}, static_cast<std::int32_t>(us - rs));
    out.x1[k] = std::min(last_x, static_cast<std::int32_t>(us + rs));
    out.y0[k] = std::max(std::int32_t{0}, static_cast<std::int32_t>(vs - rs));
    out.y1[k] = std::min(last_y, static_cast<std::int32_t>(vs + rs));
    out.own_x[k] = static_cast<std::int32_t>(us);
    out.own_y[k] = static_cast<std::int32_t>(vs);
    out.splats[k] = ok;
  }
}
/// block_disks_of for either projection.
inline __attribute__((always_inline)) void block_disks(std::size_t n, const std::uint32_t* pixel, bool back_points_in_view,
                                                       const float* u, const float* v, const float* z, const float* radii,
                                                       float f, bool orthographic, int w, int h, BlockDisks& out) {
  if (orthographic)
    block_disks_of<true>(n, pixel, back_points_in_view, u, v, z, radii, f, w, h, out);
  else
    block_disks_of<false>(n, pixel, back_points_in_view, u, v, z, radii, f, w, h, out);
}
/// Disk k of a block (block_disks), at image coordinates (u, v).
inline Disk block_disk(const BlockDisks& disks, std::size_t k, float u, float v) {
  return Disk{u, v, disks.r2[k], disks.x0[k], disks.x1[k], disks.y0[k], disks.y1[k], disks.own_x[k], disks.own_y[k]};
}

/// How a splat's depth changes across its disk: depth(x, y) = z + gu * dx + gv * dy with
/// dx = x + 0.5 - u, dy = y + 0.5 - v (pixel centres), so that a surface seen at a grazing angle
/// (a floor from a low camera) is covered at its own depth rather than at each splat's centre
/// depth, which a screen-aligned disk of constant depth puts in front of the surface's farther
/// points: the visibility pass of surface splatting with oriented splats (Zwicker et al. 2001),
/// linearised over the disk. The gradient is that of the tangent plane at the point (splat_slope_lane
/// has the closed form); it is held to a depth change of kMaxSplatRise disk radii across the disk
/// (a normal within 76 degrees of the ray, as the tolerance's widening), so that points at a
/// silhouette, whose normals are edge-on, do not throw their splats far in front. Zero (a flat
/// disk) without a normal or a radius, or where the plane is edge-on.
struct SplatSlope {
  float gu = 0, gv = 0;
};
inline constexpr float kMaxSplatRise = 4.0f;

/// The splat slope of one point, with every test written as a select so that the loops running it
/// over a block of points (splat_slopes, in the first pass of the fast and streamed paths) vectorise;
/// splat_slope below is this same function, so every path gets the same gradient bit for bit. `P`
/// is any type with ProjectionMatrix's member names; Distorted must be P.distorted, Orthographic
/// the camera's projection (distortion is for perspective cameras only, camera.h).
///
/// Without distortion the tangent plane's gradient in closed form: with the normal in the camera
/// frame, n = R n_world, and the point's normalised image coordinates x = (u - cx) / fx,
/// y = (v - cy) / fy, the plane through the point is n . q = depth * (n.x x + n.y y + n.z), so
/// along the plane depth = c / (n.x x + n.y y + n.z) and at the point d depth / du = -z n.x /
/// (fx s), d depth / dv = -z n.y / (fy s) with s = n.x x + n.y y + n.z; orthographic: -n.x /
/// (fx n.z), -n.y / (fy n.z). It replaced the slope through the images of two points of the plane
/// one disk radius away (two more projections, two cross products and normalisations per point):
/// the 10^6-point dragon at 1024^2, surface mode, one thread, 23.6 -> 20.8 ms a view
/// (bench/visible_mask_bench.cpp; docs/performance.md), the accuracy cases' F1 the same to 1e-4.
/// With distortion that construction stays (the lens's Jacobian is not folded in): the images of
/// two tangent points one disk radius from p, and the gradient that maps their offsets to their
/// depth changes.
template <bool Distorted, bool Orthographic, class Rows>
inline __attribute__((always_inline)) void splat_slope_lane(const Rows& P, Vec3f p, Vec3f n, float u, float v, float z,
                                                            float r_world, float r_pixels, float& gu_out, float& gv_out) {
  // Every operation runs unconditionally and each test becomes a select of the result on one
  // float comparison: a division under a condition, a cross product specialised per axis or a
  // combination of boolean masks each keeps GCC from vectorising the loop.
  const float nn = n.x * n.x + n.y * n.y + n.z * n.z;
  float gu, gv;
  // With distortion: the tangent points' depths (both must be in front of the camera) and the
  // determinant of their image offsets (not on one line through p's image).
  float z1 = 1, z2 = 1, det = 1;
  if constexpr (!Distorted) {
    const float nx = P.r[0] * n.x + P.r[1] * n.y + P.r[2] * n.z;
    const float ny = P.r[3] * n.x + P.r[4] * n.y + P.r[5] * n.z;
    const float nz = P.r[6] * n.x + P.r[7] * n.y + P.r[8] * n.z;
    float s, depth_factor;
    if constexpr (Orthographic) {
      s = nz;
      depth_factor = 1;
    } else {
      s = (nx * ((u - P.cx) / P.fx) + ny * ((v - P.cy) / P.fy)) + nz;
      depth_factor = z;
    }
    gu = -(depth_factor * nx) / (P.fx * s);
    gv = -(depth_factor * ny) / (P.fy * s);
  } else {
    const float ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
    const bool pick_x = (ax <= ay) & (ax <= az), pick_y = ay <= az;
    const Vec3f cx = cross(n, Vec3f{1, 0, 0}), cy = cross(n, Vec3f{0, 1, 0}), cz = cross(n, Vec3f{0, 0, 1});
    const Vec3f c{pick_x ? cx.x : pick_y ? cy.x : cz.x, pick_x ? cx.y : pick_y ? cy.y : cz.y,
                  pick_x ? cx.z : pick_y ? cy.z : cz.z};
    const auto unit = [](Vec3f a) {
      const float l = std::sqrt(dot(a, a));
      const float qx = a.x / l, qy = a.y / l, qz = a.z / l;
      return Vec3f{l > 0 ? qx : 0.0f, l > 0 ? qy : 0.0f, l > 0 ? qz : 0.0f};
    };
    const Vec3f t1 = unit(c);
    const Vec3f t2 = unit(cross(n, t1));
    const Vec3f q1 = p + t1 * r_world, q2 = p + t2 * r_world;
    z1 = detail::camera_depth(P, q1);
    z2 = detail::camera_depth(P, q2);
    float u1, v1, u2, v2;
    detail::image_coordinates<true>(P, q1, u1, v1);
    detail::image_coordinates<true>(P, q2, u2, v2);
    const float du1 = u1 - u, dv1 = v1 - v, dz1 = z1 - z, du2 = u2 - u, dv2 = v2 - v, dz2 = z2 - z;
    det = du1 * dv2 - du2 * dv1;
    gu = (dz1 * dv2 - dz2 * dv1) / det;
    gv = (du1 * dz2 - du2 * dz1) / det;
  }
  (void)p;
  const float rise = std::sqrt(gu * gu + gv * gv) * r_pixels, limit = kMaxSplatRise * r_world;
  const float scale = limit / rise, gu_clamped = gu * scale, gv_clamped = gv * scale;
  const bool finite_rise = (rise - rise) == 0;
  // Past the limit: clamped when the rise is finite (an edge-on plane's is not: none).
  gu = rise <= limit ? gu : finite_rise ? gu_clamped : 0.0f;
  gv = rise <= limit ? gv : finite_rise ? gv_clamped : 0.0f;
  // No slope without a normal or a radius (nor, with distortion, without both tangent points in
  // front and apart on screen).
  gu = nn > 0 ? gu : 0.0f;
  gv = nn > 0 ? gv : 0.0f;
  gu = r_world > 0 ? gu : 0.0f;
  gv = r_world > 0 ? gv : 0.0f;
  gu = r_pixels > 0 ? gu : 0.0f;
  gv = r_pixels > 0 ? gv : 0.0f;
  gu = z1 > 0 ? gu : 0.0f;
  gv = z1 > 0 ? gv : 0.0f;
  gu = z2 > 0 ? gu : 0.0f;
  gv = z2 > 0 ? gv : 0.0f;
  gu_out = std::abs(det) > 1e-12f ? gu : 0.0f;
  gv_out = std::abs(det) > 1e-12f ? gv : 0.0f;
}

/// One point's splat slope (splat_slope_lane), for the loops that splat point by point (the
/// reference splat_depth_buffer).
inline SplatSlope splat_slope(const detail::ProjectionMatrix& P, bool orthographic, Vec3f p, Vec3f n, float u, float v,
                              float z, float r_world, float r_pixels) {
  SplatSlope s;
  if (P.distorted)
    splat_slope_lane<true, false>(P, p, n, u, v, z, r_world, r_pixels, s.gu, s.gv);
  else if (orthographic)
    splat_slope_lane<false, true>(P, p, n, u, v, z, r_world, r_pixels, s.gu, s.gv);
  else
    splat_slope_lane<false, false>(P, p, n, u, v, z, r_world, r_pixels, s.gu, s.gv);
  return s;
}

/// splat_slope of points [0, n) of a block, at SIMD width (splat_slope_lane, compiled for the
/// x86-64 baseline and for AVX2): gu[k], gv[k] for the points that splat (pixel[k] != kNoPoint,
/// and with `back_points_in_view` also those whose u[k] is not NaN), from their image coordinates,
/// depths and world splat radii as disk_of takes them; the entries of the others are left as they
/// were or set to a meaningless value. `positions` and `normals` point at the block's first point.
/// The fast path (compute_visible_mask) and the streamed passes splat with these.
void splat_slopes(const detail::ProjectionMatrix& P, bool orthographic, float f, const Vec3f* positions,
                  const Vec3f* normals, const std::uint32_t* pixel, bool back_points_in_view, const float* u,
                  const float* v, const float* z, const float* radii, std::size_t n, float* gu, float* gv);

/// splat_disk_rows for a disk of any width, less the own pixel.
inline void splat_disk_rows_wide(float* front, std::size_t w, const Disk& d, float z, SplatSlope slope, int y0, int y1) {
  for (int y = y0; y <= y1; ++y) {
    // disk_row's test on every pixel of the bounding square's row, as selects: for the small
    // disks of dense clouds this beats finding the run's ends.
    const float dy = static_cast<float>(y) + 0.5f - d.v;
    const float dy2 = dy * dy;
    float* row = front + static_cast<std::size_t>(y) * w;
    for (int x = d.x0; x <= d.x1; ++x) {
      const float dx = static_cast<float>(x) + 0.5f - d.u;
      const float m = std::min(row[x], z + slope.gu * dx + slope.gv * dy);
      row[x] = dx * dx + dy2 <= d.r2 ? m : row[x];
    }
  }
}

namespace detail {
// splat_disk_rows's lanes (a vector_size attribute does not take a template's argument).
template <int kRun>
struct SplatLanes;
template <>
struct SplatLanes<4> {
  using Floats = float __attribute__((vector_size(16)));
  using Ints = std::int32_t __attribute__((vector_size(16)));
};
template <>
struct SplatLanes<8> {
  using Floats = float __attribute__((vector_size(32)));
  using Ints = std::int32_t __attribute__((vector_size(32)));
};
}  // namespace detail

/// Splats disk `d` of a point at depth `z` (tilted by `slope`) into rows [y0, y1] of `front`, a
/// w-wide image of front depths: each pixel inside the disk keeps the smaller depth, and the
/// point's own pixel always takes z. The one splat loop of the fast path and the streamed path.
/// The point is in view (its own pixel, d.own_x and d.own_y, lies in the image): the callers
/// splat candidates and back points in view only. kRun: the lanes per run of a row, 4 or 8.
template <int kRun = 4>
inline void splat_disk_rows(float* front, std::size_t w, const Disk& d, float z, SplatSlope slope, int y0, int y1) {
  // Each row of the disk as runs of kRun lanes (GCC/Clang vector extensions: 4 lanes are one SSE
  // operation, 8 one AVX2 operation) from its left edge on, the lanes past its right edge given
  // their own value back. Those lie in the same row, which the caller owns whole (splat_band's
  // bands of rows, the streamed path's private buffers), so that write races with nothing; where
  // the last run would leave the row (a disk at the image's right edge), the scalar loop. The
  // lanes run the scalar loop's float operations (std::min(a, b) is b < a ? b : a), so the depths
  // are the same for either kRun. 8 lanes are for the fast path's AVX2 clone only, for disks more
  // than 4 pixels wide (visible_mask.cpp, splats_in_runs_of_8): the x86-64 baseline breaks them
  // into scalar steps, which made the streamed pass 1 (not cloned) twice as slow
  // (bench/stream_bench.cpp).
  using Lanes = typename detail::SplatLanes<kRun>::Floats;
  using Ints = typename detail::SplatLanes<kRun>::Ints;
  const int runs = (d.x1 - d.x0) / kRun + 1;
  if (static_cast<std::size_t>(d.x0) + static_cast<std::size_t>(runs * kRun) <= w) {
    Ints lane;
    for (int k = 0; k < kRun; ++k) lane[k] = k;
    for (int r = 0; r < runs; ++r) {
      const Ints x = (d.x0 + r * kRun) + lane;
      const Ints in_run = x <= d.x1;
      const Lanes dx = (__builtin_convertvector(x, Lanes) + 0.5f) - d.u;
      const Lanes dx2 = dx * dx, plane_x = slope.gu * dx;
      for (int y = y0; y <= y1; ++y) {
        const float dy = static_cast<float>(y) + 0.5f - d.v;
        const float dy2 = dy * dy, plane_y = slope.gv * dy;
        float* row = front + static_cast<std::size_t>(y) * w + static_cast<std::size_t>(d.x0 + r * kRun);
        Lanes old;
        std::memcpy(&old, row, sizeof old);
        const Lanes plane = (z + plane_x) + plane_y;
        const Ints take = in_run & (dx2 + dy2 <= d.r2) & (plane < old);
        Ints plane_bits, old_bits;  // memcpy, not std::bit_cast: a vector returned by value is an ABI warning
        std::memcpy(&plane_bits, &plane, sizeof plane);
        std::memcpy(&old_bits, &old, sizeof old);
        const Ints kept = (plane_bits & take) | (old_bits & ~take);
        std::memcpy(row, &kept, sizeof kept);
      }
    }
  } else {
    splat_disk_rows_wide(front, w, d, z, slope, y0, y1);
  }
  if (d.own_y >= y0 && d.own_y <= y1) {
    float& own = front[static_cast<std::size_t>(d.own_y) * w + static_cast<std::size_t>(d.own_x)];
    own = std::min(own, z);
  }
}

/// The covered pixels of row y as one run [xa, xb] (empty when xa > xb). The test is convex in x,
/// so the run is contiguous: a square root gives its ends, and the exact float test then moves
/// each end until it agrees, so the run is exactly the pixels the per-pixel test accepts. The own
/// pixel is next to the run's centre, so adding it keeps the run contiguous.
inline void disk_row(const Disk& d, int y, int& xa, int& xb) {
  const float dy = static_cast<float>(y) + 0.5f - d.v;
  auto inside = [&](int x) {
    const float dx = static_cast<float>(x) + 0.5f - d.u;
    return dx * dx + dy * dy <= d.r2;
  };
  const float half = std::sqrt(std::max(0.0f, d.r2 - dy * dy));
  xa = std::clamp(static_cast<int>(std::ceil(d.u - half - 0.5f)), d.x0, d.x1 + 1);
  xb = std::clamp(static_cast<int>(std::floor(d.u + half - 0.5f)), d.x0 - 1, d.x1);
  while (xa > d.x0 && inside(xa - 1)) --xa;
  while (xa <= xb && !inside(xa)) ++xa;
  while (xb < d.x1 && inside(xb + 1)) ++xb;
  while (xb >= xa && !inside(xb)) --xb;
  if (y == d.own_y && d.own_x >= d.x0 && d.own_x <= d.x1) {
    if (xa > xb) {
      xa = xb = d.own_x;
    } else {
      xa = std::min(xa, d.own_x);
      xb = std::max(xb, d.own_x);
    }
  }
}

}  // namespace pointvis
