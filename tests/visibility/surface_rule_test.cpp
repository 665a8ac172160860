#include "visibility/surface_rule.h"

#include "visibility/mask_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

namespace pointvis {
namespace {

// The derived tolerance of a point without a normal (SurfaceTolerance::base) where its thickness
// floor rules: a spacing and pixel footprint small against the thickness.
struct ThickCloud {
  std::vector<float> thickness{0.125f, 0.5f};  // a typical point, and a spike (geometry, not noise)
  SurfaceTolerance rule;
  ThickCloud() {
    rule.spacing = 0.001;
    rule.f = 1000;  // a pixel footprint of depth / 1000
    rule.thickness = thickness;
    rule.thickness_median = 0.125;
    rule.typical_band = 8;
  }
};

TEST(SurfaceTolerance, ATypicalPointsBandIsEightThicknessesAndASpikesTheTypicalOnes) {
  const ThickCloud cloud;
  // At depth 0.5 a footprint is half a spacing: no crowding.
  EXPECT_DOUBLE_EQ(cloud.rule.base(0.5f, 0), 8 * 0.125);
  // The spike: the larger of 4 x its own thickness (2.0) and 8 x the median (1.0).
  EXPECT_DOUBLE_EQ(cloud.rule.base(0.5f, 1), 4 * 0.5);
  // Without the band, the 4 x thickness floor alone.
  ThickCloud flat;
  flat.rule.typical_band = 0;
  EXPECT_DOUBLE_EQ(flat.rule.base(0.5f, 0), 4 * 0.125);
}

TEST(SurfaceTolerance, TheBandGrowsWherePointsCrowdThePixelsUpToTwice) {
  const ThickCloud cloud;
  const double typical = 8 * 0.125;
  // Depth 1.5: a footprint of 1.5 spacings, so 1.5 x the band.
  EXPECT_NEAR(cloud.rule.base(1.5f, 0), 1.5 * typical, 1e-9);
  // Depth 4: 4 spacings per footprint, held to kTypicalBandCrowding = 2.
  EXPECT_NEAR(cloud.rule.base(4.0f, 0), kTypicalBandCrowding * typical, 1e-9);
  // A point's own spacing counts where it is given: 0.004 at depth 4 is a footprint of one
  // spacing, no crowding.
  ThickCloud sparse;
  const std::vector<float> spacings{0.004f, 0.004f};
  sparse.rule.spacings = spacings;
  EXPECT_NEAR(sparse.rule.base(4.0f, 0), typical, 1e-9);
}

TEST(SurfaceTolerance, AFixedToleranceOrNoThicknessLeavesNoFloor) {
  ThickCloud fixed;
  fixed.rule.fixed = 0.25;
  EXPECT_DOUBLE_EQ(fixed.rule.base(4.0f, 0), 0.25);
  ThickCloud none;
  none.rule.thickness = {};
  // max(5 spacings, 3.75 footprints at depth 4).
  EXPECT_NEAR(none.rule.base(4.0f, 0), kSurfaceTolerancePixels * 4.0 / 1000, 1e-12);
}

// Where the spacing term rules: a thickness far below the spacing.
TEST(SurfaceTolerance, TheSpacingTermIsThreeSpacingsWhereTheThicknessIsKnownElseFive) {
  ThickCloud cloud;
  cloud.rule.spacing = 0.01;
  cloud.thickness = {1e-6f, 1e-6f};
  cloud.rule.thickness = cloud.thickness;
  cloud.rule.thickness_median = 1e-6;
  // At depth 1 a footprint is 0.001: 3.75 of them are far below 3 spacings.
  EXPECT_NEAR(cloud.rule.base(1.0f, 0), kSurfaceToleranceSpacingsWithThickness * 0.01, 1e-12);
  EXPECT_DOUBLE_EQ(kSurfaceToleranceSpacingsWithThickness, 3.0);
  SurfaceTolerance given = cloud.rule;
  given.thickness = {};
  EXPECT_NEAR(given.base(1.0f, 0), 5 * 0.01, 1e-12);
}

// A point 1 away along z from an eye at the origin, its normal 87 degrees from the ray (|cos| =
// 0.052): the widening's limit is 1 / 0.25 with given normals, 1 / 0.15 where the thickness is
// known, and no more than the front's own surface allows (front_cos).
TEST(SurfaceTolerance, TheWideningIsHeldToItsLimitAndToTheFrontsOwnAngle) {
  SurfaceTolerance rule;
  rule.spacing = 0.01;
  rule.f = 1000;
  rule.towards.eye = {0, 0, 0};
  const Vec3f position{0, 0, 1};
  const double a = 87 * std::numbers::pi / 180;
  const Vec3f normal{static_cast<float>(std::sin(a)), 0, static_cast<float>(-std::cos(a))};
  const double given_base = 5 * 0.01;
  EXPECT_NEAR(rule(1.0f, 0, position, &normal), given_base / kSurfaceMinCos, 1e-9);
  // A front seen face-on holds it to none; one at 60 degrees to 1 / cos 60 = 2.
  EXPECT_NEAR(rule(1.0f, 0, position, &normal, 1.0), given_base, 1e-9);
  EXPECT_NEAR(rule(1.0f, 0, position, &normal, 0.5), 2 * given_base, 1e-9);
  // A front more grazing than the point changes nothing.
  EXPECT_NEAR(rule(1.0f, 0, position, &normal, 0.01), given_base / kSurfaceMinCos, 1e-9);
  // With a thickness (far below the spacing): 3 spacings, widened up to 1 / 0.15.
  const std::vector<float> thickness{1e-6f};
  rule.thickness = thickness;
  rule.thickness_median = 1e-6;
  EXPECT_DOUBLE_EQ(rule.min_cos(), kSurfaceMinCosWithThickness);
  EXPECT_NEAR(rule(1.0f, 0, position, &normal), 3 * 0.01 / kSurfaceMinCosWithThickness, 1e-9);
  // A fixed tolerance keeps the old limit.
  rule.fixed = 0.1;
  EXPECT_DOUBLE_EQ(rule.min_cos(), kSurfaceMinCos);
}

// front_surface_cos on 5 x 5 front images at depth 1 with a footprint of 0.001 (f = 1000).
TEST(FrontSurfaceCos, ReadsTheFrontsSteepestSlopeAndNoneAtAStepOrASpike) {
  SurfaceTolerance rule;
  rule.f = 1000;
  constexpr int kSide = 5;
  constexpr std::uint32_t kCentre = 12;
  std::vector<float> front(kSide * kSide);
  const auto fill = [&](auto depth_at) {
    for (int y = 0; y < kSide; ++y)
      for (int x = 0; x < kSide; ++x) front[static_cast<std::size_t>(y * kSide + x)] = depth_at(x, y);
  };
  const auto cos_at_centre = [&] { return front_surface_cos(rule, front.data(), kSide, kSide, kCentre, front[kCentre]); };
  // Flat: seen face-on.
  fill([](int, int) { return 1.0f; });
  EXPECT_DOUBLE_EQ(cos_at_centre(), 1.0);
  // A plane whose depth grows by 2 footprints a pixel along x: tan 2.
  fill([](int x, int) { return 1.0f + 0.002f * static_cast<float>(x - 2); });
  EXPECT_NEAR(cos_at_centre(), 1 / std::sqrt(5.0), 1e-4);
  // Curved along x, 1 then 3 footprints: the steeper side counts (tan 3), where the step of
  // on_stepped_front takes the smaller.
  fill([](int x, int) { return x <= 2 ? 1.0f + 0.001f * static_cast<float>(x - 2) : 1.0f + 0.003f * static_cast<float>(x - 2); });
  EXPECT_NEAR(cos_at_centre(), 1 / std::sqrt(10.0), 1e-4);
  EXPECT_NEAR(front_depth_step(front.data(), kSide, kSide, kCentre), 0.001, 1e-6);
  // A silhouette (nothing on one side) and a spike (both sides nearer): no slope.
  fill([](int x, int) { return x > 2 ? std::numeric_limits<float>::infinity() : 1.0f + 0.002f * static_cast<float>(x); });
  EXPECT_DOUBLE_EQ(cos_at_centre(), 1.0);
  fill([](int x, int y) { return x == 2 && y == 2 ? 1.01f : 1.0f; });
  EXPECT_DOUBLE_EQ(cos_at_centre(), 1.0);
}

}  // namespace
}  // namespace pointvis
