// libFuzzer target for the PCD reader (STYLE.md habit 6): any bytes must either parse or throw
// pointvis::Error; anything else (a crash, a sanitizer report, another exception, a huge
// allocation) is a bug. Run: pointvis_pcd_fuzz -max_len=4096 ../tests/corpus/pcd
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointvis/error.h"
#include "pointvis/scan_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const pointvis::PcdData pcd =
        pointvis::read_pcd_bytes(std::as_bytes(std::span<const std::uint8_t>(data, size)), "<fuzz>");
    // What was accepted must hold together: every point kept or counted, arrays of one length,
    // finite positions and non-zero finite normals.
    const std::size_t n = pcd.points.size();
    if (n + pcd.dropped_invalid_positions + pcd.dropped_invalid_normals != pcd.width * pcd.height) __builtin_trap();
    if (pcd.points.has_normals() && pcd.points.normals.size() != n) __builtin_trap();
    if (pcd.points.has_colors() && pcd.points.colors.size() != n) __builtin_trap();
    for (const auto& attribute : pcd.points.extra)
      if (attribute.values.size() != n) __builtin_trap();
    for (const auto& p : pcd.points.positions)
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) __builtin_trap();
    for (const auto& v : pcd.points.normals)
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z) || (v.x == 0 && v.y == 0 && v.z == 0))
        __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
