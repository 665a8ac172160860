// libFuzzer target for the OBJ reader (STYLE.md habit 6): any bytes must either parse or throw
// pointvis::Error; anything else (a crash, a sanitizer report, another exception, a huge
// allocation) is a bug. Run: pointvis_obj_fuzz -max_len=4096 ../tests/corpus/obj
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointvis/error.h"
#include "pointvis/io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const pointvis::Mesh mesh = pointvis::read_obj_bytes(std::as_bytes(std::span<const std::uint8_t>(data, size)), "<fuzz>");
    // What was accepted must hold together: finite vertices, arrays of one length, triangles
    // indexing vertices that exist.
    const std::size_t n = mesh.positions.size();
    for (const auto& p : mesh.positions)
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) __builtin_trap();
    if (!mesh.normals.empty() && mesh.normals.size() != n) __builtin_trap();
    if (!mesh.colors.empty() && mesh.colors.size() != n) __builtin_trap();
    for (const auto& t : mesh.triangles)
      for (std::uint32_t index : t)
        if (index >= n) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
