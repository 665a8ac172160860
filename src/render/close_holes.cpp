// Closing the holes of a splatted surface in the image (render.h, close_holes). Splats of a fixed
// size leave background showing where an unevenly sampled surface has a gap wider than a splat
// (a scan's or a random sample's points cluster; a pixel is uncovered with probability
// exp(-density x splat area)). Such a pixel is inside the surface when drawn pixels lie around it
// on every side: the paper's test for an inserted point (section 2.6: front points in each of the
// four quadrants of its neighbourhood), applied to the picture. A pixel beyond a silhouette has
// nothing drawn on its far side, so the outline stays where it is.
//
// Whether a quadrant of the (2r+1)^2 window holds a drawn pixel is a lookup in a summed-area table
// of the drawn pixels, so the pass is linear in the pixels; only the enclosed ones search their
// window, for the colour and depth of their nearest drawn pixel.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/render.h"

namespace pointvis {
namespace {

// Depths on a hole's sides that differ by more than this fraction of the nearest are taken for two
// surfaces. A surface seen at a grazing angle spans a few percent across a hole of a few pixels at
// ordinary distances; one object in front of another, far more.
constexpr float kOneSurfaceDepthSpread = 0.05f;

}  // namespace

void close_holes(Framebuffer& frame, int radius) {
  const int w = frame.color.width, h = frame.color.height;
  if (radius < 0 || radius > kMaxHoleRadius)
    throw_bad_argument("close_holes: radius " + std::to_string(radius) + "; expected 0 to " + std::to_string(kMaxHoleRadius));
  if (frame.depth.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h) ||
      frame.color.rgb.size() != frame.depth.size() * 3)
    throw_bad_argument("close_holes: the framebuffer's colour and depth do not match its size");
  if (radius == 0 || w == 0 || h == 0) return;
  const auto at = [w](int x, int y) { return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x); };
  const auto drawn = [&](std::size_t i) { return frame.depth[i] < std::numeric_limits<float>::infinity(); };

  // sum[(y + 1) * (w + 1) + x + 1] = drawn pixels in [0, x] x [0, y].
  const std::size_t sw = static_cast<std::size_t>(w) + 1;
  std::vector<std::uint32_t> sum(sw * (static_cast<std::size_t>(h) + 1), 0);
  for (int y = 0; y < h; ++y) {
    std::uint32_t row = 0;
    for (int x = 0; x < w; ++x) {
      row += drawn(at(x, y)) ? 1u : 0u;
      sum[(static_cast<std::size_t>(y) + 1) * sw + static_cast<std::size_t>(x) + 1] =
          sum[static_cast<std::size_t>(y) * sw + static_cast<std::size_t>(x) + 1] + row;
    }
  }
  // Drawn pixels in [x0, x1] x [y0, y1], clipped to the image.
  const auto count = [&](int x0, int y0, int x1, int y1) -> std::uint32_t {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0), x1 = std::min(x1, w - 1), y1 = std::min(y1, h - 1);
    if (x0 > x1 || y0 > y1) return 0;
    const std::size_t a = static_cast<std::size_t>(y0) * sw + static_cast<std::size_t>(x0);
    const std::size_t b = static_cast<std::size_t>(y0) * sw + static_cast<std::size_t>(x1) + 1;
    const std::size_t c = (static_cast<std::size_t>(y1) + 1) * sw + static_cast<std::size_t>(x0);
    const std::size_t d = (static_cast<std::size_t>(y1) + 1) * sw + static_cast<std::size_t>(x1) + 1;
    return sum[d] + sum[a] - sum[b] - sum[c];
  };

  // Decided on the picture as drawn, then written: a filled pixel never encloses another.
  struct Fill {
    std::size_t pixel, from;
  };
  std::vector<Fill> fills;
  const int r = radius;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (drawn(at(x, y))) continue;
      // The four quadrants, each including its half of the axes (as the paper's neighbourhoods).
      if (count(x - r, y - r, x, y) == 0 || count(x, y - r, x + r, y) == 0 || count(x - r, y, x, y + r) == 0 ||
          count(x, y, x + r, y + r) == 0)
        continue;
      // The nearest drawn pixel in the window gives the colour and depth (ties: the nearer depth).
      // When the nearest drawn pixels of its four sides lie on more than one surface (a gap between
      // a limb and what lies behind, their depths apart), it stays: that gap may be real.
      std::size_t best = 0;
      int best_d2 = std::numeric_limits<int>::max();
      int side_d2[4];
      float side_depth[4];
      for (int q = 0; q < 4; ++q) side_d2[q] = std::numeric_limits<int>::max(), side_depth[q] = 0;
      for (int dy = -r; dy <= r; ++dy) {
        const int yy = y + dy;
        if (yy < 0 || yy >= h) continue;
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = x + dx;
          if (xx < 0 || xx >= w) continue;
          const std::size_t j = at(xx, yy);
          if (!drawn(j)) continue;
          const int d2 = dx * dx + dy * dy;
          if (d2 < best_d2 || (d2 == best_d2 && frame.depth[j] < frame.depth[best])) best_d2 = d2, best = j;
          const int q = (dx > 0 ? 1 : 0) + (dy > 0 ? 2 : 0);
          if (d2 < side_d2[q]) side_d2[q] = d2, side_depth[q] = frame.depth[j];
        }
      }
      float nearest = std::numeric_limits<float>::infinity(), farthest = 0;
      for (int q = 0; q < 4; ++q)
        if (side_d2[q] != std::numeric_limits<int>::max())
          nearest = std::min(nearest, side_depth[q]), farthest = std::max(farthest, side_depth[q]);
      if (farthest - nearest > kOneSurfaceDepthSpread * std::abs(nearest)) continue;
      fills.push_back({at(x, y), best});
    }
  for (const Fill& f : fills) {
    frame.depth[f.pixel] = frame.depth[f.from];
    for (int c = 0; c < 3; ++c) frame.color.rgb[f.pixel * 3 + c] = frame.color.rgb[f.from * 3 + c];
  }
}

}  // namespace pointvis
