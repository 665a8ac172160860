// Unusable points (PointCloud: NaN or infinite coordinates keep their slot) and points without a
// normal (zero or NaN normals), through the library's visibility stages: never visible, counted,
// and never undefined behaviour (UBSan found a NaN-to-integer conversion in point_spacing.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/point_cloud.h"
#include "pointvis/visibility.h"
#include "test_support.h"

namespace pointvis {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

Camera front_camera() { return test::look_at({0, 0, 5}, {0, 0, 0}, 64, 64); }

// A plane facing the camera, with every 7th point made unusable and every 5th without a normal.
PointCloud plane_with_holes(std::size_t& unusable, std::size_t& without_normal) {
  PointCloud cloud = test::grid_plane(-1, 1, -1, 1, 0, 40, 40, true);
  unusable = without_normal = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (i % 7 == 3) {
      cloud.positions[i] = i % 2 ? Vec3f{kNaN, 0, 0} : Vec3f{0, kInf, 0};
      ++unusable;
    }
    if (i % 5 == 1) {
      cloud.normals[i] = i % 2 ? Vec3f{0, 0, 0} : Vec3f{kNaN, kNaN, kNaN};
      ++without_normal;
    }
  }
  return cloud;
}

TEST(UnusablePoints, ValidatePointCloudAcceptsThem) {
  std::size_t unusable = 0, without_normal = 0;
  const PointCloud cloud = plane_with_holes(unusable, without_normal);
  EXPECT_NO_THROW(validate_point_cloud(view(cloud), "plane"));
  PointCloud short_normals = cloud;
  short_normals.normals.pop_back();
  EXPECT_THROW(validate_point_cloud(view(short_normals), "plane"), Error);
  // The box is that of the usable points.
  const Bounds b = bounding_box(cloud.positions);
  EXPECT_EQ(b.min.x, -1);
  EXPECT_EQ(b.max.y, 1);
}

// Issue 10 item 6: a point that cannot be used keeps its slot, is never visible, and is counted.
TEST(UnusablePoints, NeverVisibleAndCountedByBothPaths) {
  std::size_t unusable = 0, without_normal = 0;
  const PointCloud cloud = plane_with_holes(unusable, without_normal);
  const Camera camera = front_camera();
  for (VisibilityMode mode : {VisibilityMode::pixel, VisibilityMode::surface}) {
    VisibilitySettings s;
    s.mode = mode;
    const VisibilityResult r = compute_visibility(camera, view(cloud), s);
    ASSERT_EQ(r.visible.size(), cloud.size());
    EXPECT_EQ(r.stats.invalid_points, unusable);
    EXPECT_EQ(r.stats.points_without_normal, without_normal);
    EXPECT_EQ(r.stats.outside_view, 0u);  // the usable points are all in view
    std::size_t visible_usable = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (!is_usable_position(cloud.positions[i])) EXPECT_EQ(r.visible[i], 0) << i;
      else visible_usable += r.visible[i];
    }
    EXPECT_GT(visible_usable, cloud.size() / 2);  // the plane is seen, holes and all
    // A point without a normal skips the back-point test: with every normal flipped away from
    // the camera, only they survive stage 1.
    PointCloud flipped = cloud;
    for (Vec3f& n : flipped.normals)
      if (is_usable_normal(n)) n = Vec3f{0, 0, -1};
    VisibilitySettings back_only = s;
    back_only.stages.depth = back_only.stages.window = false;
    back_only.mode = VisibilityMode::pixel;
    const VisibilityResult b = compute_visibility(camera, view(flipped), back_only);
    for (std::size_t i = 0; i < cloud.size(); ++i)
      EXPECT_EQ(b.visible[i] != 0, is_usable_position(cloud.positions[i]) && !is_usable_normal(cloud.normals[i])) << i;

    // The fast path gives the same mask and counts.
    std::vector<std::uint8_t> mask(cloud.size());
    VisibilityScratch scratch;
    s.threads = 1;
    const VisibilityStats fast = compute_visible_mask(camera, view(cloud), s, mask, scratch);
    EXPECT_EQ(mask, r.visible);
    EXPECT_EQ(fast.invalid_points, unusable);
    EXPECT_EQ(fast.points_without_normal, without_normal);
    EXPECT_EQ(fast.outside_view, 0u);
    EXPECT_EQ(fast.visible, r.stats.visible);
  }
}

TEST(UnusablePoints, SpacingAndSpatialOrderIgnoreThem) {
  std::size_t unusable = 0, without_normal = 0;
  const PointCloud cloud = plane_with_holes(unusable, without_normal);
  PointCloud clean = test::grid_plane(-1, 1, -1, 1, 0, 40, 40, true);
  // The grid's spacing is 2 / 39; the holes leave it the nearest-neighbour distance of most points.
  const double spacing = estimate_point_spacing(cloud.positions, 4096);
  EXPECT_NEAR(spacing, estimate_point_spacing(clean.positions, 4096), 1e-6);
  EXPECT_NEAR(spacing, 2.0 / 39.0, 1e-5);
  std::vector<Vec3f> all_nan(10, Vec3f{kNaN, kNaN, kNaN});
  EXPECT_EQ(estimate_point_spacing(all_nan), 0);
  const std::vector<std::uint32_t> order = spatial_order(cloud.positions);
  ASSERT_EQ(order.size(), cloud.size());
  for (std::size_t j = 0; j < order.size(); ++j)
    EXPECT_EQ(is_usable_position(cloud.positions[order[j]]), j < cloud.size() - unusable) << j;  // unusable last
  PointCloud with_origin = cloud;
  with_origin.origin = {500000, 4000000, 0};
  EXPECT_EQ(reorder_points(with_origin, order).origin, with_origin.origin);
}

TEST(UnusablePoints, ColorsFromNumbersInEitherRange) {
  const std::vector<double> unit = {0, 0.5, 1, 0.2, 0.4, 0.6};
  EXPECT_EQ(colors_from_numbers(unit, ColorRange::automatic, "c"), (std::vector<Rgb8>{{0, 128, 255}, {51, 102, 153}}));
  const std::vector<double> bytes = {0, 0.5, 255, 1, 2, 3};
  EXPECT_EQ(colors_from_numbers(bytes, ColorRange::automatic, "c"), (std::vector<Rgb8>{{0, 1, 255}, {1, 2, 3}}));
  EXPECT_EQ(colors_from_numbers(unit, ColorRange::byte, "c")[1], (Rgb8{0, 0, 1}));
  const std::vector<double> bad = {0, 0, 0, 300, 0, 0};
  try {
    colors_from_numbers(bad, ColorRange::automatic, "cloud.ply");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.where().element, 1);
    EXPECT_NE(std::string(e.what()).find("cloud.ply: point 1: colour r is 300; expected a number in [0, 255]"),
              std::string::npos)
        << e.what();
  }
  const std::vector<double> nan = {0, std::nan(""), 0};
  EXPECT_THROW(colors_from_numbers(nan, ColorRange::automatic, "c"), Error);
  EXPECT_THROW(colors_from_numbers(bytes, ColorRange::unit, "c"), Error);
}

TEST(UnusablePoints, ChooseOriginShiftsOnlyLargeCompactCoordinates) {
  const std::vector<Vec3d> utm = {{500001.47, 4000008.97, 100.76}, {500010.5, 4000000.25, 90}, {NAN, NAN, NAN}};
  EXPECT_EQ(choose_origin(utm), (Vec3d{500001, 4000000, 0}));
  const std::vector<Vec3d> local = {{-3, 2, 1}, {9000, -9999, 0}};
  EXPECT_EQ(choose_origin(local), (Vec3d{0, 0, 0}));
  const std::vector<Vec3d> spread = {{-3e5, 0, 0}, {3e5, 0, 0}};  // an origin would not shorten them
  EXPECT_EQ(choose_origin(spread), (Vec3d{0, 0, 0}));
  const std::vector<Vec3f> positions = positions_relative_to(utm, choose_origin(utm), "utm");
  EXPECT_NEAR(positions[0].x, 0.47f, 1e-6f);
  EXPECT_TRUE(std::isnan(positions[2].x));
  const std::vector<Vec3d> huge = {{1e39, 0, 0}};
  EXPECT_THROW(positions_relative_to(huge, {}, "huge"), Error);
}

}  // namespace
}  // namespace pointvis
