// NeRF / instant-ngp transforms.json (src/io/nerf_transforms.cpp): written here with values the
// test chose, checked against projections computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "pointvis/camera_io.h"
#include "pointvis/error.h"
#include "pointvis/render.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

void write_image(const std::string& path, int width, int height) {
  Image image;
  image.width = width;
  image.height = height;
  image.rgb.assign(static_cast<std::size_t>(3 * width * height), 128);
  write_png(path, image);
}

// A camera at (0, 0, 5) with the identity camera-to-world rotation: in OpenGL axes it looks along
// its -z, towards the origin, with +y up.
constexpr const char* kAtFive = "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]";

TEST(NerfTransforms, CameraToWorldInOpenGlAxesProjectsAsByHand) {
  test::TempDir dir;
  fs::create_directories(dir.path() / "images");
  write_image(dir.file("images/a.png"), 64, 48);
  write_image(dir.file("images/b.png"), 64, 48);
  const std::string path = dir.file("transforms.json");
  test::write_text(path, std::string(R"({"w":64,"h":48,"fl_x":50,"fl_y":60,"cx":31.5,"cy":24,"k1":0.01,"p2":-0.002,
     "aabb_scale":16,"frames":[
       {"file_path":"./images/a.png","transform_matrix":)") + kAtFive + R"(,"sharpness":30},
       {"file_path":"./images/b","transform_matrix":)" + kAtFive + R"(,"fl_x":100,"k1":0},
       {"file_path":"./images/missing.png","transform_matrix":)" + kAtFive + R"(}]})");
  const CameraSet set = read_nerf_transforms(path);
  EXPECT_EQ(set.format, CameraFileFormat::nerf_transforms);
  ASSERT_EQ(set.cameras.size(), 2u);  // the frame without its image is skipped...
  ASSERT_EQ(set.notes.size(), 1u);    // ...with a note the caller can print
  EXPECT_NE(set.notes[0].find("frame 2 skipped: its image './images/missing.png'"), std::string::npos) << set.notes[0];
  EXPECT_EQ(set.cameras[0].name, "./images/a.png");
  const Camera& a = set.cameras[0].camera;
  EXPECT_EQ(a.width, 64);
  EXPECT_EQ(a.distortion.k1, 0.01);
  EXPECT_EQ(a.distortion.p2, -0.002);
  // World (1, 1, 0) is at OpenGL camera (1, 1, -5), OpenCV camera (1, -1, 5): x = 0.2, y = -0.2,
  // r2 = 0.08, radial = 1 + 0.01 r2 = 1.0008; x' = 0.2 radial + p2 (r2 + 2 x^2) = 0.20016 - 0.00032
  // = 0.19984, y' = -0.2 radial + 2 p2 x y = -0.20016 + 0.00016 = -0.2:
  // u = 50 x' + 31.5 = 41.492, v = 60 y' + 24 = 12.
  const ImagePoint p = project(a, {1, 1, 0});
  EXPECT_NEAR(p.depth, 5, 1e-12);
  EXPECT_NEAR(p.u, 41.492, 1e-9);
  EXPECT_NEAR(p.v, 12, 1e-9);
  // Frame 1 overrides fl_x (fl_y stays the file's 60) and k1; its image is found as b.png.
  const Camera& b = set.cameras[1].camera;
  EXPECT_EQ(b.fx, 100);
  EXPECT_EQ(b.fy, 60);
  EXPECT_EQ(b.distortion.k1, 0);
  EXPECT_NEAR(project(b, {1, 1, 0}).u, 100 * 0.2 + 31.5 - 50 * 0.002 * 0.16 * 2, 1e-9);  // p2 still applies
  // Kept when asked: then every frame needs w and h, which this file has.
  EXPECT_EQ(read_nerf_transforms(path, false).cameras.size(), 3u);
}

TEST(NerfTransforms, BlenderStyleAngleAndSizeFromTheImage) {
  // The NeRF synthetic data: camera_angle_x only, file paths without extension, no w / h.
  test::TempDir dir;
  fs::create_directories(dir.path() / "train");
  write_image(dir.file("train/r_0.png"), 40, 30);
  const std::string path = dir.file("transforms_train.json");
  const double angle = 2 * std::atan(0.5);  // fl = 0.5 * 40 / tan(angle / 2) = 40
  test::write_text(path, R"({"camera_angle_x":)" + std::to_string(angle) +
                             R"(,"frames":[{"file_path":"./train/r_0","rotation":0.012,"transform_matrix":)" + kAtFive +
                             "}]}");
  const CameraSet set = read_cameras(path);  // found by read_cameras too: it has "frames"
  ASSERT_EQ(set.cameras.size(), 1u);
  const Camera& c = set.cameras[0].camera;
  EXPECT_EQ(c.width, 40);
  EXPECT_EQ(c.height, 30);
  EXPECT_NEAR(c.fx, 40, 1e-4);  // to_string printed the angle with 6 decimals
  EXPECT_EQ(c.fy, c.fx);
  EXPECT_EQ(c.cx, 20);
  EXPECT_EQ(c.cy, 15);
  // The centre of the image sees the origin.
  EXPECT_NEAR(project(c, {0, 0, 0}).u, 20, 1e-9);
}

TEST(NerfTransforms, ErrorsNameTheFileAndTheFrame) {
  test::TempDir dir;
  write_image(dir.file("a.png"), 8, 8);
  const std::string path = dir.file("transforms.json");
  const auto error_of = [&](const std::string& text) {
    test::write_text(path, text);
    try {
      read_nerf_transforms(path);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_EQ(e.where().file, path);
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted: " << text;
    return std::string();
  };
  const std::string frame = R"({"file_path":"a.png","transform_matrix":)" + std::string(kAtFive) + "}";
  EXPECT_NE(error_of(R"({"w":8,"h":8,"frames":[)" + frame + "]}").find("frame 0: no focal length"), std::string::npos);
  EXPECT_NE(error_of(R"({"w":8,"h":8,"fl_x":5,"camera_model":"OPENCV_FISHEYE","frames":[)" + frame + "]}")
                .find("'OPENCV_FISHEYE' is not supported"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"w":8,"h":8,"fl_x":5,"frames":[{"file_path":"a.png","transform_matrix":[[2,0,0,0],[0,2,0,0],[0,0,2,5],[0,0,0,1]]}]})")
                .find("not a rotation"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"w":8,"h":8,"fl_x":5,"frames":[{"file_path":"gone.png","transform_matrix":)" +
                     std::string(kAtFive) + "}]}")
                .find("none of the 1 frames has its image"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"w":8,"h":8,"fl_x":5,"frames":[]})").find("\"frames\" is empty"), std::string::npos);
}

}  // namespace
}  // namespace pointvis
