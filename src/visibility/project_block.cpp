// Block projection (project_block.h).
#include "project_block.h"
#include "core/projection.h"

#include "pointvis/visibility.h"

namespace pointvis {
namespace {

template <bool Distorted, bool Back, bool Ortho>
inline __attribute__((always_inline)) BlockCounts project_loop(const BlockProjection& bp, const Vec3f* __restrict pos,
                                                               const Vec3f* __restrict nrm, std::size_t n,
                                                               std::uint32_t* __restrict pixel_out, float* __restrict depth_out,
                                                               float* __restrict u_out, float* __restrict v_out) {
  // Everything the loop reads is copied to locals first, so nothing is reloaded per point.
  const ProjectionLocals l = projection_locals(bp.P);
  const Vec3f eye = bp.towards.eye, constant = bp.towards.constant;
  const int iw = bp.width, ih = bp.height;
  const float W = static_cast<float>(iw), H = static_cast<float>(ih);
  std::uint32_t outside = 0, back = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f p = pos[i];
    float z, u, vv;
    project_point<Distorted>(l, p, z, u, vv);
    const bool in_view = (z > 0) & (u >= 0) & (vv >= 0) & (u < W) & (vv < H);
    bool is_back = false;
    if constexpr (Back) is_back = faces_away<Ortho>(p, nrm[i], eye, constant);
    const std::uint32_t pixel = clamped_pixel(in_view, u, vv, iw, ih);
    pixel_out[i] = (in_view & !is_back) ? pixel : kNoPoint;
    depth_out[i] = z;
    u_out[i] = u;
    v_out[i] = vv;
    outside += in_view ? 0u : 1u;
    back += in_view && is_back ? 1u : 0u;
  }
  return {outside, back};
}

}  // namespace

BlockProjection block_projection(const Camera& camera, bool back_points) {
  return {detail::projection_matrix(camera), towards_camera(camera), camera.width, camera.height,
          camera.projection == Projection::orthographic, back_points};
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
BlockCounts project_block(const BlockProjection& bp, const Vec3f* positions, const Vec3f* normals, std::size_t n,
                          std::uint32_t* pixel, float* depth, float* u, float* v) {
  if (bp.P.distorted) {
    if (!bp.back) return project_loop<true, false, false>(bp, positions, normals, n, pixel, depth, u, v);
    return bp.orthographic ? project_loop<true, true, true>(bp, positions, normals, n, pixel, depth, u, v)
                           : project_loop<true, true, false>(bp, positions, normals, n, pixel, depth, u, v);
  }
  if (!bp.back) return project_loop<false, false, false>(bp, positions, normals, n, pixel, depth, u, v);
  return bp.orthographic ? project_loop<false, true, true>(bp, positions, normals, n, pixel, depth, u, v)
                         : project_loop<false, true, false>(bp, positions, normals, n, pixel, depth, u, v);
}

}  // namespace pointvis
