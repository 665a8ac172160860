// Stage 3, window-dependent depth (paper section 2.6). The rule and how we read the paper's
// printed inequality are documented on WindowFilterSettings in include/pointvis/visibility.h.
#include <algorithm>
#include <cmath>
#include <limits>

#include "pointvis/error.h"
#include "window_extrema.h"

namespace pointvis {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

}  // namespace

void check_window_settings(const WindowFilterSettings& s) {
  if (!(std::isfinite(s.k) && s.k > 0)) throw_bad_argument("window filter k = " + std::to_string(s.k) + " must be a positive number");
  if (s.radius < 1 || s.radius > 64)
    throw_bad_argument("window filter radius " + std::to_string(s.radius) + " is out of range; expected 1..64");
}

WindowExtrema window_extrema(const DepthBuffer& b, int r, bool empty_as_zero) {
  const int w = b.width, h = b.height;
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::vector<float> lo(n), hi(n);
  // Depth images for min and max: empty pixels are +inf for min and -inf for max, so they never
  // win either, unless the paper's zero initialisation is asked for.
  for (std::size_t p = 0; p < n; ++p) {
    const float d = b.depth[p];
    const bool empty = d == kInf;
    lo[p] = empty ? (empty_as_zero ? 0.0f : kInf) : d;
    hi[p] = empty ? (empty_as_zero ? 0.0f : -kInf) : d;
  }
  std::vector<float> row_lo(n), row_hi(n);
  for (int y = 0; y < h; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x) {
      float mn = kInf, mx = -kInf;
      for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
        mn = std::min(mn, lo[row + static_cast<std::size_t>(xx)]);
        mx = std::max(mx, hi[row + static_cast<std::size_t>(xx)]);
      }
      row_lo[row + static_cast<std::size_t>(x)] = mn;
      row_hi[row + static_cast<std::size_t>(x)] = mx;
    }
  }
  WindowExtrema e{std::move(lo), std::move(hi)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float mn = kInf, mx = -kInf;
      for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
        const std::size_t q = static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
        mn = std::min(mn, row_lo[q]);
        mx = std::max(mx, row_hi[q]);
      }
      const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
      e.min[p] = mn;
      e.max[p] = mx;
    }
  return e;
}

std::vector<std::uint8_t> window_hidden_pixels(const DepthBuffer& b, const WindowFilterSettings& s) {
  check_window_settings(s);
  const WindowExtrema e = window_extrema(b, s.radius, s.empty_pixels_as_zero);
  std::vector<std::uint8_t> hidden(b.depth.size(), 0);
  const double inv_k = 1.0 / s.k;
  for (std::size_t p = 0; p < b.depth.size(); ++p) {
    const float d = b.depth[p];
    if (d == kInf) continue;
    const double mx = e.max[p], mn = e.min[p];
    const double meandep = 0.5 * (mx + mn);
    // The paper's "meandep < depth < k (max - min)", read as explained in visibility.h.
    hidden[p] = d > meandep && (mx - mn) > d * inv_k;
  }
  return hidden;
}

}  // namespace pointvis
