// Internal: core/projection.h's projection (project_image + image_to_pixel) and stage 1's back-point test
// for a block of points, written as selects so the compiler vectorises the loop, over plain
// arrays. The float operations are those of project_image in its order, so every point gets the
// same pixel and depth as there (the streaming tests compare the masks bit for bit with
// compute_visible_mask's). compute_visible_mask (visible_mask.cpp) runs its own loop over its View
// (it also counts unusable points and clears the mask as it goes), the streamed passes
// (src/stream/) run project_block; both loops are made of the per-point pieces below, so they
// cannot drift apart.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointvis/camera.h"
#include "core/projection.h"

namespace pointvis {

/// A ProjectionMatrix's numbers as a plain local of the loop: the loops' stores (the mask's bytes)
/// may alias anything, and a member read through a reference would be reloaded per point, which
/// keeps the loop scalar.
struct ProjectionLocals {
  float m[16];
  float r[9];
  float k1, k2, k3, p1, p2;
  float fx, fy, cx, cy;
};
inline ProjectionLocals projection_locals(const detail::ProjectionMatrix& P) {
  ProjectionLocals l;
  for (int k = 0; k < 16; ++k) l.m[k] = P.m[k];
  for (int k = 0; k < 9; ++k) l.r[k] = P.r[k];
  l.k1 = P.k1, l.k2 = P.k2, l.k3 = P.k3, l.p1 = P.p1, l.p2 = P.p2;
  l.fx = P.fx, l.fy = P.fy, l.cx = P.cx, l.cy = P.cy;
  return l;
}

/// detail::project_image without its early return: camera z, and the image coordinates u, v
/// (meaningless where z <= 0, and then left to the caller's select).
template <bool Distorted>
inline __attribute__((always_inline)) void project_point(const ProjectionLocals& l, Vec3f p, float& z, float& u,
                                                         float& v) {
  z = detail::camera_depth(l, p);
  detail::image_coordinates<Distorted>(l, p, u, v);
}

/// Stage 1's test with towards_camera's V spelled out per projection, so the loop has no branch:
/// true when the normal n faces away from the camera. A zero or NaN normal ("no normal") gives a
/// dot product that is not < 0, so the point passes.
template <bool Ortho>
inline __attribute__((always_inline)) bool faces_away(Vec3f p, Vec3f n, Vec3f eye, Vec3f constant) {
  const Vec3f t = Ortho ? constant : eye - p;
  return t.x * n.x + t.y * n.y + t.z * n.z < 0;
}

/// The column and row (x, y) of clamped_pixel (below): u and v converted only when in_view (a float
/// outside int's range has no defined conversion), meaningless otherwise.
inline __attribute__((always_inline)) void clamped_column_row(bool in_view, float u, float v, int width, int height,
                                                              int& xc, int& yc) {
  const int x = static_cast<int>(in_view ? u : 0.0f), y = static_cast<int>(in_view ? v : 0.0f);
  xc = x < width ? x : width - 1;
  yc = y < height ? y : height - 1;
}
/// detail::image_to_pixel as selects: the pixel index (y * width + x) of (u, v), clamped as there;
/// meaningless where not in_view.
inline __attribute__((always_inline)) std::uint32_t clamped_pixel(bool in_view, float u, float v, int width,
                                                                  int height) {
  int xc, yc;
  clamped_column_row(in_view, u, v, width, height, xc, yc);
  return static_cast<std::uint32_t>(yc) * static_cast<std::uint32_t>(width) + static_cast<std::uint32_t>(xc);
}

struct BlockProjection {
  detail::ProjectionMatrix P;
  TowardsCamera towards;
  int width = 0, height = 0;
  bool orthographic = false;
  bool back = false;  ///< run the back-point test (normals given)
};
BlockProjection block_projection(const Camera& camera, bool back_points);

struct BlockCounts {
  std::uint32_t outside = 0, back = 0;
};

/// For points [0, n): pixel[i] = the pixel index, or kNoPoint for a point outside the view or a
/// back point; depth, u, v as project_image gives them (unset where outside). `normals` is read
/// only when the back test runs. Compiled for the x86-64 baseline and for AVX2, picked by the CPU.
BlockCounts project_block(const BlockProjection& projection, const Vec3f* positions, const Vec3f* normals,
                          std::size_t n, std::uint32_t* pixel, float* depth, float* u, float* v);

}  // namespace pointvis
