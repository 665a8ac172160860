// Internal: the buffers behind VisibilityScratch (visibility.h), which only compute_visible_mask
// reads and writes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/huge_pages.h"
#include "pointvis/visibility.h"

namespace pointvis::detail {

/// A per-point array that pass 1 writes before any pass reads it (for every point, or for every
/// point a later pass reads), so it is left uninitialised: a fresh one costs no memset, and its
/// pages are first touched by pass 1's threads, not by one thread clearing them (on the 1M-point
/// cloud, 24 MB the one-view command cleared for nothing).
template <class T>
class PointArray {
 public:
  /// Room for n entries, their values unspecified; keeps the storage when it is large enough.
  void ensure(std::size_t n) {
    if (n <= size_) return;
    data_.reset();
    data_ = std::make_unique_for_overwrite<T[]>(n);
    size_ = n;
    advise_huge_pages(data_.get(), n * sizeof(T));
  }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }

 private:
  std::unique_ptr<T[]> data_;
  std::size_t size_ = 0;
};

struct ScratchBuffers {
  int width = 0, height = 0;
  std::vector<std::uint64_t> keys;    ///< per pixel: (depth bits << 32) | point; all ones when empty
  std::vector<float> front;           ///< per pixel, surface mode: front-surface depth; +inf when empty
  std::vector<std::uint8_t> hidden;   ///< per pixel: 1 where stage 3 hid the pixel's point
  PointArray<std::uint32_t> pixel;    ///< per point: its pixel, kNoPoint when culled
  PointArray<float> depth;            ///< per point: camera z
  PointArray<float> u, v;             ///< per point, surface mode: image coordinates
  PointArray<float> gu, gv;           ///< per point, surface mode with normals: splat_slope's gradient
  /// Set while a call runs: a call that threw half-way leaves per-pixel entries written, and the
  /// next call then starts from fresh buffers instead of trusting them.
  bool in_use = false;
};

}  // namespace pointvis::detail
