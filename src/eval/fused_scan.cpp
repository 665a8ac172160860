// A fused RGB-D / photogrammetry scan simulated by ray casting (scan_simulation.h): depth frames
// with depth-dependent noise, unprojected with poses that drift slowly from frame to frame, so
// a surface seen from several frames appears in several layers, as registration leaves real scans.
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "pointvis/error.h"
#include "pointvis/scan_simulation.h"
#include "random.h"

namespace pointvis {
namespace {

constexpr std::uint64_t kDriftStream = 0x7c3a1f2b9d4e6a85ULL;
constexpr std::uint64_t kNoiseStream = 0x2d9e8b4c7a1f3e61ULL;

void check(const FusedScanSettings& s) {
  auto ok = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!ok(s.noise.quadratic) || !ok(s.noise.constant) || !ok(s.drift_rotation_deg) || !ok(s.drift_translation))
    throw_bad_argument("fused scan: noise and drift must be finite and >= 0");
  if (s.stride < 1) throw_bad_argument("fused scan: stride = " + std::to_string(s.stride) + "; expected >= 1");
}

// Rodrigues: the rotation by |w| radians about w, row-major.
std::array<double, 9> rotation(Vec3d w) {
  const double angle = length(w);
  if (angle == 0) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const Vec3d k = w * (1 / angle);
  const double c = std::cos(angle), s = std::sin(angle), v = 1 - c;
  return {c + k.x * k.x * v,       k.x * k.y * v - k.z * s, k.x * k.z * v + k.y * s,
          k.y * k.x * v + k.z * s, c + k.y * k.y * v,       k.y * k.z * v - k.x * s,
          k.z * k.x * v - k.y * s, k.z * k.y * v + k.x * s, c + k.z * k.z * v};
}

}  // namespace

Camera drifted_camera(const Camera& camera, std::size_t frame, const FusedScanSettings& s) {
  check(s);
  validate_camera(camera);
  // The drift of frame k: the sum of k independent steps (frame 0 is where the fusion starts).
  Vec3d w, t;
  const double rad = s.drift_rotation_deg * std::numbers::pi / 180;
  for (std::size_t j = 1; j <= frame; ++j) {
    auto n = [&](std::uint64_t axis) { return detail::standard_normal(s.seed ^ kDriftStream, 6 * j + axis); };
    w = w + rad * Vec3d{n(0), n(1), n(2)};
    t = t + s.drift_translation * Vec3d{n(3), n(4), n(5)};
  }
  // The believed camera-to-world rotation is Rot(w) Rc, the eye moved by t; world_to_camera's
  // rotation is its transpose, R Rot(w)^T.
  const auto& m = camera.world_to_camera;
  const std::array<double, 9> q = rotation(w);
  const Vec3d eye = eye_position(camera) + t;
  Camera out = camera;
  for (int r = 0; r < 3; ++r) {
    Vec3d row;
    // (R Rot^T)[r][c] = sum_k R[r][k] Rot[c][k]
    row.x = m[4 * r] * q[0] + m[4 * r + 1] * q[1] + m[4 * r + 2] * q[2];
    row.y = m[4 * r] * q[3] + m[4 * r + 1] * q[4] + m[4 * r + 2] * q[5];
    row.z = m[4 * r] * q[6] + m[4 * r + 1] * q[7] + m[4 * r + 2] * q[8];
    out.world_to_camera[4 * r] = row.x;
    out.world_to_camera[4 * r + 1] = row.y;
    out.world_to_camera[4 * r + 2] = row.z;
    out.world_to_camera[4 * r + 3] = -dot(row, eye);
  }
  return out;
}

ScanPoints simulate_fused_scan(const RayCaster& scene, std::span<const Camera> frames, const FusedScanSettings& s) {
  check(s);
  ScanPoints scan;
  std::uint64_t counter = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Camera& camera = frames[k];
    const DepthImage image = render_depth(scene, camera, s.threads);
    const Camera believed = drifted_camera(camera, k, s);
    for (int y = 0; y < image.height; y += s.stride)
      for (int x = 0; x < image.width; x += s.stride, ++counter) {
        const double z = image.depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) + static_cast<std::size_t>(x)];
        if (!(z > 0)) continue;
        const double measured = z + s.noise.sigma(z) * detail::standard_normal(s.seed ^ kNoiseStream, counter);
        if (!(measured > 0)) continue;
        scan.surface.push_back(to_float(unproject(camera, x + 0.5, y + 0.5, z)));
        scan.cloud.positions.push_back(to_float(unproject(believed, x + 0.5, y + 0.5, measured)));
        scan.sensor.push_back(static_cast<std::uint32_t>(k));
      }
    scan.sensor_positions.push_back(eye_position(believed));
  }
  return scan;
}

}  // namespace pointvis
