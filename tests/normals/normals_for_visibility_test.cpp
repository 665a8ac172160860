// normals_for_visibility: the cloud's own normals untouched; otherwise an estimate turned to face
// the cameras; nothing when estimation is declined.
#include "pointvis/pipeline.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace pointvis {
namespace {

TEST(NormalsForVisibility, OwnNormalsAreUsedAsTheyAre) {
  const PointCloud plane = test::grid_plane(-1, 1, -1, 1, 0, 20, 20, /*normal_up=*/false);
  const Camera above = test::look_at({0, 0, 3}, {0, 0, 0}, 64, 64);
  const VisibilityNormals n = normals_for_visibility(plane.positions, plane.normals, true, {&above, 1});
  EXPECT_FALSE(n.was_estimated());
  EXPECT_EQ(n.normals.data(), plane.normals.data());  // no copy, not turned although facing away
}

TEST(NormalsForVisibility, AnOpenScanIsTurnedToFaceItsCamera) {
  // A wall seen from below its box centre: the outward vote alone may face it either way; the view
  // decides, so every estimated normal faces the camera.
  PointCloud wall = test::grid_plane(-1, 1, -1, 1, 0, 30, 30);
  wall.normals.clear();
  for (const Vec3d eye : {Vec3d{0.2, 0.1, 3}, Vec3d{0.2, 0.1, -3}}) {
    const Camera camera = test::look_at(eye, {0, 0, 0}, 64, 64);
    const VisibilityNormals n = normals_for_visibility(wall.positions, {}, true, {&camera, 1});
    ASSERT_TRUE(n.was_estimated());
    ASSERT_EQ(n.normals.size(), wall.size());
    EXPECT_EQ(n.normals.data(), n.estimated.data());
    std::size_t facing = 0;
    for (std::size_t i = 0; i < wall.size(); ++i)
      facing += dot(to_double(n.normals[i]), eye - to_double(wall.positions[i])) > 0;
    EXPECT_EQ(facing, wall.size()) << "eye z " << eye.z;
  }
}

TEST(NormalsForVisibility, NothingWhenDeclinedOrEmpty) {
  PointCloud wall = test::grid_plane(-1, 1, -1, 1, 0, 10, 10);
  const Camera camera = test::look_at({0, 0, 3}, {0, 0, 0}, 64, 64);
  EXPECT_TRUE(normals_for_visibility(wall.positions, {}, false, {&camera, 1}).normals.empty());
  EXPECT_TRUE(normals_for_visibility({}, {}, true, {&camera, 1}).normals.empty());
  // Moved, the span still points at the estimate it came with.
  VisibilityNormals a = normals_for_visibility(wall.positions, {}, true, {&camera, 1});
  const Vec3f* data = a.estimated.data();
  VisibilityNormals b = std::move(a);
  EXPECT_EQ(b.normals.data(), data);
  EXPECT_EQ(b.estimated.data(), data);
}

}  // namespace
}  // namespace pointvis
