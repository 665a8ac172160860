// Internal: a depth buffer of screen-aligned disks, one per point.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pointvis/camera.h"

namespace pointvis {

/// Per pixel, the nearest depth of any candidate point whose disk of `world_radius` (projected
/// at the point's depth, at least half a pixel) covers the pixel centre; +inf elsewhere.
std::vector<float> splat_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                                      std::span<const std::uint8_t> candidates, double world_radius);

}  // namespace pointvis
