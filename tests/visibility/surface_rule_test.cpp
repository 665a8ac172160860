#include "visibility/surface_rule.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace pointvis
