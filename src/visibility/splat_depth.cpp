// The front surface of a sparse cloud, for surface mode: every point covers a screen disk the size
// of the point spacing, so farther points cannot show through the gaps between nearer ones, however
// wide the gaps are on screen (close-ups, sparse scans), which the paper's 3x3 window cannot see.
// This is the visibility pass of surface splatting (Zwicker et al. 2001) with screen-aligned disks.
#include <algorithm>
#include <cmath>
#include <limits>

#include "splat_depth.h"
#include "core/projection.h"

namespace pointvis {

std::vector<float> splat_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                                      std::span<const std::uint8_t> candidates, float world_radius,
                                      std::span<const float> point_radii, std::span<const Vec3f> normals) {
  const int w = camera.width, h = camera.height;
  std::vector<float> depth(static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                           std::numeric_limits<float>::infinity());
  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  const bool ortho = camera.projection == Projection::orthographic;
  const float f = static_cast<float>(std::min(camera.fx, camera.fy));

  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!candidates.empty() && !candidates[i]) continue;
    float u, v, z;
    if (!detail::project_image(P, positions[i], u, v, z)) continue;
    Disk d;
    const float r_world = point_radii.empty() ? world_radius : point_radii[i];
    if (!disk_of(u, v, z, r_world, f, ortho, w, h, d)) continue;
    const SplatSlope slope = normals.empty() ? SplatSlope{} : splat_slope(P, positions[i], normals[i], u, v, z, r_world, std::sqrt(d.r2));
    for (int y = d.y0; y <= d.y1; ++y) {
      int xa, xb;
      disk_row(d, y, xa, xb);
      const float dy = static_cast<float>(y) + 0.5f - d.v;
      float* row = depth.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
      for (int x = xa; x <= xb; ++x) {
        // Pixel centres inside the disk take the plane's depth; the point's own pixel, which
        // disk_row adds whatever the radius, takes the point's depth (below).
        const float dx = static_cast<float>(x) + 0.5f - d.u;
        if (dx * dx + dy * dy <= d.r2) row[x] = std::min(row[x], z + slope.gu * dx + slope.gv * dy);
      }
    }
    float& own = depth[static_cast<std::size_t>(d.own_y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(d.own_x)];
    own = std::min(own, z);
  }
  return depth;
}

}  // namespace pointvis
