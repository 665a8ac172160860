// libFuzzer target for NeRF transforms.json (STYLE.md habit 6): any bytes must either parse or throw
// pointvis::Error, and every camera accepted must pass validate_camera. Frames are kept whether or
// not their image exists (the folder named here does not), so the parse does not depend on files.
// Run: pointvis_nerf_fuzz -max_len=4096 ../tests/corpus/nerf
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_checks.h"
#include "io/camera_formats.h"
#include "io/json_fields.h"
#include "pointvis/camera.h"
#include "pointvis/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const pointvis::json_fields::json value = pointvis::json_fields::parse(text, "<fuzz>");
    const pointvis::CameraSet set =
        pointvis::camera_formats::nerf_transforms(value, "/nonexistent-pointvis-fuzz/transforms.json", false);
    pointvis::fuzz::require_valid_cameras(set);
  } catch (const pointvis::Error&) {
  }
  return 0;
}
