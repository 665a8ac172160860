// The front surface of a sparse cloud, for surface mode: every point covers a screen disk the size
// of the point spacing, so farther points cannot show through the gaps between nearer ones, however
// wide the gaps are on screen (close-ups, sparse scans), which the paper's 3x3 window cannot see.
// This is the visibility pass of surface splatting (Zwicker et al. 2001) with screen-aligned disks.
#include <algorithm>
#include <cmath>
#include <limits>

#include "splat_depth.h"
#include "core/projection.h"
#include "depth_key.h"
#include "project_block.h"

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
    const SplatSlope slope = normals.empty() ? SplatSlope{} : splat_slope(P, ortho, positions[i], normals[i], u, v, z, r_world, std::sqrt(d.r2));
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

namespace {

// In groups of kSlopeGroup points, so the loop runs at SIMD width, where the splat would work each
// slope out alone (most of a splat's time with normals, measured with
// bench/visible_mask_bench.cpp). A group none of whose points splats is skipped: in spatial order
// back points and points off the view come in runs.
constexpr std::size_t kSlopeGroup = 16;
template <bool Distorted, bool Ortho>
inline __attribute__((always_inline)) void slopes_of(const detail::ProjectionMatrix& P, float f,
                                                    const Vec3f* __restrict pos, const Vec3f* __restrict nrm,
                                                    const std::uint32_t* __restrict pixel, bool back_in_view,
                                                    const float* __restrict u, const float* __restrict v,
                                                    const float* __restrict z, const float* __restrict radii,
                                                    std::size_t n, float* __restrict gu, float* __restrict gv) {
  const ProjectionLocals l = projection_locals(P);
  for (std::size_t g0 = 0; g0 < n; g0 += kSlopeGroup) {
    const std::size_t g1 = std::min(n, g0 + kSlopeGroup);
    bool splats = false;
    for (std::size_t k = g0; k < g1; ++k) splats |= (pixel[k] != kNoPoint) | (back_in_view & (u[k] == u[k]));
    if (!splats) continue;
    for (std::size_t k = g0; k < g1; ++k) {
      const float r = disk_radius_pixels<Ortho>(radii[k], f, z[k]);
      splat_slope_lane<Distorted, Ortho>(l, pos[k], nrm[k], u[k], v[k], z[k], radii[k], std::sqrt(r * r), gu[k], gv[k]);
    }
  }
}

}  // namespace

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void splat_slopes(const detail::ProjectionMatrix& P, bool orthographic, float f, const Vec3f* positions,
                  const Vec3f* normals, const std::uint32_t* pixel, bool back_points_in_view, const float* u,
                  const float* v, const float* z, const float* radii, std::size_t n, float* gu, float* gv) {
  if (P.distorted)  // perspective only (camera.h)
    slopes_of<true, false>(P, f, positions, normals, pixel, back_points_in_view, u, v, z, radii, n, gu, gv);
  else if (orthographic)
    slopes_of<false, true>(P, f, positions, normals, pixel, back_points_in_view, u, v, z, radii, n, gu, gv);
  else
    slopes_of<false, false>(P, f, positions, normals, pixel, back_points_in_view, u, v, z, radii, n, gu, gv);
}

}  // namespace pointvis
