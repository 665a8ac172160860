// libFuzzer target for the COLMAP binary model reader (STYLE.md habit 6): any bytes must either
// parse or throw pointvis::Error, and every camera accepted must pass validate_camera. The input is
// a uint32 (little-endian) byte count, that many bytes of cameras.bin, then images.bin; the same
// bytes are also read whole as points3D.bin. Run:
// pointvis_colmap_binary_fuzz -max_len=4096 ../tests/corpus/colmap_binary
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <set>
#include <span>

#include "fuzz_checks.h"
#include "pointvis/camera.h"
#include "pointvis/colmap.h"
#include "pointvis/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  if (size >= 4) {
    std::uint32_t split = 0;
    std::memcpy(&split, data, 4);
    const std::size_t cameras = std::min<std::size_t>(split, size - 4);
    try {
      const pointvis::ColmapModel model =
          pointvis::parse_colmap_binary(bytes.subspan(4, cameras), bytes.subspan(4 + cameras), "<cameras.bin>", "<images.bin>");
      std::set<int> ids;
      for (const pointvis::ColmapImage& image : model.images) {
        if (!ids.insert(image.image_id).second || image.name.empty()) __builtin_trap();
        pointvis::fuzz::require_valid_camera(image.camera);
      }
    } catch (const pointvis::Error&) {
    }
  }
  try {
    const pointvis::PointCloud points = pointvis::parse_colmap_points_binary(bytes, "<points3D.bin>");
    if (points.colors.size() != points.size()) __builtin_trap();
    for (const auto& a : points.extra)
      if (a.values.size() != points.size()) __builtin_trap();
  } catch (const pointvis::Error&) {
  }
  return 0;
}
