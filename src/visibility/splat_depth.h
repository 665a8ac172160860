// Internal: a depth buffer of screen-aligned disks, one per point.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "pointvis/camera.h"

namespace pointvis {

/// Per pixel, the nearest depth of any candidate point whose disk of `world_radius` (projected
/// at the point's depth, at least half a pixel) covers the pixel centre; +inf elsewhere.
std::vector<float> splat_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                                      std::span<const std::uint8_t> candidates, double world_radius);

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
inline bool disk_of(float u, float v, float z, float r_world, float f, bool orthographic, int w, int h, Disk& d) {
  constexpr float kMaxRadius = 64;
  const float r = std::clamp(r_world * f / (orthographic ? 1.0f : z), 0.5f, kMaxRadius);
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
