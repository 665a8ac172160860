// Along the surface a noisy point is off the place it samples by about the noise, which the fit
// across the surface (normals/surface_positions.cpp) does not take out; where the noise spans
// several spacings, the points within it sample places that one view sees alike but the mask of
// each depends on its own noisy normal and depth. Near a silhouette, where the answer changes,
// each point's answer is then nearly a coin toss; the majority of the answers of the points around
// it, within about the noise (the fit's own neighbourhood), is the better guess of what the view
// sees there (the decision a known surface and noise would make: the share of the places within
// the noise that the view sees). Measured in docs/accuracy.md (2026-12-23, fourth pass).
#include "pipeline/neighbour_majority.h"

namespace pointvis::detail {

std::vector<std::uint8_t> neighbour_majority(std::span<const std::uint8_t> mask, std::span<const std::uint8_t> in_view,
                                             std::span<const std::uint32_t> neighbours, std::size_t per_point) {
  std::vector<std::uint8_t> out(mask.size(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!in_view[i]) continue;
    std::size_t seen = 0;
    for (std::size_t m = 0; m < per_point; ++m) seen += mask[neighbours[i * per_point + m]] != 0;
    out[i] = 2 * seen > per_point ? 1 : 0;
  }
  return out;
}

}  // namespace pointvis::detail
