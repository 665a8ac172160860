// render_mask_preview on a plane whose left half a mask calls visible and whose right half it
// calls hidden: the halves show the two colours, the legend counts them, bad masks are refused.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "pointvis/color_map.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

constexpr std::array<double, 16> kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct HalfMasked {
  PointCloud cloud;
  std::vector<std::uint8_t> mask;
};

// A grid over [-1, 1]^2 at depth 4, 0.01 apart; the points with x < 0 set in the mask.
HalfMasked half_masked_plane() {
  HalfMasked h;
  for (int j = 0; j <= 200; ++j)
    for (int i = 0; i <= 200; ++i) {
      const float x = -1 + 0.01f * static_cast<float>(i), y = -1 + 0.01f * static_cast<float>(j);
      h.cloud.positions.push_back({x, y, 4});
      h.mask.push_back(x < -0.005f ? 1 : 0);
    }
  return h;
}

Camera camera_200() { return make_pinhole_camera(200, 200, 200, 200, 100, 100, kIdentity); }

TEST(MaskPreview, VisibleHalfInColourHiddenHalfGrey) {
  const HalfMasked h = half_masked_plane();
  RenderSettings s;
  s.shading = false;
  s.splat_size = 0;  // from the spacing
  const Image image = render_mask_preview(camera_200(), view(h.cloud), h.mask, s);
  // The plane spans u, v in [50, 150]; the legend covers the bottom rows, well below 150.
  ASSERT_LT(legend_height(200), 50);
  EXPECT_EQ(image.at(75, 100), kVisibleColor);
  EXPECT_EQ(image.at(125, 100), kHiddenColor);
  EXPECT_EQ(image.at(20, 20), (Rgb8{255, 255, 255}));
}

TEST(MaskPreview, VisiblePointsKeepTheirOwnColours) {
  HalfMasked h = half_masked_plane();
  h.cloud.colors.assign(h.cloud.size(), Rgb8{10, 200, 10});
  RenderSettings s;
  s.shading = false;
  s.splat_size = 3;
  const Image image = render_mask_preview(camera_200(), view(h.cloud), h.mask, s);
  EXPECT_EQ(image.at(75, 100), (Rgb8{10, 200, 10}));
  EXPECT_EQ(image.at(125, 100), kHiddenColor);
}

TEST(MaskPreview, RefusesAMaskOfAnotherLength) {
  const HalfMasked h = half_masked_plane();
  const std::vector<std::uint8_t> short_mask(3, 1);
  EXPECT_THROW(render_mask_preview(camera_200(), view(h.cloud), short_mask), Error);
}

}  // namespace
}  // namespace pointvis
