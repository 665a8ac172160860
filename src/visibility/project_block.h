// Internal: camera.h's projection (project_image + image_to_pixel) and stage 1's back-point test
// for a block of points, written as selects so the compiler vectorises the loop, over plain
// arrays. The float operations are those of project_image in its order, so every point gets the
// same pixel and depth as there (the streaming tests compare the masks bit for bit with
// compute_visible_mask's). compute_visible_mask (visible_mask.cpp) has the same loop over its own
// View; the streamed passes (src/stream/) use this one.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pointvis/camera.h"

namespace pointvis {

struct BlockProjection {
  ProjectionMatrix P;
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
