#include <gtest/gtest.h>

#include <cmath>

#include "pointvis/error.h"
#include "pointvis/visibility.h"
#include "test_support.h"

namespace pointvis {
namespace {

// Unit sphere at the origin, eye at (0, 0, 10): a point p (normal p) faces the eye iff
// (eye - p) . p >= 0  <=>  10 p.z >= |p|^2 = 1  <=>  p.z >= 0.1.
TEST(BackPoints, SphereKeepsExactlyThePointsFacingTheEye) {
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 20000, 7);
  Camera c = test::look_at({0, 0, 10}, {0, 0, 0}, 64, 64);
  std::vector<std::uint8_t> visible(s.size(), 1);
  std::size_t removed = remove_back_points(c, s.positions, s.normals, visible);
  std::size_t expected_removed = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double z = s.positions[i].z;
    if (std::abs(z - 0.1) < 1e-5) continue;  // too close to the terminator for float rounding
    EXPECT_EQ(visible[i] != 0, z > 0.1) << "point " << i << " z=" << z;
    expected_removed += z < 0.1;
  }
  EXPECT_NEAR(static_cast<double>(removed), static_cast<double>(expected_removed), 2.0);
}

TEST(BackPoints, OnlyClearsAndCountsSetEntries) {
  PointCloud plane = test::grid_plane(-1, 1, -1, 1, 0, 4, 4, /*normal_up=*/false);  // faces -z
  Camera c = test::look_at({0, 0, 5}, {0, 0, 0}, 1024, 1024);
  std::vector<std::uint8_t> visible(plane.size(), 1);
  visible[3] = 0;
  EXPECT_EQ(remove_back_points(c, plane.positions, plane.normals, visible), plane.size() - 1);
  for (auto v : visible) EXPECT_EQ(v, 0);
  // Edge-on normals (V . N == 0) are kept.
  std::vector<Vec3f> pos{{0, 0, 0}}, nrm{{1, 0, 0}};
  std::vector<std::uint8_t> vis{1};
  EXPECT_EQ(remove_back_points(c, pos, nrm, vis), 0u);
  EXPECT_EQ(vis[0], 1);
}

// Spans of different lengths are an error in every build (not an assert compiled out in Release),
// and the mask is left as it was.
TEST(BackPoints, MismatchedSpansThrowBadArgument) {
  const Camera c = test::look_at({0, 0, 10}, {0, 0, 0}, 1024, 1024);
  std::vector<Vec3f> positions(3, Vec3f{0, 0, 0}), normals(2, Vec3f{0, 0, 1});
  std::vector<std::uint8_t> visible(3, 1);
  const Error e =
      test::expect_error(ErrorKind::bad_argument, [&] { remove_back_points(c, positions, normals, visible); });
  EXPECT_NE(e.message().find("2 normals"), std::string::npos) << e.message();
  EXPECT_EQ(visible, std::vector<std::uint8_t>(3, 1));
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// An orthographic camera looking down -z sees every point of the unit sphere with n.z > 0: the
// direction to the camera is the same (+z) everywhere, unlike a perspective eye.
TEST(BackPoints, OrthographicViewUsesTheConstantDirection) {
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 5000, 11);
  LookAt la;
  la.eye = {0, 0, 3};
  la.ortho_height = 3;
  la.width = 32;
  la.height = 32;
  Camera c = make_look_at_camera(la);
  std::vector<std::uint8_t> visible(s.size(), 1);
  remove_back_points(c, s.positions, s.normals, visible);
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (std::abs(s.normals[i].z) < 1e-6f) continue;
    EXPECT_EQ(visible[i] != 0, s.normals[i].z > 0) << i;
  }
}

}  // namespace
}  // namespace pointvis
