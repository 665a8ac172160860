// The fixed view set: every sphere view sees the whole box, close-ups stand outside it and nearer.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointvis/error.h"

namespace pointvis {
namespace {

std::vector<Vec3f> corners(const Bounds& b) {
  std::vector<Vec3f> c;
  for (int i = 0; i < 8; ++i)
    c.push_back({(i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z});
  return c;
}

const Bounds kBoxes[] = {
    {{-1, -1, -1}, {1, 1, 1}},          // cube
    {{0, 0, 0}, {4, 0.5f, 1}},          // elongated, off the origin
    {{-2, 3, 5}, {2, 3, 6}},            // flat in y
};

TEST(EvalViews, SphereViewsSeeEveryCornerOfTheBox) {
  for (const Bounds& box : kBoxes)
    for (int count : {1, 2, 6, 13, 40})
      for (auto [w, h] : {std::pair{64, 64}, {160, 90}}) {
        const auto views = sphere_views(box, count, w, h, 40);
        ASSERT_EQ(views.size(), static_cast<std::size_t>(count));
        for (std::size_t v = 0; v < views.size(); ++v)
          for (Vec3f c : corners(box))
            EXPECT_GE(pixel_of(views[v], to_double(c)), 0)
                << "view " << v << " of " << count << " misses corner (" << c.x << ", " << c.y << ", " << c.z << ")";
      }
}

TEST(EvalViews, SphereViewsAreSpreadAndLookAtTheCentre) {
  const Bounds box = kBoxes[1];
  const Vec3d center = (to_double(box.min) + to_double(box.max)) * 0.5;
  const auto views = sphere_views(box, 12, 100, 100);
  double distance = -1;
  for (std::size_t a = 0; a < views.size(); ++a) {
    const Vec3d eye = eye_position(views[a]);
    // Looks at the centre, from the same framing distance for every direction.
    const Vec3d to_center = normalize(center - eye);
    EXPECT_NEAR(dot(to_center, view_direction(views[a])), 1, 1e-9);
    if (distance < 0) distance = length(eye - center);
    EXPECT_NEAR(length(eye - center), distance, 1e-9 * distance);
    // Fibonacci points on a sphere are well apart: no two of 12 directions within 30 degrees.
    for (std::size_t b = 0; b < a; ++b)
      EXPECT_LT(dot(normalize(eye - center), normalize(eye_position(views[b]) - center)), std::cos(30 * std::numbers::pi / 180))
          << a << " " << b;
  }
  EXPECT_TRUE(sphere_views(box, 0, 10, 10).empty());
  EXPECT_THROW(sphere_views(box, -1, 10, 10), Error);
  EXPECT_THROW(sphere_views(Bounds{{1, 1, 1}, {0, 0, 0}}, 3, 10, 10), Error);
}

TEST(EvalViews, CloseUpsStandOutsideTheBoxAndNearerThanFraming) {
  for (const Bounds& box : kBoxes) {
    const Vec3d center = (to_double(box.min) + to_double(box.max)) * 0.5;
    const auto framing = sphere_views(box, 1, 128, 128);
    const double framing_distance = length(eye_position(framing[0]) - center);
    for (const Camera& c : close_up_views(box, 5, 128, 128)) {
      const Vec3d eye = eye_position(c);
      const bool inside = eye.x > box.min.x && eye.x < box.max.x && eye.y > box.min.y && eye.y < box.max.y &&
                          eye.z > box.min.z && eye.z < box.max.z;
      EXPECT_FALSE(inside) << "eye (" << eye.x << ", " << eye.y << ", " << eye.z << ")";
      EXPECT_LT(length(eye - center), 0.5 * framing_distance);
      // The centre is on the optical axis: it projects to the principal point.
      const ImagePoint p = project(c, center);
      EXPECT_NEAR(p.u, 64, 1e-6);
      EXPECT_NEAR(p.v, 64, 1e-6);
    }
  }
}

}  // namespace
}  // namespace pointvis
