// Block projection (project_block.h).
#include "project_block.h"

#include "pointvis/visibility.h"

namespace pointvis {
namespace {

template <bool Distorted, bool Back, bool Ortho>
inline __attribute__((always_inline)) BlockCounts project_loop(const BlockProjection& bp, const Vec3f* __restrict pos,
                                                               const Vec3f* __restrict nrm, std::size_t n,
                                                               std::uint32_t* __restrict pixel_out, float* __restrict depth_out,
                                                               float* __restrict u_out, float* __restrict v_out) {
  // Everything the loop reads is copied to locals first, so nothing is reloaded per point.
  float m[16];
  for (int k = 0; k < 16; ++k) m[k] = bp.P.m[k];
  const float k1 = bp.P.k1, k2 = bp.P.k2, k3 = bp.P.k3, p1 = bp.P.p1, p2 = bp.P.p2;
  const float fx = bp.P.fx, fy = bp.P.fy, cx = bp.P.cx, cy = bp.P.cy;
  const Vec3f eye = bp.towards.eye, constant = bp.towards.constant;
  const int iw = bp.width, ih = bp.height;
  const float W = static_cast<float>(iw), H = static_cast<float>(ih);
  std::uint32_t outside = 0, back = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f p = pos[i];
    const float z = m[12] * p.x + m[13] * p.y + m[14] * p.z + m[15];
    const float a = m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3];
    const float b = m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7];
    const float w = m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11];
    float u, vv;
    if constexpr (!Distorted) {
      u = a / w;
      vv = b / w;
    } else {
      const float x = a / w, y = b / w, r2 = x * x + y * y;
      const float radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const float xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
      const float yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
      u = fx * xd + cx;
      vv = fy * yd + cy;
    }
    const bool in_view = (z > 0) & (u >= 0) & (vv >= 0) & (u < W) & (vv < H);
    bool is_back = false;
    if constexpr (Back) {
      // towards_camera's V, spelled out per projection so the loop has no branch.
      const Vec3f nv = nrm[i];
      const Vec3f t = Ortho ? constant : eye - p;
      is_back = t.x * nv.x + t.y * nv.y + t.z * nv.z < 0;
    }
    // Converted only when in range (a float outside int's range has no defined conversion);
    // clamped as image_to_pixel does.
    const int x = static_cast<int>(in_view ? u : 0.0f), y = static_cast<int>(in_view ? vv : 0.0f);
    const int xc = x < iw ? x : iw - 1, yc = y < ih ? y : ih - 1;
    const std::uint32_t pixel = static_cast<std::uint32_t>(yc) * static_cast<std::uint32_t>(iw) + static_cast<std::uint32_t>(xc);
    pixel_out[i] = in_view & !is_back ? pixel : kNoPoint;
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
  return {projection_matrix(camera), towards_camera(camera), camera.width, camera.height,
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
