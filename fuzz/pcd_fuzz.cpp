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
    // What was accepted must hold together: every point of the header kept in its slot, arrays
    // of one length, and every normal either usable or (0, 0, 0) ("no normal").
    const std::size_t n = pcd.points.size();
    if (n != pcd.width * pcd.height) __builtin_trap();
    if (pcd.points.has_normals() && pcd.points.normals.size() != n) __builtin_trap();
    if (pcd.points.has_colors() && pcd.points.colors.size() != n) __builtin_trap();
    for (const auto& attribute : pcd.points.extra)
      if (attribute.values.size() != n) __builtin_trap();
    std::size_t invalid = 0;
    for (const auto& p : pcd.points.positions) invalid += !pointvis::is_usable_position(p);
    if (invalid != pcd.invalid_positions) __builtin_trap();
    for (const auto& v : pcd.points.normals)
      if (!pointvis::is_usable_normal(v) && !(v.x == 0 && v.y == 0 && v.z == 0)) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
