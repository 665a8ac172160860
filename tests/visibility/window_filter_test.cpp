// Stage 3 on scenes whose answer is known pixel by pixel. Depths 4 (front) and 6 (back): in any
// window holding both, max - min = 2, meandep = 5; a back pixel (d = 6 > 5) is hidden when
// 2 > 6 / k, i.e. for k > 3; a front pixel (d = 4 < 5) never is.
#include <gtest/gtest.h>

#include "pointvis/error.h"
#include "pointvis/visibility.h"
#include "scenes.h"

namespace pointvis {
namespace {

using test::add_pixel_layer;
using test::frontal_camera;

bool is_hole(int x, int y) { return x % 4 == 2 && y % 4 == 2; }

struct Flags {
  std::vector<std::uint8_t> hidden;
  DepthBuffer buffer;
};

Flags run(const Camera& c, const PointCloud& cloud, WindowFilterSettings s = {}) {
  Flags f;
  f.buffer = build_depth_buffer(c, cloud.positions);
  f.hidden = window_hidden_pixels(f.buffer, s);
  return f;
}

TEST(WindowFilter, BackPlaneSeenThroughHolesIsFlaggedAndNothingElse) {
  Camera c = frontal_camera();
  PointCloud cloud;
  add_pixel_layer(cloud, c, [](int x, int y) { return is_hole(x, y) ? 0.0 : 4.0; }, {255, 0, 0});  // sparse front
  add_pixel_layer(cloud, c, [](int, int) { return 6.0; }, {0, 0, 255});                              // dense back
  Flags f = run(c, cloud);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      EXPECT_EQ(f.hidden[static_cast<std::size_t>(y * c.width + x)], is_hole(x, y) ? 1 : 0) << x << "," << y;
}

TEST(WindowFilter, NoPointOfASinglePlaneIsFlagged) {
  Camera c = frontal_camera();
  for (double depth : {4.0, 6.0}) {
    PointCloud cloud;
    add_pixel_layer(cloud, c, [&](int, int) { return depth; }, {1, 2, 3});
    Flags f = run(c, cloud);
    for (auto h : f.hidden) EXPECT_EQ(h, 0);
  }
  // A tilted plane: depth grows by 0.02 per pixel, so a 3x3 window spans 0.04, less than
  // d / k >= 4 / 20 = 0.2 everywhere.
  PointCloud tilted;
  add_pixel_layer(tilted, c, [](int x, int) { return 4.0 + 0.02 * x; }, {1, 2, 3});
  for (auto h : run(c, tilted).hidden) EXPECT_EQ(h, 0);
  // The same plane with single-pixel holes: still nothing, a hole is empty, not a depth.
  PointCloud holes;
  add_pixel_layer(holes, c, [](int x, int y) { return is_hole(x, y) ? 0.0 : 4.0 + 0.02 * x; }, {1, 2, 3});
  for (auto h : run(c, holes).hidden) EXPECT_EQ(h, 0);
}

// A square at depth 4 in front of a wall at depth 6: the wall's pixels within one pixel of the
// square's silhouette (diagonals included) see the square in their window and are flagged, the
// square itself and the rest of the wall are not. The paper's 3x3 rule cannot tell a gap from a
// silhouette; this band is the price (fill mode moves the band onto the square's depth).
TEST(WindowFilter, WallBesideASquareLosesAOnePixelBand) {
  Camera c = frontal_camera();
  auto in_square = [](int x, int y) { return x >= 10 && x < 20 && y >= 12 && y < 22; };
  PointCloud cloud;
  add_pixel_layer(cloud, c, [&](int x, int y) { return in_square(x, y) ? 4.0 : 0.0; }, {255, 0, 0});
  add_pixel_layer(cloud, c, [](int, int) { return 6.0; }, {0, 0, 255});
  for (int radius : {1, 2}) {
    WindowFilterSettings s;
    s.radius = radius;
    Flags f = run(c, cloud, s);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        bool near_square = false;
        for (int dy = -radius; dy <= radius; ++dy)
          for (int dx = -radius; dx <= radius; ++dx) near_square |= in_square(x + dx, y + dy);
        const bool expected = !in_square(x, y) && near_square;
        EXPECT_EQ(f.hidden[static_cast<std::size_t>(y * c.width + x)], expected ? 1 : 0)
            << "radius " << radius << " pixel " << x << "," << y;
      }
  }
}

// The paper initialises the depth matrix to 0. Then min = 0 in any window touching an empty
// pixel, meandep = max / 2 < d and max - min = max > d / k: every point on the border of the
// patch is flagged. Leaving empty pixels out (our default) flags none.
TEST(WindowFilter, ZeroInitialisedMatrixWouldFlagEverySilhouette) {
  Camera c = frontal_camera();
  auto in_patch = [](int x, int y) { return x >= 8 && x < 24 && y >= 8 && y < 24; };
  PointCloud cloud;
  add_pixel_layer(cloud, c, [&](int x, int y) { return in_patch(x, y) ? 4.0 : 0.0; }, {9, 9, 9});
  Flags ours = run(c, cloud);
  for (auto h : ours.hidden) EXPECT_EQ(h, 0);
  WindowFilterSettings paper;
  paper.empty_pixels_as_zero = true;
  Flags literal = run(c, cloud, paper);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const bool border = in_patch(x, y) && (!in_patch(x - 1, y - 1) || !in_patch(x + 1, y + 1));
      EXPECT_EQ(literal.hidden[static_cast<std::size_t>(y * c.width + x)], border ? 1 : 0) << x << "," << y;
    }
}

// k sets the relative jump: front 4, back 4.4 seen through holes. Range 0.4, back depth 4.4:
// hidden iff 0.4 > 4.4 / k, i.e. k > 11.
TEST(WindowFilter, KIsTheRelativeDepthJumpThatCounts) {
  Camera c = frontal_camera();
  PointCloud cloud;
  add_pixel_layer(cloud, c, [](int x, int y) { return is_hole(x, y) ? 0.0 : 4.0; }, {255, 0, 0});
  add_pixel_layer(cloud, c, [](int, int) { return 4.4; }, {0, 0, 255});
  auto flagged = [&](double k) {
    WindowFilterSettings s;
    s.k = k;
    std::size_t n = 0;
    for (auto h : run(c, cloud, s).hidden) n += h;
    return n;
  };
  std::size_t holes = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) holes += is_hole(x, y);
  EXPECT_EQ(flagged(10), 0u);
  EXPECT_EQ(flagged(12), holes);
}

TEST(WindowFilter, RejectsBadSettings) {
  DepthBuffer b;
  WindowFilterSettings s;
  s.k = 0;
  EXPECT_THROW(window_hidden_pixels(b, s), Error);
  s.k = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(window_hidden_pixels(b, s), Error);
  s.k = 20;
  s.radius = 0;
  EXPECT_THROW(window_hidden_pixels(b, s), Error);
}

}  // namespace
}  // namespace pointvis
