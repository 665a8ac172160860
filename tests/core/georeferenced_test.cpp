// Georeferenced clouds (issue 10, item 5): positions relative to PointCloud::origin, cameras in world
// coordinates. Every function taking a Camera and a PointsView meets the two in the local frame
// (in_local_frame), so a camera at UTM coordinates over a cloud read from a LAS file sees exactly
// what the same camera sees over the same points stored without an origin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "pointvis/colorize.h"
#include "pointvis/io.h"
#include "pointvis/pipeline.h"
#include "pointvis/render.h"
#include "pointvis/visibility.h"
#include "test_support.h"

namespace pointvis {
namespace {

// UTM-sized: easting 500000, northing 4000000; a float holds these to 0.25-0.5 m only.
constexpr Vec3d kOrigin{500000, 4000000, 0};

// A 10 m x 10 m patch of ground at 100 m, 0.25 m apart, as a LAS reader returns it.
PointCloud utm_ground() {
  PointCloud cloud = test::grid_plane(0, 10, 0, 10, 100, 41, 41, /*normal_up=*/true);
  cloud.origin = kOrigin;
  return cloud;
}

// The world camera above the patch's centre and the same camera written for the local frame.
Camera world_camera() { return test::look_at({500005, 4000005, 130}, {500005, 4000005, 100}, 128, 128, 60); }
Camera local_camera() { return test::look_at({5, 5, 130}, {5, 5, 100}, 128, 128, 60); }

std::size_t count(const std::vector<std::uint8_t>& mask) {
  return static_cast<std::size_t>(std::count(mask.begin(), mask.end(), std::uint8_t{1}));
}

TEST(Georeferenced, InLocalFrameMovesTheCameraAndClearsTheOrigin) {
  const PointCloud cloud = utm_ground();
  const LocalFrame local = in_local_frame(world_camera(), view(cloud));
  EXPECT_EQ(local.points.origin.x, 0);
  EXPECT_EQ(local.points.positions.data(), cloud.positions.data());
  const Vec3d eye = eye_position(local.camera);
  EXPECT_NEAR(eye.x, 5, 1e-9);
  EXPECT_NEAR(eye.y, 5, 1e-9);
  EXPECT_NEAR(eye.z, 130, 1e-9);
  // Without an origin nothing changes.
  const PointCloud plain = test::grid_plane(0, 1, 0, 1, 0, 3, 3);
  EXPECT_EQ(in_local_frame(local_camera(), view(plain)).camera.world_to_camera, local_camera().world_to_camera);
}

TEST(Georeferenced, BatchSeesWhatTheLocalCameraSees) {
  const PointCloud cloud = utm_ground();
  PointCloud local_cloud = cloud;
  local_cloud.origin = {};
  for (const bool full : {false, true}) {
    VisibleMasksSettings s;
    s.visibility = test::pixel_mode();
    s.full_results = full;
    std::vector<std::uint8_t> world_mask, local_mask;
    const Camera world = world_camera(), local = local_camera();
    compute_visible_masks(view(cloud), {&world, 1}, s, [&](const VisibleView& v) {
      world_mask.assign(v.visible.begin(), v.visible.end());
      EXPECT_EQ(v.camera.world_to_camera, world.world_to_camera) << "the callback gets the camera as given";
      EXPECT_EQ(v.points.origin.x, kOrigin.x) << "and the points with their origin";
    }).rethrow_if_failed();
    compute_visible_masks(view(local_cloud), {&local, 1}, s, [&](const VisibleView& v) {
      local_mask.assign(v.visible.begin(), v.visible.end());
    }).rethrow_if_failed();
    ASSERT_EQ(world_mask.size(), cloud.size());
    // Seen from straight above the patch is in view and faces the camera (the window filter hides
    // part of its border).
    EXPECT_GT(count(world_mask), cloud.size() * 8 / 10) << "full_results " << full;
    EXPECT_EQ(world_mask, local_mask);
  }
}

TEST(Georeferenced, ACameraThatSeesNoPointIsWarnedAbout) {
  // The symptom: a world camera over positions taken for world coordinates saw 0 points
  // and nothing said why.
  PointCloud cloud = utm_ground();
  cloud.origin = {};
  const Camera cameras[] = {world_camera(), local_camera()};
  VisibleMasksSettings pixel;
  pixel.visibility = test::pixel_mode();
  const VisibleMasksResult r = compute_visible_masks(view(cloud), cameras, pixel, {});
  EXPECT_EQ(r.stats[0].visible, 0u);
  EXPECT_GT(r.stats[1].visible, cloud.size() * 8 / 10);
  bool warned = false;
  for (const std::string& w : r.warnings)
    if (w.find("1 of 2 cameras (0)") != std::string::npos && w.find("coordinates") != std::string::npos) warned = true;
  EXPECT_TRUE(warned) << testing::PrintToString(r.warnings);
}

TEST(Georeferenced, SingleViewCallsApplyTheOriginToo) {
  const PointCloud cloud = utm_ground();
  const VisibilityResult r = compute_visibility(world_camera(), view(cloud), test::pixel_mode());
  EXPECT_GT(r.stats.visible, cloud.size() * 8 / 10);
  std::vector<std::uint8_t> mask(cloud.size());
  VisibilityScratch scratch;
  EXPECT_EQ(compute_visible_mask(world_camera(), view(cloud), test::pixel_mode(), mask, scratch).visible, r.stats.visible);
  EXPECT_EQ(mask, r.visible);
  // The picture shows the patch: the centre pixel is not the background.
  RenderSettings render;
  render.background = {255, 255, 255};
  const Image image = render_visibility(world_camera(), view(cloud), r, GapMode::fill, render);
  const Rgb8 centre = image.at(64, 64);
  EXPECT_FALSE(centre.r == 255 && centre.g == 255 && centre.b == 255);
}

TEST(Georeferenced, ColorizeTakesThePhotoOfAWorldCamera) {
  const PointCloud cloud = utm_ground();
  const Camera camera = world_camera();
  Image photo;
  photo.width = camera.width;
  photo.height = camera.height;
  photo.rgb.assign(static_cast<std::size_t>(photo.width) * photo.height * 3, 0);
  for (std::size_t i = 0; i < photo.rgb.size(); i += 3) photo.rgb[i] = 200;  // red
  const ColorizeResult r = colorize(view(cloud), {&camera, 1}, {&photo, 1});
  EXPECT_GT(r.coloured_count, cloud.size() * 9 / 10);
  EXPECT_EQ(r.colors[cloud.size() / 2].r, 200);
}

TEST(Georeferenced, WriteAndReadBackKeepWorldCoordinates) {
  const test::TempDir dir;
  const PointCloud cloud = utm_ground();
  for (const char* name : {"utm.las", "utm.ply", "utm.pcd", "utm.xyz"}) {
    const std::string path = dir.file(name);
    write_point_cloud(path, cloud);
    const PointCloud back = read_point_cloud(path);
    ASSERT_EQ(back.size(), cloud.size()) << name;
    for (std::size_t i = 0; i < cloud.size(); i += 97) {
      const Vec3d want = cloud.origin + to_double(cloud.positions[i]);
      const Vec3d got = back.origin + to_double(back.positions[i]);
      EXPECT_NEAR(got.x, want.x, 1e-3) << name << " point " << i;
      EXPECT_NEAR(got.y, want.y, 1e-3) << name << " point " << i;
      EXPECT_NEAR(got.z, want.z, 1e-3) << name << " point " << i;
    }
    // And a world camera still sees the cloud read back.
    std::vector<std::uint8_t> mask(back.size());
    VisibilityScratch scratch;
    EXPECT_GT(compute_visible_mask(world_camera(), view(back), test::pixel_mode(), mask, scratch).visible,
              back.size() * 8 / 10)
        << name;
  }
}

}  // namespace
}  // namespace pointvis
