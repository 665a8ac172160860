#pragma once
// The median of the positive values of a per-point measure (thickness, spacing): exact, so the same
// whatever the order of the points (a reordered copy of a cloud must get the same masks).
#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

namespace pointvis::detail {

/// The upper median of the positive entries of `values` (0 when there is none): a point whose
/// measure is 0 or NaN (degenerate, unusable) carries no measurement.
inline double median_of_positive(std::span<const float> values) {
  std::vector<float> positive;
  positive.reserve(values.size());
  for (float v : values)
    if (v > 0) positive.push_back(v);
  if (positive.empty()) return 0;
  const auto middle = positive.begin() + static_cast<std::ptrdiff_t>(positive.size() / 2);
  std::nth_element(positive.begin(), middle, positive.end());
  return *middle;
}

}  // namespace pointvis::detail
