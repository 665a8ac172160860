// Internal: the buffers behind VisibilityScratch (visibility.h), which only compute_visible_mask
// reads and writes.
#pragma once

#include <cstdint>
#include <vector>

#include "pointvis/visibility.h"

namespace pointvis::detail {

struct ScratchBuffers {
  int width = 0, height = 0;
  std::vector<std::uint64_t> keys;    ///< per pixel: (depth bits << 32) | point; all ones when empty
  std::vector<float> front;           ///< per pixel, surface mode: front-surface depth; +inf when empty
  std::vector<std::uint8_t> hidden;   ///< per pixel: 1 where stage 3 hid the pixel's point
  std::vector<std::uint32_t> pixel;   ///< per point: its pixel, kNoPoint when culled
  std::vector<float> depth;           ///< per point: camera z
  std::vector<float> u, v;            ///< per point, surface mode: image coordinates
  std::vector<float> gu, gv;          ///< per point, surface mode with normals: splat_slope's gradient
  /// Set while a call runs: a call that threw half-way leaves per-pixel entries written, and the
  /// next call then starts from fresh buffers instead of trusting them.
  bool in_use = false;
};

}  // namespace pointvis::detail
