// Open3D PinholeCameraParameters / PinholeCameraTrajectory (src/io/open3d_camera.cpp). The files in
// tests/corpus/real/open3d-rgbd were written by Open3D 0.16 itself (o3d.io.write_pinhole_camera_*)
// from Open3D's real RGB-D test trajectory (trajectory.log, camera-to-world) and its PrimeSense
// intrinsics (fx = fy = 525, cx = 319.5, cy = 239.5).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pointvis/camera_io.h"
#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

// Frame 0 of trajectory.log: the camera-to-world pose, row by row.
constexpr double kPose0[12] = {-0.2739592186924325, 0.021819345900466677, -0.9614937663021573, -0.31057997014702826,
                               8.33962904204855e-19, -0.9997426093226981, -0.02268733357278151, 0.5730122438481298,
                               -0.9617413095492113, -0.006215404179813816, 0.27388870414358013, 2.1264800183565487};

TEST(Open3dCamera, ParametersWrittenByOpen3dProjectAsByHand) {
  const CameraSet set = read_open3d_camera(test::corpus_path("real/open3d-rgbd/frame0.json"));
  EXPECT_EQ(set.format, CameraFileFormat::open3d_pinhole);
  ASSERT_EQ(set.cameras.size(), 1u);
  const Camera& c = set.cameras[0].camera;
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.fx, 525);
  // Open3D's pixel centres are at integers: its cx = 319.5 is our 320.
  EXPECT_EQ(c.cx, 320);
  EXPECT_EQ(c.cy, 240);
  // The eye is the pose's translation.
  const Vec3d eye = eye_position(c);
  EXPECT_NEAR(eye.x, kPose0[3], 1e-12);
  EXPECT_NEAR(eye.y, kPose0[7], 1e-12);
  EXPECT_NEAR(eye.z, kPose0[11], 1e-12);
  // Two units along the camera's +z (the pose's third column) lands on the image centre; one more
  // along its +x (first column) lands fx / 2 = 262.5 pixels to the right.
  const Vec3d z{kPose0[2], kPose0[6], kPose0[10]}, x{kPose0[0], kPose0[4], kPose0[8]};
  const ImagePoint centre = project(c, eye + z * 2.0);
  EXPECT_NEAR(centre.u, 320, 1e-9);
  EXPECT_NEAR(centre.v, 240, 1e-9);
  EXPECT_NEAR(centre.depth, 2, 1e-12);
  EXPECT_NEAR(project(c, eye + z * 2.0 + x).u, 320 + 262.5, 1e-9);
  EXPECT_TRUE(set.notes.empty());
}

TEST(Open3dCamera, TrajectoryGivesEveryFrameAndReadCamerasFindsIt) {
  const CameraSet set = read_cameras(test::corpus_path("real/open3d-rgbd/trajectory.json"));
  EXPECT_EQ(set.format, CameraFileFormat::open3d_pinhole);
  ASSERT_EQ(set.cameras.size(), 5u);
  EXPECT_EQ(set.cameras[4].name, "4");
  const CameraSet one = read_cameras(test::corpus_path("real/open3d-rgbd/frame0.json"));
  EXPECT_EQ(one.cameras[0].camera.world_to_camera, set.cameras[0].camera.world_to_camera);
}

TEST(Open3dCamera, ErrorsNameTheFile) {
  test::TempDir dir;
  const std::string path = dir.file("cam.json");
  test::write_text(path, R"({"class_name":"PinholeCameraIntrinsic","width":640})");
  try {
    read_open3d_camera(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, path);
    EXPECT_NE(std::string(e.what()).find("expected \"PinholeCameraParameters\""), std::string::npos) << e.what();
  }
  test::write_text(path, R"({"class_name":"PinholeCameraParameters","extrinsic":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1],
      "intrinsic":{"width":64,"height":48,"intrinsic_matrix":[50,0,0,1,50,0,32,24,1]}})");
  EXPECT_THROW(read_open3d_camera(path), Error);  // skew
}

}  // namespace
}  // namespace pointvis
