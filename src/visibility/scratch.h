// Internal: the buffers behind VisibilityScratch (visibility.h), which only compute_visible_mask
// reads and writes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/huge_array.h"
#include "pointvis/visibility.h"

namespace pointvis::detail {

struct ScratchBuffers {
  int width = 0, height = 0;
  // Per pixel, kept at their values between calls (each call resets what it wrote).
  HugeArray<std::uint64_t> keys;    ///< per pixel: (depth bits << 32) | point; all ones when empty
  HugeArray<float> front;           ///< per pixel, surface mode: front-surface depth; +inf when empty
  HugeArray<std::uint8_t> hidden;   ///< per pixel: 1 where stage 3 hid the pixel's point
  // Per point, left uninitialised: pass 1 writes each entry (for every point, or for every point
  // a later pass reads) before any pass reads it, so a fresh array costs no memset and its pages
  // are first touched by pass 1's threads.
  HugeArray<std::uint32_t> pixel;   ///< per point: its pixel, kNoPoint when culled
  HugeArray<float> depth;           ///< per point: camera z
  HugeArray<float> u, v;            ///< per point, surface mode: image coordinates
  HugeArray<float> gu, gv;          ///< per point, surface mode with normals: splat_slope's gradient
  /// Surface mode: the pixels whose winner stage 3 hid inside a gap (kWindowGap), which pass 3
  /// gives their inserted front depth; emptied by each call, its capacity kept.
  std::vector<std::uint32_t> gaps;
  /// Surface mode on several threads when pass 1 splats (splats_into_thread_fronts): the front
  /// images of the threads past the first (which splats into `front`), +inf between calls like
  /// `front`, and the pointers to all of them, `front` first.
  std::vector<HugeArray<float>> thread_fronts;
  std::vector<float*> front_slots;
  /// Surface mode on several threads: the sampled rows pass 1b's bands split at; capacity kept.
  std::vector<float> band_rows;
  std::vector<std::size_t> band_starts;  ///< and the first row of each band, the image's height last
  /// Set while a call runs: a call that threw half-way leaves per-pixel entries written, and the
  /// next call then starts from fresh buffers instead of trusting them.
  bool in_use = false;
};

}  // namespace pointvis::detail
