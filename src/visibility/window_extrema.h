// Internal: min and max depth over sliding (2r+1)^2 windows of a depth image.
#pragma once

#include <vector>

#include "pointvis/visibility.h"

namespace pointvis {

struct WindowExtrema {
  std::vector<float> min;  ///< +inf where the window holds no point
  std::vector<float> max;  ///< -inf where the window holds no point
};

/// The settings checks of window_hidden_pixels and fill_gaps (Error(bad_argument) naming the
/// value), also run by compute_visible_mask so that both paths refuse the same settings alike.
void check_window_settings(const WindowFilterSettings& settings);
void check_fill_settings(const FillSettings& settings);

/// Separable: a row pass then a column pass, so the cost is 2 (2r+1) per pixel rather than
/// (2r+1)^2. Empty pixels (+inf depth) are left out, or count as depth 0 when `empty_as_zero`.
WindowExtrema window_extrema(const DepthBuffer& buffer, int radius, bool empty_as_zero);

}  // namespace pointvis
