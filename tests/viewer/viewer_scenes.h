// The viewer tests' scene, known by construction: a red sphere in front of a grey wall, seen from a
// camera on the axis through both, so which wall points the sphere hides is a ray-sphere test.
#pragma once

#include <algorithm>
#include <cmath>

#include "pointvis/camera.h"
#include "pointvis/point_cloud.h"
#include "test_support.h"

namespace pointvis::test {

struct SphereWall {
  PointCloud cloud;     ///< wall points first (wall_points of them), then the sphere's
  std::size_t wall_points = 0;
  Vec3d center{0, 0, 0.5};
  double radius = 0.25;
  Camera camera;        ///< on the +z axis, looking at the wall through the sphere
};

/// Wall: a 160 x 160 grid on z = 0 over [-1, 1]^2, normal +z, grey. Sphere: 20,000 points, red.
inline SphereWall sphere_in_front_of_wall() {
  SphereWall s;
  PointCloud wall = grid_plane(-1, 1, -1, 1, 0, 160, 160, true);
  wall.colors.assign(wall.size(), Rgb8{150, 150, 150});
  PointCloud sphere = random_sphere(to_float(s.center), static_cast<float>(s.radius), 20000, 3);
  sphere.colors.assign(sphere.size(), Rgb8{220, 40, 40});
  s.wall_points = wall.size();
  s.cloud = concat(wall, sphere);
  LookAt la;
  la.eye = {0, 0, 3};
  la.target = {0, 0, 0};
  la.width = 320;
  la.height = 240;
  la.fov_y_deg = 50;
  s.camera = make_look_at_camera(la);
  return s;
}

/// Distance from the sphere's centre to the segment eye -> p, minus the radius: < 0 when the
/// sphere blocks the line of sight to p.
inline double sight_line_clearance(const SphereWall& s, Vec3d eye, Vec3d p) {
  const Vec3d d = p - eye;
  const double t = std::clamp(dot(s.center - eye, d) / dot(d, d), 0.0, 1.0);
  return length(eye + d * t - s.center) - s.radius;
}

}  // namespace pointvis::test
