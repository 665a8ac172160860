// libFuzzer target for the LAS reader (STYLE.md habit 6): any bytes must either parse or throw
// pointvis::Error; anything else (a crash, a sanitizer report, another exception, a huge
// allocation) is a bug. Run: pointvis_las_fuzz -max_len=4096 ../tests/corpus/las
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointvis/error.h"
#include "pointvis/scan_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const pointvis::LasData las =
        pointvis::read_las_bytes(std::as_bytes(std::span<const std::uint8_t>(data, size)), "<fuzz>");
    // What was accepted must hold together: one entry per point everywhere, finite positions.
    const std::size_t n = las.points.size();
    if (n != las.header.point_count) __builtin_trap();
    if (las.points.has_colors() && las.points.colors.size() != n) __builtin_trap();
    for (const auto& attribute : las.points.extra)
      if (attribute.values.size() != n) __builtin_trap();
    for (const auto& p : las.points.positions)
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
