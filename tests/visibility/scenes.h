// Scenes built in pixel space: one point on the ray through a chosen pixel centre at a chosen
// depth, so which pixel holds which surface is known exactly.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>

#include "core/projection.h"
#include "pointvis/camera.h"
#include "pointvis/point_cloud.h"

namespace pointvis::test {

inline Camera frontal_camera(int size = 32) {
  LookAt la;
  la.eye = {0, 0, 10};
  la.target = {0, 0, 0};
  la.width = size;
  la.height = size;
  la.fov_y_deg = 40;
  return make_look_at_camera(la);
}

/// Adds a point at the centre of every pixel (x, y) for which depth(x, y) > 0, normal towards the
/// eye, colour `color`.
inline void add_pixel_layer(PointCloud& cloud, const Camera& c, const std::function<double(int, int)>& depth,
                            Rgb8 color) {
  const Vec3d eye = eye_position(c);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const double d = depth(x, y);
      if (!(d > 0)) continue;
      const Vec3d p = unproject(c, x + 0.5, y + 0.5, d);
      cloud.positions.push_back(to_float(p));
      cloud.normals.push_back(to_float(normalize(eye - p)));
      cloud.colors.push_back(color);
    }
}

/// The pixel (x, y) that `p` lands on in `c` (the library's projection), nullopt off the image:
/// for telling the points of a pixel-space scene apart by where they fall.
inline std::optional<std::array<int, 2>> pixel_of(const Camera& c, Vec3f p) {
  std::uint32_t pixel;
  float depth;
  if (!detail::project_to_pixel(detail::projection_matrix(c), c.width, c.height, p, pixel, depth)) return std::nullopt;
  const auto w = static_cast<std::uint32_t>(c.width);
  return std::array<int, 2>{static_cast<int>(pixel % w), static_cast<int>(pixel / w)};
}

}  // namespace pointvis::test
