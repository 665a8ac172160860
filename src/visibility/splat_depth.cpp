// The front surface of a sparse cloud, for surface mode: every point covers a screen disk the size
// of the point spacing, so farther points cannot show through the gaps between nearer ones, however
// wide the gaps are on screen (close-ups, sparse scans), which the paper's 3x3 window cannot see.
// This is the visibility pass of surface splatting (Zwicker et al. 2001) with screen-aligned disks.
#include <algorithm>
#include <cmath>
#include <limits>

#include "splat_depth.h"

namespace pointvis {

std::vector<float> splat_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                                      std::span<const std::uint8_t> candidates, double world_radius) {
  const int w = camera.width, h = camera.height;
  std::vector<float> depth(static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                           std::numeric_limits<float>::infinity());
  const ProjectionMatrix P = projection_matrix(camera);
  const bool ortho = camera.projection == Projection::orthographic;
  const float f = static_cast<float>(std::min(camera.fx, camera.fy));
  const float r_world = static_cast<float>(world_radius);
  constexpr float kMaxRadius = 64;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!candidates.empty() && !candidates[i]) continue;
    float u, v, z;
    if (!project_image(P, positions[i], u, v, z)) continue;
    const float r = std::clamp(r_world * f / (ortho ? 1.0f : z), 0.5f, kMaxRadius);
    if (!(u > -r && v > -r && u < static_cast<float>(w) + r && v < static_cast<float>(h) + r)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(u - r))), x1 = std::min(w - 1, static_cast<int>(std::floor(u + r)));
    const int y0 = std::max(0, static_cast<int>(std::floor(v - r))), y1 = std::min(h - 1, static_cast<int>(std::floor(v + r)));
    const float r2 = r * r;
    for (int y = y0; y <= y1; ++y) {
      const float dy = static_cast<float>(y) + 0.5f - v;
      float* row = depth.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
      for (int x = x0; x <= x1; ++x) {
        const float dx = static_cast<float>(x) + 0.5f - u;
        // The point's own pixel always counts, whatever the radius.
        const bool own = x == static_cast<int>(u) && y == static_cast<int>(v);
        if ((dx * dx + dy * dy <= r2 || own) && z < row[x]) row[x] = z;
      }
    }
  }
  return depth;
}

}  // namespace pointvis
