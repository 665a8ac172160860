// Internal: the fast path's rules over a buffer of 64-bit depth keys (depth_key.h) and a point's
// surface test, shared by compute_visible_mask (visible_mask.cpp) and the streaming passes
// (src/stream/), so that both decide every pixel and point alike. Moved here unchanged from
// visible_mask.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "depth_key.h"
#include "pointvis/camera.h"
#include "pointvis/visibility.h"
#include "surface_rule.h"

namespace pointvis {

// The window rule of window_hidden_pixels (visibility.h) at pixel (x, y) holding depth d.
inline bool window_rule(std::uint32_t lo, std::uint32_t hi, bool any_empty, float d, const WindowFilterSettings& ws) {
  const double mx = std::bit_cast<float>(hi);
  const double mn = ws.empty_pixels_as_zero && any_empty ? 0.0 : static_cast<double>(std::bit_cast<float>(lo));
  const double meandep = 0.5 * (mx + mn);
  return d > meandep && (mx - mn) > d * (1.0 / ws.k);
}

inline bool window_hides(const std::uint64_t* keys, int w, int h, int x, int y, float d, const WindowFilterSettings& ws) {
  const int r = ws.radius;
  std::uint32_t lo = ~0u, hi = 0;
  bool any_empty = false;
  if (r == 1 && x > 0 && y > 0 && x + 1 < w && y + 1 < h) {
    // The paper's 3x3 window away from the border, without branches: an empty key's high word
    // is all ones, above every depth, so it never wins the min, and is masked out of the max.
    const std::uint64_t* c = keys + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
    const std::ptrdiff_t row = w;
    std::uint32_t empty = 0;
    for (const std::uint64_t* q : {c - row, c, c + row})
      for (int dx = -1; dx <= 1; ++dx) {
        const auto bits = static_cast<std::uint32_t>(q[dx] >> 32);
        const std::uint32_t is_empty = bits == ~0u ? ~0u : 0u;
        empty |= is_empty;
        lo = std::min(lo, bits);
        hi = std::max(hi, bits & ~is_empty);
      }
    return window_rule(lo, hi, empty != 0, d, ws);
  }
  for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
    const std::uint64_t* row = keys + static_cast<std::size_t>(yy) * static_cast<std::size_t>(w);
    for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
      const std::uint64_t key = row[xx];
      // Positive floats order like their bit patterns, so min and max run on the key's high word.
      const auto bits = static_cast<std::uint32_t>(key >> 32);
      if (key == kEmptyDepthKey) {
        any_empty = true;
      } else {
        lo = std::min(lo, bits);
        hi = std::max(hi, bits);
      }
    }
  }
  return window_rule(lo, hi, any_empty, d, ws);
}

// The front-surface depth of a pixel whose winner stage 3 hid: the inserted point that fill_gaps
// would put there (the mean depth of the window's front points, through the same float round trip
// as its position), or -inf, hiding the pixel, when the window has no front point. `hidden` is
// the per-pixel mask of hidden winners.
inline float inserted_front_depth(const Camera& camera, const std::uint64_t* keys, const std::uint8_t* hidden, int w,
                                  int h, int x, int y, int r) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const int ylo = std::max(0, y - r), yhi = std::min(h - 1, y + r), xlo = std::max(0, x - r), xhi = std::min(w - 1, x + r);
  // fill_gaps's meandep: the window's extrema over occupied pixels, in float.
  float mn = kInf, mx = -kInf;
  for (int yy = ylo; yy <= yhi; ++yy)
    for (int xx = xlo; xx <= xhi; ++xx) {
      const std::uint64_t key = keys[static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(xx)];
      if (key == kEmptyDepthKey) continue;
      mn = std::min(mn, depth_of_key(key));
      mx = std::max(mx, depth_of_key(key));
    }
  const float meandep = 0.5f * (mx + mn);
  double depth_sum = 0;
  int front = 0;
  for (int yy = ylo; yy <= yhi; ++yy)
    for (int xx = xlo; xx <= xhi; ++xx) {
      const std::size_t q = static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(xx);
      const std::uint64_t key = keys[q];
      if (hidden[q] || key == kEmptyDepthKey || !(depth_of_key(key) < meandep)) continue;
      depth_sum += depth_of_key(key);
      ++front;
    }
  if (front == 0) return -kInf;
  // The same float round trip as the inserted point's position in fill_gaps.
  const Vec3f pos = to_float(unproject(camera, x + 0.5, y + 0.5, depth_sum / front));
  return static_cast<float>(to_camera(camera, to_double(pos)).z);
}

// Surface mode's test of one point at `depth` against the front surface `front` of its pixel:
// depth <= front + tolerance(depth, i, position, normal) for point i, with `normal` null for a
// cloud without normals. With normals the tolerance is base / max(|cos|, kSurfaceMinCos), so it
// lies in [base / (1 + 1e-5), base / kSurfaceMinCos] (|cos| of two unit floats exceeds 1 by a few
// ulps at most), unless a normal too large for its length to be finite makes it NaN. Points clearly
// inside or outside that band are decided without the two square roots and the division; the rest,
// exactly.
inline bool on_front_surface(const SurfaceTolerance& tolerance, float depth, double front, std::size_t i,
                             const Vec3f& position, const Vec3f* normal) {
  const double base = tolerance.base(depth, i);
  if (normal == nullptr) return depth <= front + base;
  const Vec3f n = *normal;
  const bool tame = std::abs(n.x) < 1e18f && std::abs(n.y) < 1e18f && std::abs(n.z) < 1e18f;
  if (tame && depth <= front + base / (1 + 1e-5)) return true;
  if (depth > front + base / kSurfaceMinCos) return false;
  return depth <= front + tolerance(depth, i, position, normal);
}

}  // namespace pointvis
