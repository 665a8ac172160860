#include "pointvis/camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointvis/error.h"
#include "core/projection.h"

namespace pointvis {
namespace {

// eye (0,0,5) looking at the origin, up +y, 90 degree fov on 100x100: fy = 50 / tan(45 deg) = 50,
// principal point (50, 50). Camera axes: right = +x, down = -y, forward = -z.
Camera reference_look_at() {
  LookAt la;
  la.eye = {0, 0, 5};
  la.target = {0, 0, 0};
  la.up = {0, 1, 0};
  la.fov_y_deg = 90;
  la.width = 100;
  la.height = 100;
  return make_look_at_camera(la);
}

TEST(Camera, LookAtProjectsHandComputedPixels) {
  Camera c = reference_look_at();
  EXPECT_NEAR(c.fx, 50, 1e-9);
  EXPECT_NEAR(c.fy, 50, 1e-9);
  EXPECT_DOUBLE_EQ(c.cx, 50);
  EXPECT_DOUBLE_EQ(c.cy, 50);
  ImagePoint o = project(c, {0, 0, 0});
  EXPECT_NEAR(o.u, 50, 1e-9);
  EXPECT_NEAR(o.v, 50, 1e-9);
  EXPECT_NEAR(o.depth, 5, 1e-9);
  // +x world is image right: u = 50 * 1 / 5 + 50 = 60.
  ImagePoint r = project(c, {1, 0, 0});
  EXPECT_NEAR(r.u, 60, 1e-9);
  EXPECT_NEAR(r.v, 50, 1e-9);
  // +y world (up) is image up, i.e. smaller v: v = 50 * (-1) / 5 + 50 = 40.
  ImagePoint up = project(c, {0, 1, 0});
  EXPECT_NEAR(up.v, 40, 1e-9);
  // Depth is camera z, not the Euclidean distance: (1, 0, 0) has z = 5, distance sqrt(26).
  EXPECT_NEAR(r.depth, 5, 1e-9);
  EXPECT_EQ(pixel_of(c, {0, 0, 0}), 50 * 100 + 50);
  EXPECT_EQ(pixel_of(c, {1.1, 0, 0}), 50 * 100 + 61);    // u = 61.0 exactly lands in column 61
  EXPECT_EQ(pixel_of(c, {0, 0, 6}), -1);                  // behind the eye
  EXPECT_EQ(pixel_of(c, {10, 0, 0}), -1);                 // u = 150: off the image
}

TEST(Camera, IntrinsicsFormOfTheSameCameraAgrees) {
  Camera a = reference_look_at();
  // Rows: right (1,0,0), down (0,-1,0), forward (0,0,-1); t = -R eye = (0, 0, 5).
  Camera b = make_pinhole_camera(100, 100, 50, 50, 50, 50, {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 5, 0, 0, 0, 1});
  for (std::size_t i = 0; i < 16; ++i) EXPECT_NEAR(a.world_to_camera[i], b.world_to_camera[i], 1e-12) << i;
  for (Vec3d p : {Vec3d{0.3, -0.2, 1.0}, Vec3d{-2, 1, -3}, Vec3d{0.01, 0.02, 4.9}}) {
    ImagePoint pa = project(a, p), pb = project(b, p);
    EXPECT_NEAR(pa.u, pb.u, 1e-9);
    EXPECT_NEAR(pa.v, pb.v, 1e-9);
    EXPECT_NEAR(pa.depth, pb.depth, 1e-9);
    EXPECT_EQ(pixel_of(a, p), pixel_of(b, p));
  }
  Vec3d eye = eye_position(b);
  EXPECT_NEAR(eye.z, 5, 1e-12);
  Vec3d dir = view_direction(b);
  EXPECT_NEAR(dir.z, -1, 1e-12);
}

TEST(Camera, UnprojectInvertsProject) {
  LookAt la;
  la.eye = {3, 2, 7};
  la.target = {0.5, -0.5, 0};
  la.width = 640;
  la.height = 480;
  Camera c = make_look_at_camera(la);
  Vec3d p{0.7, 0.1, -0.4};
  ImagePoint ip = project(c, p);
  Vec3d q = unproject(c, ip.u, ip.v, ip.depth);
  EXPECT_NEAR(q.x, p.x, 1e-9);
  EXPECT_NEAR(q.y, p.y, 1e-9);
  EXPECT_NEAR(q.z, p.z, 1e-9);
  Vec3d t = project(c, la.target).depth > 0 ? Vec3d{project(c, la.target).u, project(c, la.target).v, 0} : Vec3d{};
  EXPECT_NEAR(t.x, 320, 1e-9);  // the target is seen at the principal point
  EXPECT_NEAR(t.y, 240, 1e-9);
}

TEST(Camera, ProjectToPixelAgreesWithDoubleProjection) {
  LookAt la;
  la.eye = {1, 2, 3};
  la.target = {0, 0, 0};
  la.width = 320;
  la.height = 200;
  Camera c = make_look_at_camera(la);
  detail::ProjectionMatrix P = detail::projection_matrix(c);
  // Points at pixel centres: float and double must agree (no boundary ambiguity there).
  for (int y = 5; y < 200; y += 17)
    for (int x = 3; x < 320; x += 23) {
      Vec3f p = to_float(unproject(c, x + 0.5, y + 0.5, 2.5));
      std::uint32_t pixel;
      float depth;
      ASSERT_TRUE(detail::project_to_pixel(P, c.width, c.height, p, pixel, depth));
      EXPECT_EQ(pixel, static_cast<std::uint32_t>(y * 320 + x));
      EXPECT_NEAR(depth, 2.5, 1e-5);
    }
}

TEST(Camera, DegeneratePosesAreRejectedWithReasons) {
  LookAt la;
  la.eye = {1, 1, 1};
  la.target = {1, 1, 1};
  try {
    make_look_at_camera(la);
    FAIL() << "eye == target accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_argument);
    EXPECT_NE(std::string(e.what()).find("eye == target"), std::string::npos) << e.what();
  }
  la.target = {1, 5, 1};  // looking straight along up
  EXPECT_THROW(make_look_at_camera(la), Error);
  la.target = {0, 0, 0};
  la.fov_y_deg = 180;
  EXPECT_THROW(make_look_at_camera(la), Error);
  la.fov_y_deg = 0;
  EXPECT_THROW(make_look_at_camera(la), Error);
  la.fov_y_deg = 40;
  la.width = 0;
  EXPECT_THROW(make_look_at_camera(la), Error);
  la.width = 100000;
  EXPECT_THROW(make_look_at_camera(la), Error);
  la.width = 20000;
  la.height = 20000;  // 4e8 pixels > kMaxImagePixels
  EXPECT_THROW(make_look_at_camera(la), Error);
  la.height = 100;
  la.eye = {std::nan(""), 0, 0};
  EXPECT_THROW(make_look_at_camera(la), Error);
}

TEST(Camera, NonRigidPosesAreRejected) {
  const std::array<double, 16> scaled{2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  EXPECT_THROW(make_pinhole_camera(10, 10, 5, 5, 5, 5, scaled), Error);
  const std::array<double, 16> mirrored{-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_THROW(make_pinhole_camera(10, 10, 5, 5, 5, 5, mirrored), Error);
  const std::array<double, 16> bad_row{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1};
  EXPECT_THROW(make_pinhole_camera(10, 10, 5, 5, 5, 5, bad_row), Error);
  const std::array<double, 16> identity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_THROW(make_pinhole_camera(10, 10, -5, 5, 5, 5, identity), Error);
  EXPECT_THROW(make_pinhole_camera(10, 10, 5, 5, std::nan(""), 5, identity), Error);
  EXPECT_NO_THROW(make_pinhole_camera(10, 10, 5, 5, 5, 5, identity));
}

TEST(Camera, FrameBoundsSeesTheWholeBox) {
  Vec3f lo{-1, 2, 0.5f}, hi{3, 2.5f, 4};
  for (Vec3d from : {Vec3d{0, 0, 1}, Vec3d{1, 1, 1}, Vec3d{0, 1, 0}, Vec3d{-2, 0.1, 0}}) {
    Camera c = frame_bounds(lo, hi, 300, 200, 40, from);
    for (int corner = 0; corner < 8; ++corner) {
      Vec3d p{corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z};
      EXPECT_GE(pixel_of(c, p), 0) << "corner " << corner << " from " << from.x << "," << from.y << "," << from.z;
    }
  }
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

TEST(Camera, OrthographicLookAtHasNoPerspective) {
  LookAt la;
  la.eye = {0, 0, 5};
  la.width = 100;
  la.height = 100;
  la.ortho_height = 10;  // 10 pixels per world unit
  Camera c = make_look_at_camera(la);
  EXPECT_EQ(c.projection, Projection::orthographic);
  for (double z : {0.0, -100.0}) {
    ImagePoint p = project(c, {1, 0, z});
    EXPECT_NEAR(p.u, 60, 1e-9);
    EXPECT_NEAR(p.v, 50, 1e-9);
    EXPECT_NEAR(p.depth, 5 - z, 1e-9);
  }
  EXPECT_EQ(pixel_of(c, {1, 0, -100}), 50 * 100 + 60);
  EXPECT_EQ(pixel_of(c, {1, 0, 6}), -1);  // behind the camera's plane
  Vec3d q = unproject(c, 60.5, 50.5, 7);
  EXPECT_NEAR(q.x, 1.05, 1e-9);
  EXPECT_NEAR(q.y, -0.05, 1e-9);
  EXPECT_NEAR(q.z, -2, 1e-9);
  Vec3d towards = direction_to_camera(c, {3, 4, -20});
  EXPECT_NEAR(towards.z, 1, 1e-12);  // every ray is parallel to the view direction
}

TEST(Camera, DistortionMovesPointsByTheLensModelAndUnprojectInvertsIt) {
  Camera c = make_pinhole_camera(200, 200, 100, 100, 100, 100, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});
  c.distortion.k1 = 0.1;
  validate_camera(c);
  // x = X/Z = 0.5, y = 0: x' = 0.5 (1 + 0.1 * 0.25) = 0.5125, u = 100 * 0.5125 + 100.
  ImagePoint p = project(c, {1, 0, 2});
  EXPECT_NEAR(p.u, 151.25, 1e-9);
  EXPECT_NEAR(p.v, 100, 1e-9);
  c.distortion = {0.05, -0.02, 0.001, 0.002, -0.001};
  for (Vec3d w : {Vec3d{0.3, -0.2, 1.5}, Vec3d{-0.6, 0.5, 2}}) {
    ImagePoint ip = project(c, w);
    Vec3d back = unproject(c, ip.u, ip.v, ip.depth);
    EXPECT_NEAR(back.x, w.x, 1e-9);
    EXPECT_NEAR(back.y, w.y, 1e-9);
    // The float hot-loop form agrees with the double one.
    std::uint32_t pixel;
    float depth;
    ASSERT_TRUE(detail::project_to_pixel(detail::projection_matrix(c), c.width, c.height, to_float(w), pixel, depth));
    EXPECT_EQ(pixel, static_cast<std::uint32_t>(static_cast<int>(ip.v) * 200 + static_cast<int>(ip.u)));
  }
  c.projection = Projection::orthographic;
  EXPECT_THROW(validate_camera(c), Error);
}

// Issue 11: a rotation off orthonormal by 1e-4 (a real trajectory's) becomes the nearest rotation.
TEST(Camera, OrthonormalizeRotationRepairsRoundingAndRefusesTheRest) {
  // A rotation of 30 degrees about z, rounded to 4 decimals as a log file might print it.
  const double c = 0.8660, s = 0.5000;  // cos 30 = 0.866025..., so row 0 . row 0 = 0.999956
  std::array<double, 16> m{c, -s, 0, 1, s, c, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1};
  const double deviation = orthonormalize_rotation(m);
  EXPECT_NEAR(deviation, 1 - (c * c + s * s), 1e-12);  // row 0 . row 0 = 0.99995600
  // The block is a rotation by atan2(s, c) scaled by |(c, s)|: the nearest rotation is that
  // rotation itself, (c, s) / |(c, s)|.
  const double norm = std::sqrt(c * c + s * s);
  EXPECT_NEAR(m[0], c / norm, 1e-12);
  EXPECT_NEAR(m[1], -s / norm, 1e-12);
  EXPECT_NEAR(m[4], s / norm, 1e-12);
  EXPECT_NEAR(m[10], 1, 1e-12);
  EXPECT_EQ(m[3], 1);  // the translation is kept
  EXPECT_EQ(m[11], 3);
  std::array<double, 16> exact{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(orthonormalize_rotation(exact), 0);
  std::array<double, 16> scaled{2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  EXPECT_THROW(orthonormalize_rotation(scaled), Error);
  std::array<double, 16> mirror{-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_THROW(orthonormalize_rotation(mirror), Error);
  std::array<double, 16> nan{NAN, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_THROW(orthonormalize_rotation(nan), Error);
}

TEST(Camera, CameraToWorldInBothConventions) {
  // OpenGL camera at (1, 2, 3) turned 90 degrees about world y: its -z (view) is world -x, its
  // +x (right) is world -z... R columns: x_cam = (0,0,-1), y_cam = (0,1,0), z_cam = (1,0,0).
  const std::array<double, 16> c2w{0, 0, 1, 1, 0, 1, 0, 2, -1, 0, 0, 3, 0, 0, 0, 1};
  Camera cam = make_pinhole_camera(100, 100, 50, 50, 50, 50,
                                   world_to_camera_from_camera_to_world(c2w, AxisConvention::opengl));
  // Looking along world -x from (1, 2, 3): the point (-4, 2, 3) is 5 ahead on the axis.
  const ImagePoint centre = project(cam, {-4, 2, 3});
  EXPECT_NEAR(centre.u, 50, 1e-12);
  EXPECT_NEAR(centre.v, 50, 1e-12);
  EXPECT_NEAR(centre.depth, 5, 1e-12);
  // One unit up in the world (+y) is up in the image (smaller v): v = 50 - 50 * 1/5 = 40.
  EXPECT_NEAR(project(cam, {-4, 3, 3}).v, 40, 1e-12);
  // Image right is the camera's +x = world -z: u = 50 + 50 * 1/5 = 60.
  EXPECT_NEAR(project(cam, {-4, 2, 2}).u, 60, 1e-12);
  EXPECT_NEAR(eye_position(cam).x, 1, 1e-12);
  // The same matrix as OpenCV axes: the camera looks along its +z = world +x instead.
  Camera cv = make_pinhole_camera(100, 100, 50, 50, 50, 50,
                                  world_to_camera_from_camera_to_world(c2w, AxisConvention::opencv));
  EXPECT_NEAR(project(cv, {6, 2, 3}).depth, 5, 1e-12);
  EXPECT_NEAR(project(cv, {6, 3, 3}).v, 60, 1e-12);  // OpenCV +y is down: world +y is image down here
}

// Issue 10 item 5: a world camera expressed in a cloud's local frame (PointCloud::origin).
TEST(Camera, CameraRelativeToAnOriginSeesTheSameImage) {
  LookAt la;
  la.eye = {500005, 4000005, 130};
  la.target = {500005, 4000005, 100};
  la.up = {0, 1, 0};
  la.width = 200;
  la.height = 200;
  const Camera world = make_look_at_camera(la);
  const Vec3d origin{500000, 4000000, 0};
  const Camera local = camera_relative_to(world, origin);
  for (Vec3d p : {Vec3d{500001.47, 4000008.97, 100.76}, Vec3d{500005, 4000005, 100}, Vec3d{500009.5, 4000001.25, 90}}) {
    const ImagePoint a = project(world, p);
    const ImagePoint b = project(local, p - origin);
    EXPECT_NEAR(a.u, b.u, 1e-6);
    EXPECT_NEAR(a.v, b.v, 1e-6);
    EXPECT_NEAR(a.depth, b.depth, 1e-9);
  }
  // The local camera's eye is the world eye minus the origin, exactly enough for floats.
  const Vec3d eye = eye_position(local);
  EXPECT_NEAR(eye.x, 5, 1e-9);
  EXPECT_NEAR(eye.y, 5, 1e-9);
  EXPECT_NEAR(eye.z, 130, 1e-9);
  // The float hot loops see the local point right below the eye at the image centre.
  EXPECT_EQ(pixel_of(local, {5, 5, 100}), 100 * 200 + 100);
}

}  // namespace
}  // namespace pointvis
