// close_holes (render.h): background enclosed by one surface takes its colour and depth; an
// outline, a notch that opens outward and a gap between two surfaces stay; and the default render
// of a randomly sampled sphere (gaps between splats, as a scan has) shows no background inside it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pointvis/color_map.h"
#include "pointvis/render.h"
#include "test_support.h"

namespace pointvis {
namespace {

constexpr float kEmpty = std::numeric_limits<float>::infinity();

Framebuffer blank(int w, int h) {
  Framebuffer f;
  f.color.width = w, f.color.height = h;
  f.color.rgb.assign(static_cast<std::size_t>(w) * h * 3, 255);
  f.depth.assign(static_cast<std::size_t>(w) * h, kEmpty);
  return f;
}

void paint(Framebuffer& f, int x, int y, float depth, std::uint8_t grey) {
  const std::size_t i = static_cast<std::size_t>(y) * f.color.width + x;
  f.depth[i] = depth;
  for (int c = 0; c < 3; ++c) f.color.rgb[i * 3 + c] = grey;
}

float depth_at(const Framebuffer& f, int x, int y) { return f.depth[static_cast<std::size_t>(y) * f.color.width + x]; }

TEST(CloseHoles, FillsEnclosedBackgroundAndLeavesOutlinesNotchesAndGapsBetweenSurfaces) {
  // A 20 x 20 square of one surface (depth 5) with a 3 x 3 hole in it, a notch cut in from its
  // right edge, and beside it a second square at depth 9 with a 2-pixel gap to the first.
  Framebuffer f = blank(60, 30);
  for (int y = 5; y < 25; ++y)
    for (int x = 5; x < 25; ++x) paint(f, x, y, 5.0f, 100);
  for (int y = 10; y < 13; ++y)
    for (int x = 10; x < 13; ++x) f.depth[static_cast<std::size_t>(y) * 60 + x] = kEmpty;  // the hole
  for (int y = 18; y < 20; ++y)
    for (int x = 21; x < 25; ++x) f.depth[static_cast<std::size_t>(y) * 60 + x] = kEmpty;  // the notch
  for (int y = 5; y < 25; ++y)
    for (int x = 27; x < 47; ++x) paint(f, x, y, 9.0f, 200);
  close_holes(f, 4);
  for (int y = 10; y < 13; ++y)
    for (int x = 10; x < 13; ++x) EXPECT_EQ(depth_at(f, x, y), 5.0f) << x << "," << y;
  EXPECT_EQ(f.color.rgb[(11 * 60 + 11) * 3], 100);
  EXPECT_EQ(depth_at(f, 24, 18), kEmpty) << "the notch opens outward: nothing beyond it";
  EXPECT_EQ(depth_at(f, 4, 15), kEmpty) << "outside the outline";
  EXPECT_EQ(depth_at(f, 25, 15), kEmpty) << "the gap between the surfaces at depths 5 and 9";
  EXPECT_EQ(depth_at(f, 26, 15), kEmpty);
  // Radius 0 does nothing; a bad radius or framebuffer is refused.
  Framebuffer g = blank(8, 8);
  close_holes(g, 0);
  test::expect_error(ErrorKind::bad_argument, [&] { close_holes(g, kMaxHoleRadius + 1); });
  g.depth.pop_back();
  test::expect_error(ErrorKind::bad_argument, [&] { close_holes(g, 2); });
}

// The default render (render_closed_views with automatic splats) of a sphere sampled at random:
// no background pixel well inside its outline.
TEST(CloseHoles, TheDefaultRenderOfARandomlySampledSphereIsClosed) {
  for (const int points : {20000, 3000}) {
    SCOPED_TRACE(std::to_string(points) + " points");
    const PointCloud sphere = test::random_sphere({0, 0, 0}, 1, static_cast<std::size_t>(points), 5);
    const Camera camera = test::look_at({0, 0, 5}, {0, 0, 0}, 400, 400, 40);
    VisibleMasksSettings settings;
    settings.visibility.mode = VisibilityMode::pixel;
    settings.visibility.gaps = GapMode::fill;  // `pointvis render`'s default
    Image image;
    std::vector<ScreenScale> scales;
    RenderSettings render;
    render.splat_size = 0;  // chosen from the spacing on screen, as `pointvis render` does
    render_closed_views(view(sphere), {&camera, 1}, settings, render,
                        [&](std::size_t, const Image& drawn, const VisibilityStats&) { image = drawn; }, &scales);
    ASSERT_EQ(image.width, 400);
    const double radius_px = camera.fy / std::sqrt(25.0 - 1.0);
    std::size_t inside = 0, background = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const double du = x + 0.5 - camera.cx, dv = y + 0.5 - camera.cy;
        if (du * du + dv * dv > 0.8 * 0.8 * radius_px * radius_px) continue;
        ++inside;
        const std::size_t i = (static_cast<std::size_t>(y) * image.width + x) * 3;
        background += image.rgb[i] == 255 && image.rgb[i + 1] == 255 && image.rgb[i + 2] == 255;
      }
    ASSERT_GT(inside, 10000u);
    EXPECT_EQ(background, 0u) << "of " << inside << " pixels inside the outline; splat " << scales[0].splat_size;
  }
}

}  // namespace
}  // namespace pointvis
