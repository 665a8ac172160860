// screen_scale_for against the spacing on screen worked out by hand for a plane facing the camera,
// scaled_down_camera against the projection rule, and the property the scale exists for: a
// sampled plane drawn with the chosen splat (render_views, splat_size 0) shows no background
// inside its projected outline, dense or sparse, facing the camera or receding.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "pointvis/color_map.h"
#include "pointvis/error.h"
#include "pointvis/pipeline.h"

namespace pointvis {
namespace {

constexpr std::array<double, 16> kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
constexpr Rgb8 kBackground{255, 255, 255};

// Looks along +z from the origin: u = 200 x / z + 100, v = 200 y / z + 100.
Camera camera_200() { return make_pinhole_camera(200, 200, 200, 200, 100, 100, kIdentity); }

// A jittered grid over [-1, 1]^2 at depth z(x, y) = z0 + slope * y: cells x cells cells, one point
// placed at random in each (the way scanners and mesh vertices spread: no two far closer than a
// cell, no gap wider than two). Normals face the camera.
PointCloud jittered_plane(int cells, double z0, double slope, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  PointCloud cloud;
  const double c = 2.0 / cells;
  const Vec3d n = normalize(Vec3d{0, slope, -1});
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const double x = -1 + (i + unit(rng)) * c, y = -1 + (j + unit(rng)) * c;
      cloud.positions.push_back(to_float(Vec3d{x, y, z0 + slope * y}));
      cloud.normals.push_back(to_float(n));
    }
  return cloud;
}

TEST(ScreenScale, PlaneFacingTheCameraGetsSpacingTimesFocalOverDepth) {
  // A regular grid of spacing 0.06 at depth 4: 0.06 * 200 / 4 = 3 pixels.
  PointCloud cloud;
  for (int j = 0; j < 34; ++j)
    for (int i = 0; i < 34; ++i) cloud.positions.push_back(Vec3f{-1 + 0.06f * static_cast<float>(i), -1 + 0.06f * static_cast<float>(j), 4});
  const ScreenScale s = screen_scale_for(camera_200(), cloud.positions);
  EXPECT_NEAR(s.spacing_px, 3, 1e-3);
  EXPECT_EQ(s.pixel_scale, 3);
  EXPECT_EQ(s.splat_size, 10);  // ceil(3.2 x 3)
  // The spacing given is used as it is.
  EXPECT_NEAR(screen_scale_for(camera_200(), cloud.positions, 0.01).spacing_px, 0.5, 1e-9);
  EXPECT_EQ(screen_scale_for(camera_200(), cloud.positions, 0.01).splat_size, 2);  // ceil(3.2 x 0.5)
  EXPECT_EQ(screen_scale_for(camera_200(), cloud.positions, 0.01).pixel_scale, 1);
}

TEST(ScreenScale, NothingInFrontOfTheCameraGivesOnePixel) {
  const std::vector<Vec3f> behind{{0, 0, -1}, {0.1f, 0, -1}};
  const ScreenScale s = screen_scale_for(camera_200(), behind);
  EXPECT_EQ(s.splat_size, 1);
  EXPECT_EQ(s.pixel_scale, 1);
  EXPECT_EQ(screen_scale_for(camera_200(), {}).splat_size, 1);
}

TEST(ScaledDownCamera, PixelsCoverBlocksOfTheOriginal) {
  const Camera full = camera_200();
  const Camera quarter = scaled_down_camera(full, 4);
  EXPECT_EQ(quarter.width, 50);
  EXPECT_EQ(quarter.height, 50);
  // A point at full-image (u, v) = (130, 70) lands at (32.5, 17.5) in the scaled-down image.
  const Vec3d p{(130 - 100) * 4.0 / 200, (70 - 100) * 4.0 / 200, 4};
  const Vec3d c = to_camera(quarter, p);
  EXPECT_NEAR(quarter.fx * c.x / c.z + quarter.cx, 32.5, 1e-9);
  EXPECT_NEAR(quarter.fy * c.y / c.z + quarter.cy, 17.5, 1e-9);
  EXPECT_THROW(scaled_down_camera(full, 0), Error);
  EXPECT_EQ(scaled_down_camera(full, 1).width, 200);
}

// Background pixels whose centres project inside the plane's outline, `margin` pixels in from it.
int holes_inside(const Image& image, const Camera& camera, double z0, double slope, double margin) {
  int holes = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      // The viewing ray through the pixel centre meets z = z0 + slope * y_world.
      const double a = (x + 0.5 - camera.cx) / camera.fx, b = (y + 0.5 - camera.cy) / camera.fy;
      const double z = z0 / (1 - slope * b);
      const double wx = a * z, wy = b * z;
      // Inside by `margin` pixels: the outline is |x|, |y| <= 1; a pixel spans about z / f there.
      const double in = margin * z / camera.fx;
      if (std::fabs(wx) > 1 - in || std::fabs(wy) > 1 - in) continue;
      holes += image.at(x, y) == kBackground;
    }
  return holes;
}

Image draw_with_default_splat(const PointCloud& cloud, const Camera& camera, ScreenScale* used) {
  VisibleMasksSettings settings;
  settings.visibility.mode = VisibilityMode::pixel;
  settings.visibility.threads = 1;
  RenderSettings render;
  render.background = kBackground;
  render.splat_size = 0;
  Image out;
  std::vector<ScreenScale> scales;
  const VisibleMasksResult r = render_closed_views(
      view(cloud), {&camera, 1}, settings, render, [&](std::size_t, const Image& image, const VisibilityStats&) { out = image; },
      &scales);
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(scales.size(), 1u);
  if (!scales.empty()) *used = scales[0];
  return out;
}

struct PlaneCase {
  int cells;
  double z0, slope;
};

TEST(ScreenScale, DefaultSplatClosesASampledPlane) {
  // Dense (a cell is half a pixel), about one pixel, sparse (about 4 and 8 pixels), and receding
  // (depth 3 to 5 across the image, so the spacing on screen varies by 5/3).
  for (const PlaneCase& c : {PlaneCase{200, 4, 0}, PlaneCase{100, 4, 0}, PlaneCase{25, 4, 0}, PlaneCase{12, 4, 0},
                             PlaneCase{40, 4, 1}}) {
    const PointCloud cloud = jittered_plane(c.cells, c.z0, c.slope, 7);
    const Camera camera = camera_200();
    ScreenScale used;
    const Image image = draw_with_default_splat(cloud, camera, &used);
    ASSERT_EQ(image.width, 200);
    const double cell_px = 2.0 / c.cells * 200 / c.z0;
    EXPECT_EQ(holes_inside(image, camera, c.z0, c.slope, 2 * cell_px + used.splat_size), 0)
        << c.cells << " cells, slope " << c.slope << ": splat " << used.splat_size << ", pixel scale "
        << used.pixel_scale << ", spacing " << used.spacing_px << " px";
    // And the plane is not drawn as one blob far past its outline.
    int beyond = 0;
    const double reach = used.splat_size + 1;
    for (int y = 0; y < 200; ++y)
      for (int x = 0; x < 200; ++x) {
        if (image.at(x, y) == kBackground || c.slope != 0) continue;
        const double u = x + 0.5, v = y + 0.5;
        if (u < 50 - reach || u > 150 + reach || v < 50 - reach || v > 150 + reach) ++beyond;
      }
    EXPECT_EQ(beyond, 0) << c.cells << " cells";
  }
}

}  // namespace
}  // namespace pointvis
