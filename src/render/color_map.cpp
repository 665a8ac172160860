// Viridis and per-point colours from values or masks (color_map.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "pointvis/color_map.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

// Viridis at t = k / 9, k = 0..9 (the map's published ten-step samples).
constexpr std::array<Rgb8, 10> kViridis{{{68, 1, 84},
                                         {72, 40, 120},
                                         {62, 73, 137},
                                         {49, 104, 142},
                                         {38, 130, 142},
                                         {31, 158, 137},
                                         {53, 183, 121},
                                         {110, 206, 88},
                                         {181, 222, 43},
                                         {253, 231, 37}}};

std::uint8_t mix(std::uint8_t a, std::uint8_t b, double f) {
  return static_cast<std::uint8_t>(std::lround(a + (static_cast<double>(b) - a) * f));
}

}  // namespace

Rgb8 viridis(double t) {
  if (!(t > 0)) t = 0;  // also NaN
  if (t > 1) t = 1;
  const double x = t * (kViridis.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(x), kViridis.size() - 2);
  const double f = x - static_cast<double>(i);
  const Rgb8 a = kViridis[i], b = kViridis[i + 1];
  return {mix(a.r, b.r, f), mix(a.g, b.g, f), mix(a.b, b.b, f)};
}

ValueRange finite_range(std::span<const double> values) {
  ValueRange r;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    if (r.finite == 0 || v < r.lo) r.lo = v;
    if (r.finite == 0 || v > r.hi) r.hi = v;
    ++r.finite;
  }
  return r;
}

std::vector<Rgb8> colors_for_values(std::span<const double> values, ValueRange range) {
  if (!std::isfinite(range.lo) || !std::isfinite(range.hi) || range.hi < range.lo)
    throw_bad_argument("colour range [" + std::to_string(range.lo) + ", " + std::to_string(range.hi) +
                       "]; expected finite lo <= hi");
  const double span = range.hi - range.lo;
  std::vector<Rgb8> colors(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v))
      colors[i] = kNoValueColor;
    else
      colors[i] = viridis(span > 0 ? (v - range.lo) / span : 0.5);
  }
  return colors;
}

std::vector<Rgb8> colors_for_mask(std::span<const std::uint8_t> mask, Rgb8 set, Rgb8 unset) {
  std::vector<Rgb8> colors(mask.size());
  for (std::size_t i = 0; i < mask.size(); ++i) colors[i] = mask[i] ? set : unset;
  return colors;
}

}  // namespace pointvis
