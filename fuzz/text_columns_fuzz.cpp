// libFuzzer target for delimited text (XYZ/TXT/CSV: read_text_columns, which read_xyz is) (STYLE.md
// habit 6): any bytes must either parse or throw pointvis::Error. The first byte picks the column
// mode: even, automatic (a header or the column count decides); odd, one of five column specs,
// with skip_header from bit 6. Run:
// pointvis_text_columns_fuzz -max_len=4096 ../tests/corpus/xyz ../tests/corpus/text_columns
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointvis/error.h"
#include "pointvis/scan_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  pointvis::TextColumns columns;
  if (data[0] & 1) {
    static const char* const kSpecs[] = {"x y z", "x,y,z,nx,ny,nz", "x y z r g b", "_ x y z i", "x y z nx ny nz r g b i"};
    columns = pointvis::parse_text_columns(kSpecs[(data[0] / 2u) % 5u]);
    columns.skip_header = (data[0] & 64) != 0;
  }
  try {
    const pointvis::PointCloud cloud =
        pointvis::read_text_columns_bytes(std::as_bytes(std::span<const std::uint8_t>(data + 1, size - 1)), "<fuzz>", columns);
    // What was accepted must hold together: arrays of one length, every normal usable or (0, 0, 0).
    const std::size_t n = cloud.size();
    if (cloud.has_normals() && cloud.normals.size() != n) __builtin_trap();
    if (cloud.has_colors() && cloud.colors.size() != n) __builtin_trap();
    for (const auto& a : cloud.extra)
      if (a.values.size() != n) __builtin_trap();
    for (const auto& v : cloud.normals)
      if (!pointvis::is_usable_normal(v) && !(v.x == 0 && v.y == 0 && v.z == 0)) __builtin_trap();
    if (!std::isfinite(cloud.origin.x) || !std::isfinite(cloud.origin.y) || !std::isfinite(cloud.origin.z)) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
