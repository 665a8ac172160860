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
#include <vector>

#include "depth_key.h"
#include "pointvis/camera.h"
#include "pointvis/visibility.h"
#include "surface_rule.h"

namespace pointvis {

// The window rule of window_hidden_pixels (visibility.h) at pixel (x, y) holding depth d, with
// `inv_k` = 1.0 / k: the loops over pixels work it out once (a division per pixel was an eighth of
// the image pass's time).
// Written without short-circuits, so that the row loops (WindowRowCodes) run it at SIMD width.
inline bool window_rule(std::uint32_t lo, std::uint32_t hi, bool any_empty, float d, double inv_k, bool empty_as_zero) {
  const double mx = std::bit_cast<float>(hi), lo_depth = std::bit_cast<float>(lo);
  const double mn = (empty_as_zero & any_empty) ? 0.0 : lo_depth;
  const double meandep = 0.5 * (mx + mn);
  return (d > meandep) & ((mx - mn) > d * inv_k);
}
inline bool window_rule(std::uint32_t lo, std::uint32_t hi, bool any_empty, float d, const WindowFilterSettings& ws) {
  return window_rule(lo, hi, any_empty, d, 1.0 / ws.k, ws.empty_pixels_as_zero);
}

// `inv_k` = 1.0 / ws.k, worked out once by the loops over many pixels.
inline bool window_hides(const std::uint64_t* keys, int w, int h, int x, int y, float d, const WindowFilterSettings& ws,
                         double inv_k) {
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
    return window_rule(lo, hi, empty != 0, d, inv_k, ws.empty_pixels_as_zero);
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
  return window_rule(lo, hi, any_empty, d, inv_k, ws.empty_pixels_as_zero);
}
inline bool window_hides(const std::uint64_t* keys, int w, int h, int x, int y, float d, const WindowFilterSettings& ws) {
  return window_hides(keys, w, h, x, y, d, ws, 1.0 / ws.k);
}

// The paper's 3 x 3 window for a pass over the pixels of an image, a row at a time: each pixel
// away from the image's border takes its window's extrema from three rows of horizontal extrema
// (each row's worked out once, in loops the compiler vectorises) instead of reading nine keys,
// and a row's pixels are decided in one loop of selects. The same minimum, masked maximum and
// empty flag as window_hides's branch-free path, and window_rule's double arithmetic lane by lane,
// so the same answers. The fast path's image pass (visible_mask.cpp) and the streamed pixel pass
// (src/stream/) decide their pixels with it.
namespace window_rows {

struct RowExtrema {
  std::vector<std::uint32_t> bits;           // the row's depth bits, columns xa - 1 .. xb + 1
  std::vector<std::uint32_t> lo, hi, empty;  // per column xa .. xb, over x - 1 .. x + 1
};

// The horizontal extrema of image row y over columns [xa, xb] (1 <= xa, xb <= w - 2) into `out`
// (entry x - xa).
inline __attribute__((always_inline)) void row_extrema(const std::uint64_t* keys, int w, int y, int xa, int xb,
                                                      RowExtrema& out) {
  const std::uint64_t* row = keys + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + (xa - 1);
  const int m = xb - xa + 1;
  std::uint32_t* __restrict bits = out.bits.data();
  for (int j = 0; j < m + 2; ++j) bits[j] = static_cast<std::uint32_t>(row[j] >> 32);
  std::uint32_t* __restrict lo = out.lo.data();
  std::uint32_t* __restrict hi = out.hi.data();
  std::uint32_t* __restrict empty = out.empty.data();
  for (int j = 0; j < m; ++j) {
    // An empty key's high word is all ones: above every depth, so it never wins the min, and
    // masked out of the max.
    const std::uint32_t a = bits[j], b = bits[j + 1], c = bits[j + 2];
    const std::uint32_t ea = a == ~0u ? ~0u : 0u, eb = b == ~0u ? ~0u : 0u, ec = c == ~0u ? ~0u : 0u;
    lo[j] = std::min(std::min(a, b), c);
    hi[j] = std::max(std::max(a & ~ea, b & ~eb), c & ~ec);
    empty[j] = ea | eb | ec;
  }
}

// Per column of a row, from the extrema of the rows above, at and below it: 0 where the pixel is
// empty, else 1 + whether window_rule hides its winner. A loop the compiler vectorises.
template <bool EmptyAsZero>
inline __attribute__((always_inline)) void row_window_codes(const RowExtrema& above, const RowExtrema& here, const RowExtrema& below, int m,
                             double inv_k, std::uint8_t* __restrict code) {
  const std::uint32_t* __restrict a_lo = above.lo.data();
  const std::uint32_t* __restrict h_lo = here.lo.data();
  const std::uint32_t* __restrict b_lo = below.lo.data();
  const std::uint32_t* __restrict a_hi = above.hi.data();
  const std::uint32_t* __restrict h_hi = here.hi.data();
  const std::uint32_t* __restrict b_hi = below.hi.data();
  const std::uint32_t* __restrict a_e = above.empty.data();
  const std::uint32_t* __restrict h_e = here.empty.data();
  const std::uint32_t* __restrict b_e = below.empty.data();
  const std::uint32_t* __restrict own = here.bits.data() + 1;
  for (int j = 0; j < m; ++j) {
    const std::uint32_t lo = std::min(std::min(a_lo[j], h_lo[j]), b_lo[j]);
    const std::uint32_t hi = std::max(std::max(a_hi[j], h_hi[j]), b_hi[j]);
    const bool any_empty = (a_e[j] | h_e[j] | b_e[j]) != 0;
    const int hidden = window_rule(lo, hi, any_empty, std::bit_cast<float>(own[j]), inv_k, EmptyAsZero) ? 1 : 0;
    const int occupied = own[j] != ~0u ? 1 : 0;
    code[j] = static_cast<std::uint8_t>(occupied + (occupied & hidden));
  }
}
inline __attribute__((always_inline)) void row_window_codes(const RowExtrema& above, const RowExtrema& here,
                                                           const RowExtrema& below, int m, double inv_k, bool empty_as_zero,
                                                           std::uint8_t* code) {
  if (empty_as_zero)
    row_window_codes<true>(above, here, below, m, inv_k, code);
  else
    row_window_codes<false>(above, here, below, m, inv_k, code);
}

}  // namespace window_rows

class WindowRowCodes {
 public:
  /// Rows of `keys` (w wide), columns [xa, xb] with 1 <= xa <= xb <= w - 2, for settings with
  /// radius 1.
  WindowRowCodes(const std::uint64_t* keys, int w, int xa, int xb, const WindowFilterSettings& ws)
      : keys_(keys), w_(w), xa_(xa), xb_(xb), inv_k_(1.0 / ws.k), empty_as_zero_(ws.empty_pixels_as_zero) {
    const auto m = static_cast<std::size_t>(xb - xa + 1);
    for (window_rows::RowExtrema& r : ring_) {
      r.bits.resize(m + 2);
      r.lo.resize(m);
      r.hi.resize(m);
      r.empty.resize(m);
    }
    codes_.resize(m);
  }
  /// Per column xa .. xb of row y (1 <= y <= h - 2): 0 where the pixel is empty, 1 where its
  /// winner is shown, 2 where window_rule hides it. Valid until the next call; rows asked for in
  /// rising order reuse the extrema of the two before.
  // Always inlined: the callers are compiled for AVX2 as well as the baseline (target_clones),
  // and these loops only run at AVX2's width inside them.
  __attribute__((always_inline)) const std::uint8_t* codes(int y) {
    if (ready_ < y - 2) ready_ = y - 2;  // a fresh start: rows y - 1 and y are worked out below
    const window_rows::RowExtrema& above = extrema_of(y - 1);
    const window_rows::RowExtrema& here = extrema_of(y);
    const window_rows::RowExtrema& below = extrema_of(y + 1);
    window_rows::row_window_codes(above, here, below, xb_ - xa_ + 1, inv_k_, empty_as_zero_, codes_.data());
    return codes_.data();
  }

 private:
  // ring_[y % 3] holds row y's extrema once worked out; ready_ is the last row worked out.
  __attribute__((always_inline)) const window_rows::RowExtrema& extrema_of(int y) {
    window_rows::RowExtrema& r = ring_[y % 3];
    if (y > ready_) {
      window_rows::row_extrema(keys_, w_, y, xa_, xb_, r);
      ready_ = y;
    }
    return r;
  }
  const std::uint64_t* keys_;
  int w_, xa_, xb_;
  double inv_k_;
  bool empty_as_zero_;
  window_rows::RowExtrema ring_[3];
  std::vector<std::uint8_t> codes_;
  int ready_ = std::numeric_limits<int>::min();
};

// Stage 3 over the columns [x0, x1] of rows [y0, y1] of an image of keys (w x h): for each pixel
// that holds a winner, decide(x, y, pixel, key, hidden). With the paper's 3 x 3 window the pixels
// away from the image's border a row at a time (WindowRowCodes), the others (and other radii)
// through window_hides; `window` false: every winner shown. The one image pass of the fast path
// (visible_mask.cpp, sweep_winners) and of the streamed path (src/stream/, hide_pixels). Always
// inlined, so that it runs at the width of the callers' AVX2 clones.
template <class Decide>
inline __attribute__((always_inline)) void for_each_winner_in_window(const std::uint64_t* keys, int w, int h, int x0,
                                                                     int x1, int y0, int y1, bool window,
                                                                     const WindowFilterSettings& ws,
                                                                     const Decide& decide) {
  const double inv_k = 1.0 / ws.k;
  auto each_pixel = [&](int y, int xa, int xb) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = xa; x <= xb; ++x) {
      const std::size_t pixel = row + static_cast<std::size_t>(x);
      const std::uint64_t key = keys[pixel];
      if (key == kEmptyDepthKey) continue;
      decide(x, y, pixel, key, window && window_hides(keys, w, h, x, y, depth_of_key(key), ws, inv_k));
    }
  };
  const int xa = std::max(x0, 1), xb = std::min(x1, w - 2);
  if (!window || ws.radius != 1 || xa > xb) {
    for (int y = y0; y <= y1; ++y) each_pixel(y, x0, x1);
    return;
  }
  WindowRowCodes rows(keys, w, xa, xb, ws);
  for (int y = y0; y <= y1; ++y) {
    if (y == 0 || y == h - 1) {
      each_pixel(y, x0, x1);
      continue;
    }
    const std::uint8_t* codes = rows.codes(y);
    if (x0 < xa) each_pixel(y, x0, xa - 1);
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = xa; x <= xb; ++x) {
      const std::uint8_t c = codes[x - xa];
      if (c == 0) continue;
      const std::size_t pixel = row + static_cast<std::size_t>(x);
      decide(x, y, pixel, keys[pixel], c == 2);
    }
    if (xb < x1) each_pixel(y, xb + 1, x1);
  }
}

// The position fill_gaps gives the point it inserts in pixel (x, y) at `depth` along the pixel
// centre's ray, in float (fill_gaps.cpp). Out of line so that every path rounds it to float: GCC 12
// inlined into inserted_front_depth below kept the x and y of `to_float(unproject(...))` in double
// when they went straight back to double for the depth, and the fast path's front then differed
// from compute_visibility's by an ulp at a gap pixel (VisibleMask.MatchesComputeVisibilityOnTheDragon,
// zero-initialised window).
Vec3f inserted_point_position(const Camera& camera, int x, int y, double depth);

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
  const Vec3f pos = inserted_point_position(camera, x, y, depth_sum / front);
  return static_cast<float>(to_camera(camera, to_double(pos)).z);
}

// Surface mode: whether a winner stage 3 hid stands beside the nearer surface rather than inside a
// gap of it. The paper's window flags every pixel on the far side of a depth jump, which is what a
// far point seen through a hole looks like, and also what the first pixel past a silhouette looks
// like: the wall beside a chair, the floor beside a leg. The two differ in where the nearer pixels
// of the window lie: around a gap they lie on two opposite sides of the pixel (along one of the 4
// lines through it: the row, the column, the two diagonals), past a silhouette on one side only.
// "Nearer": occupied and in front of the window's meandep, fill_gaps's front points. A pixel with
// nearer pixels on one side only keeps its own winner as its front surface in surface mode (no
// inserted point there); a gap keeps the paper's rule. `depth_at(xx, yy)` is the depth of the
// pixel's winner, +inf where it is empty. Measured on the cases of docs/accuracy.md (2026-12-23,
// third pass).
template <class DepthAt>
inline bool window_beside_a_silhouette_at(const DepthAt& depth_at, int w, int h, int x, int y, float d,
                                          const WindowFilterSettings& ws) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const int r = ws.radius;
  const int ylo = std::max(0, y - r), yhi = std::min(h - 1, y + r), xlo = std::max(0, x - r), xhi = std::min(w - 1, x + r);
  float mn = kInf, mx = -kInf;
  for (int yy = ylo; yy <= yhi; ++yy)
    for (int xx = xlo; xx <= xhi; ++xx) {
      const float e = depth_at(xx, yy);
      if (e == kInf) continue;
      mn = std::min(mn, e);
      mx = std::max(mx, e);
    }
  const float meandep = 0.5f * (mx + mn);
  const double jump = static_cast<double>(d) / ws.k;
  // Along (dx, dy) within r steps: whether a nearer pixel lies there, and whether a pixel of the
  // winner's own surface does (no jump from it by the window's measure, d / k).
  auto nearer_along = [&](int dx, int dy) {
    for (int k = 1; k <= r; ++k) {
      const int xx = x + k * dx, yy = y + k * dy;
      if (xx < 0 || yy < 0 || xx >= w || yy >= h) return false;
      const float e = depth_at(xx, yy);
      if (e != kInf && e < meandep) return true;
    }
    return false;
  };
  auto same_surface_along = [&](int dx, int dy) {
    for (int k = 1; k <= r; ++k) {
      const int xx = x + k * dx, yy = y + k * dy;
      if (xx < 0 || yy < 0 || xx >= w || yy >= h) return false;
      const float e = depth_at(xx, yy);
      if (e != kInf && std::abs(static_cast<double>(e) - static_cast<double>(d)) <= jump) return true;
    }
    return false;
  };
  constexpr int kLines[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  bool continues = false;
  for (const auto& line : kLines) {
    const bool ahead = nearer_along(line[0], line[1]), behind = nearer_along(-line[0], -line[1]);
    if (ahead && behind) return false;  // a gap
    if (ahead && same_surface_along(-line[0], -line[1])) continues = true;
    if (behind && same_surface_along(line[0], line[1])) continues = true;
  }
  return continues;
}

// The same over a buffer of depth keys (depth_key.h).
inline bool window_beside_a_silhouette(const std::uint64_t* keys, int w, int h, int x, int y, float d,
                                       const WindowFilterSettings& ws) {
  const auto depth_at = [&](int xx, int yy) {
    const std::uint64_t key = keys[static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(xx)];
    return key == kEmptyDepthKey ? std::numeric_limits<float>::infinity() : depth_of_key(key);
  };
  return window_beside_a_silhouette_at(depth_at, w, h, x, y, d, ws);
}

// What the fast and streamed paths keep per pixel about stage 3 in surface mode: not hidden, hidden
// in a gap (the paper's inserted point is its front), or hidden beside a silhouette (its winner is
// its front).
inline constexpr std::uint8_t kWindowShown = 0, kWindowGap = 1, kWindowBesideSilhouette = 2;

// No measure of the front surface's slope (on_front_surface's default): the point's own angle alone.
struct NoFrontCos {
  double operator()() const { return 0; }
};

// Surface mode's test of one point at `depth` against the front surface `front` of its pixel:
// depth <= front + tolerance(depth, i, position, normal, front_cos()) for point i, with `normal`
// null for a cloud without normals. With normals the tolerance is base / max(|cos|, min_cos()),
// so it lies in [base / (1 + 1e-5), base / min_cos()] (|cos| of two unit floats, or front_cos(),
// exceeds 1 by a few ulps at most), unless a normal too large for its length to be finite makes it
// NaN. Points clearly inside or outside that band are decided without the two
// square roots, the division and front_cos(); the rest, exactly.
template <class FrontCos = NoFrontCos>
inline __attribute__((always_inline)) bool on_front_surface(const SurfaceTolerance& tolerance, float depth, double front, std::size_t i,
                             const Vec3f& position, const Vec3f* normal, const FrontCos& front_cos = {}) {
  const double base = tolerance.base(depth, i);
  if (normal == nullptr) return depth <= front + base;
  const Vec3f n = *normal;
  const bool tame = std::abs(n.x) < 1e18f && std::abs(n.y) < 1e18f && std::abs(n.z) < 1e18f;
  if (tame && depth <= front + base / (1 + 1e-5)) return true;
  if (depth > front + base / tolerance.min_cos()) return false;
  if (!is_usable_normal(n)) return depth <= front + base;  // "no normal" (SurfaceTolerance::operator())
  // Holding the widening to the front's can only narrow the band: a point outside it at its own
  // angle is out without front_cos().
  const double c = tolerance.cos_to_ray(position, n);
  if (!(depth <= front + tolerance.widened(depth, i, c))) return false;
  return depth <= front + tolerance.widened(depth, i, std::max(c, front_cos()));
}

// Past a silhouette a splat disk reaches up to its radius beyond the last point of its surface and
// covers whatever lies behind (a wall beside a chair, the floor beside a leg): those points, which
// the view sees, then lie far behind the front surface of their pixel. A gap within a surface,
// through which its far side shows, is covered from every side instead. So a point that fails the
// test against its pixel's front surface, but would pass it against the pixel's own winner (NaN
// when stage 3 hid the winner), is seen after all where the nearer surface ends close by: walking
// from the pixel in the 8 axis and diagonal directions, at least kOverhangExits of them leave it
// within the walk, onto a farther surface that goes on for one more radius (a hole in the nearer
// surface's splats ends sooner). "Farther": a finite front surface behind the midpoint of the
// pixel's front and winner. The radius is that of a splat of the point's spacing or the cloud's,
// whichever is larger, at the front's depth. Only for clouds with normals: without back-point
// removal, the far side of an object just inside its silhouette passes the same walk.
//
// The walk is kOverhangWalk radii where the surface is thin. The nearer surface's splats end a
// radius past its last points and the surface itself about half a spacing past them, so a pixel
// whose walk leaves the splats within r - s/2 (3/4 of a radius) lies beyond that surface, and one
// that needs longer lies behind its rim: a walk of two radii (the rule before) called most of the
// farther surface seen up to a spacing and more inside the rim (test
// ComputeVisibility.SurfaceModeHidesTheWallJustInsideARandomlySampledSilhouette: 0.75 of that band
// seen with two radii, 0.10 with one), and in the error images of the clean cases the false
// positives lay along the inner silhouettes. Where the point's thickness (VisibilitySettings::
// point_thickness) is known and exceeds kOverhangThinSpacings spacings, the walk grows by a radius
// per spacing of the excess, up to one radius more: a thick surface (noise, the layers of a
// drifting fused scan) has a silhouette as uncertain as it is thick. The thickness is held to the
// cloud's median (VisibilitySettings::thickness_median): a point's own spikes at silhouettes and
// thin parts, where its neighbourhood spans two surfaces, not noise (+0.0048 on the 36 cases, none
// down by more than 0.0001; docs/accuracy.md, "Silhouettes on 2026-12-24 (second pass)"). Measured with
// bench/accuracy/run.py on all 36 cases (docs/accuracy.md, "Silhouettes on 2026-12-24"): one radius
// everywhere lifted the clean cases (dragon 100k 0.9653 -> 0.9739) but cost the LiDAR, fused and
// real scans 0.0002-0.002 and the noisy bunny at 10^6 points 0.001; growing it with the thickness
// gave those back (real-rgbd 0.9828 -> 0.9830) and kept the clean cases' gains. Given normals carry
// no thickness: the noisy dragon with its mesh's normals lost most (0.9170 -> 0.8847), its noise
// putting its front surface in front of the spacing-derived tolerance. The point's spacing where
// it is smaller than the cloud's (the rule before) made the walk too short on the LiDAR scans,
// whose near objects' splats follow their own larger spacing. Since the angle widening is held to
// the front's own (front_surface_cos, below), 7/8 of a radius (docs/accuracy.md, "The angle
// widening held to the front's own on 2026-12-25"): +0.0092 on the 36 cases (ground-b-no-normals
// +0.0010, ground-b-100k +0.0009, its lowest view 0.9673 -> 0.9694), none down by more than
// 0.0002; 3/4 gave +0.0112 but cost the clean dragon-vertices 0.0006 and lidar-a 0.0007; 5/4
// -0.0336.
inline constexpr double kOverhangWalk = 0.875;
inline constexpr double kOverhangThinSpacings = 0.5;
inline constexpr int kOverhangExits = 2;

inline bool past_a_splat_edge(const SurfaceTolerance& tolerance, const float* front, int w, int h, std::uint32_t pixel,
                              float winner, std::size_t i) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const float near = front[pixel];
  const double spacing = std::max(spacing_of(tolerance.spacings, tolerance.spacing, i), tolerance.spacing);
  const double at_depth = tolerance.orthographic ? 1.0 : static_cast<double>(near);
  const double radius = std::clamp(kSurfaceSplatRadius * spacing * tolerance.f / at_depth, 0.5, 64.0);  // pixels
  // Radii beyond kOverhangWalk on a thick surface (above); a NaN thickness adds none.
  double thick = 0;
  if (!tolerance.thickness.empty() && spacing > 0) {
    const double excess = tolerance.typical_thickness(i) / spacing - kOverhangThinSpacings;
    thick = excess > 0 ? std::min(excess, 1.0) : 0.0;
  }
  const int walk = static_cast<int>(std::ceil((kOverhangWalk + thick) * radius)), sustain = static_cast<int>(std::ceil(radius));
  const float mid = 0.5f * (near + winner);
  const int x = static_cast<int>(pixel % static_cast<std::uint32_t>(w)), y = static_cast<int>(pixel / static_cast<std::uint32_t>(w));
  // Whether the pixel k steps along (dx, dy) shows a farther surface; false off the image.
  auto farther = [&](int dx, int dy, int k) {
    const int xx = x + k * dx, yy = y + k * dy;
    if (xx < 0 || yy < 0 || xx >= w || yy >= h) return false;
    const float f = front[static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(xx)];
    return f > mid && f < kInf;
  };
  auto inside = [&](int dx, int dy, int k) {
    const int xx = x + k * dx, yy = y + k * dy;
    return xx >= 0 && yy >= 0 && xx < w && yy < h;
  };
  int exits = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      if (dx == 0 && dy == 0) continue;
      for (int k = 1; k <= walk && inside(dx, dy, k); ++k) {
        if (!farther(dx, dy, k)) continue;
        // Sustained: farther for `sustain` more pixels, or up to the image's border.
        int j = k + 1;
        while (j <= k + sustain && inside(dx, dy, j) && farther(dx, dy, j)) ++j;
        if (j > k + sustain || !inside(dx, dy, j)) {
          if (++exits >= kOverhangExits) return true;
          break;
        }
      }
    }
  return false;
}

// How much the front surface's depth changes from one pixel to the next at `pixel`: per axis the
// smaller of the two one-sided differences when both have the same sign (the minmod limiter of
// finite-volume schemes), else 0, and the length of the two. So a smooth surface gives its slope on
// screen, while a step (a silhouette, the edge of a nearer splat) or a spike (noise) gives 0 on its
// axis: one side of a step is flat, and a spike's two sides differ in sign. 0 at the image's border
// and next to a pixel without a finite front. With `steepest`, the larger of the two differences
// of the same sign instead (front_surface_cos).
inline double front_depth_step(const float* front, int w, int h, std::uint32_t pixel, bool steepest = false) {
  const int x = static_cast<int>(pixel % static_cast<std::uint32_t>(w)), y = static_cast<int>(pixel / static_cast<std::uint32_t>(w));
  if (x < 1 || y < 1 || x + 1 >= w || y + 1 >= h) return 0;
  const double here = front[pixel];
  const auto limited = [here, steepest](double before, double after) {
    const double a = here - before, b = after - here;
    if (!std::isfinite(a) || !std::isfinite(b) || (a > 0) != (b > 0)) return 0.0;
    return steepest ? std::max(std::abs(a), std::abs(b)) : std::min(std::abs(a), std::abs(b));
  };
  const auto row = static_cast<std::size_t>(w);
  const double gx = limited(front[pixel - 1], front[pixel + 1]);
  const double gy = limited(front[pixel - row], front[pixel + row]);
  return std::sqrt(gx * gx + gy * gy);
}

// The |cos| of the angle between the ray and the front surface at `pixel` (whose depth is `near`),
// from the front's own steepest step (front_depth_step with `steepest`): its depth changes by
// step per pixel, whose footprint there is tolerance.footprint(near), so tan = step / footprint;
// 1 where the step is 0 (a surface seen face-on, a silhouette, a spike, the image's border). The
// test against the front and against that front a step farther back (on_visible_surface,
// on_stepped_front) hold a point's angle widening to it (SurfaceTolerance::operator()): the
// widening is for a point on a surface seen at a grazing angle, which spans more depth within one
// pixel, and that surface is the front's where the point lies on it; a point of a grazing surface
// just behind a front seen face-on (a floor just behind the object standing on it, the far side of
// a fold) got the widening of its own angle, up to 4 x, and passed. Measured with
// bench/accuracy/run.py on the 36 cases (docs/accuracy.md, "The angle widening held to the front's
// own on 2026-12-25"), with the spacing term and least cos of surface_rule.h: +0.0475 in all, the
// clean dragon-10k-sparse +0.0112, dragon-vertices +0.0035, ground-a-100k +0.0022, no clean case
// down; five noisy ones 0.0001-0.0005 down (dragon-noise-0.005-1m, bunny-noise-0.005-1m,
// dragon-noise-0.005, fused-b, bunny-noise-0.01-1m). The smaller difference (minmod, as the step
// itself) gave +0.0563 but cost the clean spot-100k 0.0003; holding the first test alone, not the
// stepped one, +0.0119 (+0.0216 with the least cos of 0.25).
inline double front_surface_cos(const SurfaceTolerance& tolerance, const float* front, int w, int h, std::uint32_t pixel,
                                float near) {
  const double slope = front_depth_step(front, w, h, pixel, true) / tolerance.footprint(near);  // tan
  return 1 / std::sqrt(1 + slope * slope);
}

// A point may lie anywhere in its pixel, and the pixel's front is its surface's depth at the pixel's
// centre (the tilted splats, splat_depth.h): on a surface seen edge-on, the point then lies up to
// about one pixel's depth change (front_depth_step) behind its front while on that surface. The
// tolerance's own widening by the angle, held to 1 / min_cos() (surface_rule.h), does not span
// that on a floor seen within a few degrees of its plane, and the normals estimated there are off by
// as much as the angle itself (lidar-b's lowest view: median 3.4 degrees, the floor seen at 5). So the
// test also takes the front kFrontStepReach such steps farther back. At a silhouette the step is 0
// on the axis across it, so the far side does not get through. Measured with bench/accuracy/run.py
// (docs/accuracy.md, "The front's own slope on 2026-12-24"): lidar-b 0.9556 -> 0.9614 (its worst
// view 0.851 -> 0.881), ground-b-no-normals +0.0028, none of the 36 cases down by more than 0.0006;
// 1.5 steps gave lidar-b 0.9641 but cost the clean dragon 0.0007, a floor widened by the step's angle
// as well cost the noisy bunny 0.005.
inline constexpr double kFrontStepReach = 1.0;
// Where the surface is thick (VisibilitySettings::point_thickness: noise), its front, the nearest of
// its noisy points, lies about a thickness t in front of it along the normal, which on a surface
// seen edge-on is t / |cos| in depth, t / footprint of the front's steps (their depth change is the
// footprint times tan, about 1 / |cos| there). So the reach grows by t / footprint steps, up to
// kMaxThickStepReach more. Measured on the 36 accuracy cases
// (docs/accuracy.md, "The front's own slope on 2026-12-24"): lidar-b 0.9596 -> 0.9638 (its worst view
// 0.8780 -> 0.9037), lidar-a +0.0024, none down by more than 0.0005; up to 2 more steps lidar-b
// 0.9640, twice t / footprint up to 2 more 0.9662 but dragon-no-normals -0.0008. Given normals carry
// no thickness: their reach stays 1.
inline constexpr double kMaxThickStepReach = 1.0;
// The most step taken, in pixel footprints (SurfaceTolerance::footprint at the front's depth): that
// of a surface 1.8 degrees from edge-on (tan 88.2 degrees = 32). It bounds how far behind its front
// a point can pass, so that most of the points that fail are dismissed before the neighbours' fronts
// are read (on_visible_surface). Without the bound a surface-mode view of the 10^6-point dragon took
// 4-8 % longer (`pointvis_bench`); with it about 3 %, about 1 % once pass 4 read the pixel's
// winner only for the points that fail against their front (by a profile, pass 4's samples per
// splat sample: 0.554 before the step, 0.632 with it, 0.578 then); the 36 cases the same to 4
// decimals. 16 kept the 36 cases within 0.0003 but cost half of the gain on a floor seen from 3
// degrees (test ComputeVisibility.SurfaceModeSeesAFloorAtAGrazingAngleButNotBehindTheBallOnIt:
// floor recall 0.899 -> 0.856).
inline constexpr double kMaxFrontStepFootprints = 32;

// The winner of a point's pixel, as on_visible_surface asks for it: its depth (NaN when stage 3
// hid it in a gap), and where the caller has them its position and normal (null otherwise: the
// streamed passes, whose winner may lie in another chunk).
struct PixelWinner {
  float depth = std::numeric_limits<float>::quiet_NaN();
  std::uint32_t index = kNoPoint;
  const Vec3f* position = nullptr;
  const Vec3f* normal = nullptr;
};
/// The winner `index` of `points` at `depth`, as both in-memory paths hand it over: its depth
/// alone where stage 3 hid it in a gap (a NaN depth) or there is none (kNoPoint).
inline PixelWinner pixel_winner(const PointsView& points, float depth, std::uint32_t index) {
  if (std::isnan(depth) || index == kNoPoint) return PixelWinner{depth};
  return PixelWinner{depth, index, &points.positions[index], points.has_normals() ? &points.normals[index] : nullptr};
}

// Whether point i passes against its pixel's front `near` a step of the front's own slope farther
// back (above), the step held to kMaxFrontStepFootprints; `widest` is the most its tolerance can be
// (on_front_surface: base / min_cos()).
inline bool on_stepped_front(const SurfaceTolerance& tolerance, float depth, const float* front, int w, int h,
                             std::uint32_t pixel, float near, std::size_t i, const Vec3f& position, const Vec3f* normal,
                             double widest) {
  const double step_limit = kMaxFrontStepFootprints * tolerance.footprint(near);
  double reach = kFrontStepReach;
  if (!tolerance.thickness.empty()) {
    // A NaN thickness adds nothing.
    const double thick = tolerance.typical_thickness(i) / tolerance.footprint(near);
    if (thick > 0) reach += std::min(thick, kMaxThickStepReach);
  }
  if (!(depth <= near + reach * step_limit + widest)) return false;
  const double step = std::min(front_depth_step(front, w, h, pixel), step_limit);
  return step > 0 && on_front_surface(tolerance, depth, near + reach * step, i, position, normal,
                                      [&] { return front_surface_cos(tolerance, front, w, h, pixel, near); });
}

// The rest of on_visible_surface (below), for a point that failed the test against its pixel's
// front `near`: on that front a step farther back, or past a splat's edge. Out of line, so that
// the common test stays small where it is inlined.
[[gnu::noinline]] inline bool seen_past_its_front(const SurfaceTolerance& tolerance, float depth, const float* front, int w,
                                                  int h, std::uint32_t pixel, float near, float winner, std::size_t i,
                                                  const Vec3f& position, const Vec3f* normal, double widest) {
  if (on_stepped_front(tolerance, depth, front, w, h, pixel, near, i, position, normal, widest)) return true;
  if (normal == nullptr || !(winner > near) || !on_front_surface(tolerance, depth, winner, i, position, normal)) return false;
  return past_a_splat_edge(tolerance, front, w, h, pixel, winner, i);
}

// A floor seen within a few degrees of its plane (a LiDAR scan's ground from a low camera): its
// range noise, seen that obliquely, spreads the points of one pixel over many times their
// thickness in depth, so that the nearest of them (the pixel's winner, and the splats that make its
// front) lies far in front of the others, which the thickness band then hides. Where the pixel's
// winner lies on the point's own tangent plane, within kOwnPlaneThickness of the point's thickness,
// and faces the same way (normals within 8 degrees), the two are one surface, and a surface does
// not hide itself within a pixel: the point is seen where it lies behind the winner by no more than
// that surface spans in depth across a pixel, its noise included, (sqrt 2 footprints +
// kOwnPlaneThickness thicknesses) / max(|cos|, kOwnPlaneMinCos), and where the winner is seen
// itself, on its front or on that front a step farther back (on_stepped_front: the floor points
// behind a sparser ball win some of the ball's pixels, and lie behind its splats). Only where the
// thickness is known (VisibilitySettings::point_thickness: estimated normals, or a cloud measured
// as noisy) and the winner's position and normal are at hand (not in the streamed passes, which
// take no thickness). Measured with bench/accuracy/run.py on the 36 cases (docs/accuracy.md, "A
// noisy floor's own plane on 2026-12-24"): lidar-b 0.9638 -> 0.9686, its lowest view 0.9037 ->
// 0.9361 (above the 0.9230 of calling every point in view visible), lidar-a +0.0029, 11 noisy or
// estimated cases down by 0.0001-0.0004 (points just inside a noisy silhouette), the sum +0.0055.
// Normals within 14 degrees: lidar-b 0.9681, the sum +0.0020; the winner held to its front only:
// lidar-b 0.9675; the winner's whole test, its walk past a splat's edge too: 0.9689 and +0.0059,
// but 20 views of 10^6 points without normals 10-15 % slower (one thread, a probe), against about
// 3 % like this.
inline constexpr double kOwnPlaneThickness = 4.0;
inline constexpr double kOwnPlaneNormalCos = 0.99;
inline constexpr double kOwnPlaneMinCos = 0.05;
inline bool on_its_winners_plane(const SurfaceTolerance& tolerance, float depth, const float* front, int w, int h,
                                 std::uint32_t pixel, float near, const PixelWinner& winner, std::size_t i,
                                 const Vec3f& position, const Vec3f* normal) {
  if (normal == nullptr || tolerance.thickness.empty() || winner.position == nullptr || winner.normal == nullptr ||
      !(winner.depth > 0) || winner.index == i)
    return false;
  const double t = tolerance.typical_thickness(i);  // NaN fails every test below
  if (!(t > 0)) return false;
  // The farthest the span can reach first (most points that get here, the far side of an object,
  // lie farther back), then the span at the point's own angle, both without a square root (for
  // behind = depth - winner depth >= 0: behind * max(c, min) <= across), and only then the
  // winner's own normal and position.
  const double across = std::sqrt(2.0) * tolerance.footprint(winner.depth) + kOwnPlaneThickness * t;
  const double behind = static_cast<double>(depth) - static_cast<double>(winner.depth);
  if (!(behind * kOwnPlaneMinCos <= across)) return false;
  const Vec3d n = to_double(*normal), v = to_double(tolerance.towards(position));
  const double nn = dot(n, n), vn = dot(v, n), vv = dot(v, v);
  if (!(nn > 0)) return false;  // a zero normal: "no normal"
  const double c2 = std::max(vn * vn / (vv * nn), kOwnPlaneMinCos * kOwnPlaneMinCos);
  if (behind > 0 && !(behind * behind * c2 <= across * across)) return false;
  const Vec3d nw = to_double(*winner.normal);
  const double normal_dot = dot(n, nw), ww = dot(nw, nw);
  if (!(ww > 0) || !(normal_dot * normal_dot >= kOwnPlaneNormalCos * kOwnPlaneNormalCos * nn * ww)) return false;
  const double off = dot(to_double(*winner.position) - to_double(position), n);
  if (!(off * off <= kOwnPlaneThickness * kOwnPlaneThickness * t * t * nn)) return false;
  if (on_front_surface(tolerance, winner.depth, near, winner.index, *winner.position, winner.normal)) return true;
  return on_stepped_front(tolerance, winner.depth, front, w, h, pixel, near, winner.index, *winner.position, winner.normal,
                          tolerance.base(winner.depth, winner.index) / tolerance.min_cos());
}

// Surface mode's whole test of point i at `depth` in `pixel`: on the front surface of its pixel (the
// angle widening held to that surface's own, front_surface_cos), or
// on its pixel's winner's own plane (on_its_winners_plane), or that front a step of its own slope
// farther back, or on its pixel's winner's surface past the edge of a nearer splat (above). `front`
// is the image of front surfaces (w x h), `winner_of()` the pixel's winner (PixelWinner), asked for
// only when the point fails against its front (the fast path then reads the pixel's key and
// stage-3 flag only for those); `normal` null for a cloud without normals.
template <class WinnerOf>
inline bool on_visible_surface(const SurfaceTolerance& tolerance, float depth, const float* front, int w, int h,
                               std::uint32_t pixel, const WinnerOf& winner_of, std::size_t i, const Vec3f& position,
                               const Vec3f* normal) {
  const float near = front[pixel];
  const auto front_cos = [&] { return front_surface_cos(tolerance, front, w, h, pixel, near); };
  if (on_front_surface(tolerance, depth, near, i, position, normal, front_cos)) return true;
  const PixelWinner pixel_winner = winner_of();
  if (on_its_winners_plane(tolerance, depth, front, w, h, pixel, near, pixel_winner, i, position, normal)) return true;
  const float winner = pixel_winner.depth;
  // Every other way needs the point within the widest tolerance (on_front_surface) of its front the
  // longest step farther back or of its pixel's winner: most points that fail the test above, the
  // far side of an object, lie farther behind both and are dismissed here, without a call.
  const double stepped = near + (kFrontStepReach + kMaxThickStepReach) * kMaxFrontStepFootprints * tolerance.footprint(near);
  const double farthest = normal != nullptr && winner > near ? std::max(stepped, static_cast<double>(winner)) : stepped;
  const double widest = tolerance.base(depth, i) / tolerance.min_cos();
  if (depth > farthest + widest) return false;
  return seen_past_its_front(tolerance, depth, front, w, h, pixel, near, winner, i, position, normal, widest);
}

}  // namespace pointvis
