#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pointvis/visibility.h"
#include "scenes.h"

namespace pointvis {
namespace {

double angle_deg(Vec3f a, Vec3f b) {
  double c = dot(normalize(to_double(a)), normalize(to_double(b)));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180 / std::numbers::pi;
}

TEST(FourNeighbourNormal, OnAPlaneIsThePlaneNormal) {
  // Irregular neighbours in the plane z = 1, going round P: the normal is exactly +-z.
  Vec3f p{0.1f, 0.2f, 1};
  Vec3f n = four_neighbour_normal(p, {-0.7f, -0.5f, 1}, {0.9f, -0.3f, 1}, {0.6f, 1.1f, 1}, {-0.4f, 0.8f, 1});
  EXPECT_NEAR(std::abs(normalize(n).z), 1.0, 1e-6);
  EXPECT_NEAR(n.x, 0, 1e-6);
  EXPECT_NEAR(n.y, 0, 1e-6);
}

TEST(FourNeighbourNormal, ThePapersListedOrderCancelsWhichIsWhyWeGoRound) {
  // Upper-left, upper-right, lower-left, lower-right in that order: the four cross products of a
  // symmetric neighbourhood sum to zero, so that order cannot be what the formula means.
  Vec3f p{0, 0, 0}, ul{-1, -1, 0}, ur{1, -1, 0}, ll{-1, 1, 0}, lr{1, 1, 0};
  Vec3f listed = four_neighbour_normal(p, ul, ur, ll, lr);
  EXPECT_NEAR(length(listed), 0, 1e-6);
  Vec3f around = four_neighbour_normal(p, ul, ur, lr, ll);
  EXPECT_NEAR(std::abs(normalize(around).z), 1, 1e-6);
}

TEST(FourNeighbourNormal, OnASphereIsRadialWithinAFewDegrees) {
  // Neighbours at about 0.05 rad around points of the unit sphere, in the four quadrants of the
  // tangent plane (irregular offsets).
  for (Vec3d dir : {Vec3d{0, 0, 1}, Vec3d{1, 2, 3}, Vec3d{-1, 0.3, 0.2}}) {
    Vec3d n = normalize(dir);
    Vec3d t1 = normalize(cross(n, std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}));
    Vec3d t2 = cross(n, t1);
    auto on_sphere = [&](double a, double b) { return to_float(normalize(n + t1 * a + t2 * b)); };
    Vec3f p = to_float(n);
    Vec3f pn = four_neighbour_normal(p, on_sphere(-0.05, -0.04), on_sphere(0.06, -0.05), on_sphere(0.04, 0.05),
                                     on_sphere(-0.05, 0.06));
    double a = angle_deg(pn, p);
    EXPECT_LT(std::min(a, 180 - a), 3.0);
  }
}

TEST(FillGaps, HolesGetFrontDepthColourAndNormal) {
  Camera c = test::frontal_camera();
  auto is_hole = [](int x, int y) { return x % 5 == 2 && y % 5 == 2; };
  PointCloud cloud;
  test::add_pixel_layer(cloud, c, [&](int x, int y) { return is_hole(x, y) ? 0.0 : 4.0; }, {250, 10, 10});
  test::add_pixel_layer(cloud, c, [](int, int) { return 6.0; }, {10, 10, 250});
  DepthBuffer b = build_depth_buffer(c, cloud.positions);
  auto hidden = window_hidden_pixels(b);
  InsertedPoints ins = fill_gaps(c, b, hidden, view(cloud));
  std::size_t holes = 0;
  for (auto h : hidden) holes += h;
  ASSERT_EQ(ins.positions.size(), holes);
  ASSERT_GT(holes, 0u);
  for (std::size_t j = 0; j < ins.positions.size(); ++j) {
    const auto px = static_cast<int>(ins.pixel[j] % static_cast<std::uint32_t>(c.width));
    const auto py = static_cast<int>(ins.pixel[j] / static_cast<std::uint32_t>(c.width));
    EXPECT_TRUE(is_hole(px, py));
    EXPECT_EQ(pixel_of(c, to_double(ins.positions[j])), ins.pixel[j]);
    EXPECT_NEAR(to_camera(c, to_double(ins.positions[j])).z, 4.0, 1e-4);
    EXPECT_EQ(ins.colors[j], (Rgb8{250, 10, 10}));
    // The front points are a plane facing the camera (the frontal camera looks down -z), and the
    // normal is oriented towards the eye.
    EXPECT_LT(angle_deg(ins.normals[j], {0, 0, 1}), 1.0);
    EXPECT_GE(ins.replaces[j], cloud.size() / 2);  // the replaced point is on the back plane
  }
}

TEST(FillGaps, TiltedFrontSurfaceGetsItsOwnNormal) {
  // Front plane z_world = 0.3 x_world (tilted about the y axis), seen through 1-pixel holes over a
  // far wall; the inserted normals follow the plane: (-0.3, 0, 1) normalised.
  Camera c = test::frontal_camera(40);
  auto is_hole = [](int x, int y) { return x % 6 == 3 && y % 6 == 3; };
  PointCloud cloud;
  const Vec3d eye = eye_position(c);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      if (is_hole(x, y)) continue;
      // Intersect the pixel's ray with the plane z = 0.3 x.
      Vec3d d = unproject(c, x + 0.5, y + 0.5, 1.0) - eye;
      double t = (0.3 * eye.x - eye.z) / (d.z - 0.3 * d.x);
      cloud.positions.push_back(to_float(eye + d * t));
      cloud.normals.push_back(to_float(normalize(Vec3d{-0.3, 0, 1})));
    }
  test::add_pixel_layer(cloud, c, [](int, int) { return 16.0; }, {0, 0, 0});
  cloud.colors.clear();
  DepthBuffer b = build_depth_buffer(c, cloud.positions);
  auto hidden = window_hidden_pixels(b);
  InsertedPoints ins = fill_gaps(c, b, hidden, view(cloud));
  ASSERT_GT(ins.positions.size(), 0u);
  EXPECT_TRUE(ins.colors.empty());
  for (const Vec3f& n : ins.normals) EXPECT_LT(angle_deg(n, to_float(normalize(Vec3d{-0.3, 0, 1}))), 2.0);
}

}  // namespace
}  // namespace pointvis
