// libFuzzer target for the PLY reader (STYLE.md habit 6): any bytes must either parse or throw
// pointvis::Error; anything else (a crash, a sanitizer report, another exception, a huge
// allocation) is a bug. Run: pointvis_ply_fuzz -max_len=4096 ../tests/corpus/ply
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointvis/error.h"
#include "pointvis/io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const pointvis::PlyData ply =
        pointvis::read_ply_bytes(std::as_bytes(std::span<const std::uint8_t>(data, size)), "<fuzz>");
    // What was accepted must hold together.
    const std::size_t n = ply.points.size();
    if (ply.points.has_normals() && ply.points.normals.size() != n) __builtin_trap();
    if (ply.points.has_colors() && ply.points.colors.size() != n) __builtin_trap();
    for (const auto& attribute : ply.points.extra)
      if (attribute.values.size() != n) __builtin_trap();
    for (const auto& triangle : ply.triangles)
      for (std::uint32_t index : triangle)
        if (index >= n) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
