// libFuzzer target for the Leica PTS reader (STYLE.md habit 6): any bytes must either parse or
// throw pointvis::Error. Run: pointvis_pts_fuzz -max_len=4096 ../tests/corpus/pts
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointvis/error.h"
#include "pointvis/scan_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const pointvis::PointCloud cloud =
        pointvis::read_pts_bytes(std::as_bytes(std::span<const std::uint8_t>(data, size)), "<fuzz>");
    const std::size_t n = cloud.size();
    if (cloud.has_colors() && cloud.colors.size() != n) __builtin_trap();
    for (const auto& a : cloud.extra)
      if (a.values.size() != n) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
