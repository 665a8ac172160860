// What the camera fuzzers require of every camera a reader accepts (STYLE.md habit 6): that the
// rest of the library accepts it too. A reader that hands on a camera validate_camera refuses
// has let a bad value through, so the fuzzer stops there (__builtin_trap) instead of catching.
#pragma once

#include "io/camera_formats.h"
#include "pointvis/camera.h"
#include "pointvis/error.h"

namespace pointvis::fuzz {

inline void require_valid_camera(const Camera& camera) {
  try {
    validate_camera(camera);
  } catch (const Error&) {
    __builtin_trap();
  }
}

/// A set a reader returned: at least one camera (an empty set must be an Error instead), each valid.
inline void require_valid_cameras(const CameraSet& set) {
  if (set.cameras.empty()) __builtin_trap();
  for (const NamedCamera& c : set.cameras) require_valid_camera(c.camera);
}

}  // namespace pointvis::fuzz
