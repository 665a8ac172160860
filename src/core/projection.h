// Internal: the float projection every pass of the library shares (visibility, rendering,
// scoring, colouring, the streamed passes). Not installed and not part of the public API: users
// ask "which pixel" through pixel_of() and project() in camera.h, which are defined on top of this;
// keeping the float rows internal lets the hot loops change their layout without an API break.
#pragma once

#include <cstdint>

#include "pointvis/camera.h"
#include "pointvis/vec.h"

namespace pointvis::detail {

/// The camera's projection folded into float rows for the hot loops. Without distortion,
/// (a, b, w, z) = M (x, y, z, 1), u = a / w, v = b / w, depth = z: for a perspective camera
/// rows 0-1 are K [R t] and w = z; for an orthographic one w = 1. With distortion, rows 0-2 are
/// [R t] (the camera frame) and the lens model of camera.h's top comment follows.
struct ProjectionMatrix {
  float m[16];
  /// The world-to-camera rotation, row by row: a normal's camera-frame direction (splat_slope).
  float r[9];
  bool distorted = false;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
};
ProjectionMatrix projection_matrix(const Camera& camera);

// The two halves of the projection, written once for project_image and for the block loops of
// the visibility passes (src/visibility/project_block.h), which call them on a copy of the
// numbers held in locals (any type with ProjectionMatrix's member names): the same operations
// in the same order, so every loop gets project_image's pixels and depths bit for bit.

/// Camera z of p.
template <class Rows>
inline __attribute__((always_inline)) float camera_depth(const Rows& P, Vec3f p) {
  return P.m[12] * p.x + P.m[13] * p.y + P.m[14] * p.z + P.m[15];
}

/// Image coordinates of p, with the lens model when Distorted; meaningless unless
/// camera_depth(P, p) > 0.
template <bool Distorted, class Rows>
inline __attribute__((always_inline)) void image_coordinates(const Rows& P, Vec3f p, float& u, float& v) {
  const float* m = P.m;
  const float a = m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3];
  const float b = m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7];
  const float w = m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11];
  if constexpr (!Distorted) {
    u = a / w;
    v = b / w;
  } else {
    const float x = a / w, y = b / w, r2 = x * x + y * y;
    const float radial = 1 + r2 * (P.k1 + r2 * (P.k2 + r2 * P.k3));
    const float xd = x * radial + 2 * P.p1 * x * y + P.p2 * (r2 + 2 * x * x);
    const float yd = y * radial + P.p1 * (r2 + 2 * y * y) + 2 * P.p2 * x * y;
    u = P.fx * xd + P.cx;
    v = P.fy * yd + P.cy;
  }
}

/// Image coordinates and depth of p in float arithmetic; false when p is not in front of the
/// camera (depth <= 0), and then u, v are unset.
inline bool project_image(const ProjectionMatrix& P, Vec3f p, float& u, float& v, float& depth) {
  const float z = camera_depth(P, p);
  if (!(z > 0)) return false;
  if (!P.distorted)
    image_coordinates<false>(P, p, u, v);
  else
    image_coordinates<true>(P, p, u, v);
  depth = z;
  return true;
}

/// The one definition of "which pixel", in the float arithmetic every hot loop uses: projects p,
/// and when it lies in front of the camera (z > 0) and inside the image, stores its pixel index
/// (y * width + x) and depth and returns true. pixel_of() (camera.h) is this same computation, and
/// image_to_pixel its second half (image coordinates -> pixel index, false outside the image).
inline bool image_to_pixel(float u, float v, int width, int height, std::uint32_t& pixel) {
  if (!(u >= 0 && v >= 0 && u < static_cast<float>(width) && v < static_cast<float>(height))) return false;
  // u < width in float can still truncate to width when width is not exactly representable
  // near u; clamp so the index is always inside the image.
  int x = static_cast<int>(u), y = static_cast<int>(v);
  x = x < width ? x : width - 1;
  y = y < height ? y : height - 1;
  pixel = static_cast<std::uint32_t>(y) * static_cast<std::uint32_t>(width) + static_cast<std::uint32_t>(x);
  return true;
}
inline bool project_to_pixel(const ProjectionMatrix& P, int width, int height, Vec3f p,
                             std::uint32_t& pixel, float& depth) {
  float u, v, z;
  if (!project_image(P, p, u, v, z)) return false;
  if (!image_to_pixel(u, v, width, height, pixel)) return false;
  depth = z;
  return true;
}

}  // namespace pointvis::detail
