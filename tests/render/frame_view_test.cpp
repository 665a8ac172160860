// frame_view: every corner of the box lands inside the image, the eye is kept when it already
// sees the whole box, and moved back along its own line when it does not.
#include <gtest/gtest.h>

#include "pointvis/error.h"
#include "pointvis/color_map.h"

namespace pointvis {
namespace {

const Bounds kBox{{-1, 0, -0.5f}, {1, 2, 0.5f}};

void expect_corners_inside(const Camera& c) {
  for (int i = 0; i < 8; ++i) {
    const Vec3d p{i & 1 ? kBox.max.x : kBox.min.x, i & 2 ? kBox.max.y : kBox.min.y, i & 4 ? kBox.max.z : kBox.min.z};
    EXPECT_GE(pixel_of(c, p), 0) << "corner " << i;
  }
}

TEST(FrameView, DefaultViewShowsTheWholeBox) { expect_corners_inside(frame_view(kBox, nullptr, 200, 100)); }

TEST(FrameView, AFarEyeIsKept) {
  const Vec3d eye{0, 1, 30};
  const Camera c = frame_view(kBox, &eye, 200, 200);
  const Vec3d e = eye_position(c);
  EXPECT_NEAR(e.z, 30, 1e-9);
  EXPECT_NEAR(e.y, 1, 1e-9);
  expect_corners_inside(c);
}

TEST(FrameView, ANearEyeMovesBackAlongItsLine) {
  const Vec3d eye{0, 1, 1.2};  // inside the distance where the sphere fits
  const Camera c = frame_view(kBox, &eye, 200, 200);
  const Vec3d e = eye_position(c);
  EXPECT_NEAR(e.x, 0, 1e-9);
  EXPECT_NEAR(e.y, 1, 1e-9);  // same line through the centre (0, 1, 0)
  EXPECT_GT(e.z, 1.2);
  expect_corners_inside(c);
}

TEST(FrameView, RefusesAnEmptyBoxAndAnEyeAtTheCentre) {
  const Vec3d centre{0, 1, 0};
  EXPECT_THROW(frame_view(kBox, &centre), Error);
  EXPECT_THROW(frame_view(bounding_box({}), nullptr), Error);
}

}  // namespace
}  // namespace pointvis
