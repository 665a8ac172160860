// orient_pieces_toward_views: a wall seen from its front, which consistent_outward turns to face
// away when the box centre lies in front of it, is turned back; a closed object stays outward.
#include <gtest/gtest.h>

#include "pointvis/error.h"
#include "pointvis/normals.h"
#include "pointvis/visibility.h"
#include "test_support.h"

namespace pointvis {
namespace {

Camera front_camera() { return test::look_at({0, 0, 6}, {0, 0, 0}, 128, 128); }

TEST(OrientByViews, TurnsAWallBackToFaceItsCameraAndLeavesASphereOutward) {
  // A wall at z = -2 behind a sphere at the origin: the box centre is in front of the wall, so
  // "away from the centre" makes the wall face -z, away from the camera at z = 6.
  PointCloud wall = test::grid_plane(-3, 3, -3, 3, -2, 120, 120);
  PointCloud sphere = test::random_sphere({0, 0, 0}, 1, 20000, 3);
  PointCloud scene = test::concat(wall, sphere);
  NormalEstimate e = estimate_normals(scene.positions);
  ASSERT_EQ(e.piece.size(), scene.size());
  std::size_t wall_facing_before = 0;
  for (std::size_t i = 0; i < wall.size(); ++i) wall_facing_before += e.normals[i].z > 0;
  ASSERT_LT(wall_facing_before, wall.size() / 10) << "the scene no longer shows the problem";

  const Camera cams[] = {front_camera()};
  const std::size_t flipped = orient_pieces_toward_views(scene.positions, e.normals, e.piece, cams);
  EXPECT_GE(flipped, wall.size() * 9 / 10);
  std::size_t wall_facing = 0, sphere_outward = 0;
  for (std::size_t i = 0; i < wall.size(); ++i) wall_facing += e.normals[i].z > 0;
  for (std::size_t i = wall.size(); i < scene.size(); ++i) sphere_outward += dot(e.normals[i], scene.positions[i]) > 0;
  EXPECT_GT(wall_facing, wall.size() * 99 / 100);
  EXPECT_GT(sphere_outward, sphere.size() * 99 / 100);

  // With the corrected normals, back-point removal keeps the visible wall.
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  VisibilityScratch scratch;
  std::vector<std::uint8_t> mask(scene.size());
  compute_visible_mask(cams[0], PointsView{scene.positions, e.normals, {}}, s, mask, scratch);
  std::size_t wall_seen = 0;
  for (std::size_t i = 0; i < wall.size(); ++i) wall_seen += mask[i];
  EXPECT_GT(wall_seen, wall.size() / 2);
}

TEST(OrientByViews, NoCamerasChangeNothingAndBadSpansAreRefused) {
  PointCloud s = test::random_sphere({0, 0, 0}, 1, 1000, 5);
  NormalEstimate e = estimate_normals(s.positions);
  const std::vector<Vec3f> before = e.normals;
  EXPECT_EQ(orient_pieces_toward_views(s.positions, e.normals, e.piece, {}), 0u);
  EXPECT_EQ(e.normals, before);
  std::vector<std::uint32_t> short_piece(10, 0);
  const Camera cams[] = {front_camera()};
  EXPECT_THROW(orient_pieces_toward_views(s.positions, e.normals, short_piece, cams), Error);
}

}  // namespace
}  // namespace pointvis
