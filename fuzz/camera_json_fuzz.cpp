// libFuzzer target for the camera JSON files (STYLE.md habit 6): the library's camera JSON and
// Open3D's PinholeCameraParameters / Trajectory, dispatched as read_cameras does. Any bytes must
// either parse or throw pointvis::Error; anything else (a crash, a stack overflow on deep nesting,
// a sanitizer report, another exception) is a bug. Every camera accepted must pass validate_camera.
// Run: pointvis_camera_json_fuzz -max_len=4096 ../tests/corpus/camera_json
#include <cstddef>
#include <cstdint>
#include <string>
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
    const pointvis::CameraSet set = value.is_object() && value.contains("class_name")
                                        ? pointvis::camera_formats::open3d_camera(value, "<fuzz>")
                                        : pointvis::camera_formats::camera_json(value, "<fuzz>");
    pointvis::fuzz::require_valid_cameras(set);
  } catch (const pointvis::Error&) {
  }
  // The single-camera entry point the CLI and Python call, on the same bytes.
  try {
    pointvis::validate_camera(pointvis::camera_from_json(std::string(text), "<fuzz>"));
  } catch (const pointvis::Error&) {
  }
  return 0;
}
