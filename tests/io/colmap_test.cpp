// COLMAP text models (include/pointvis/colmap.h): the hand-written model in
// tests/corpus/colmap/all_models holds one camera of each supported model; each image's camera
// must project a point where COLMAP's own formulas, written out here, put it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "pointvis/colmap.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "core/projection.h"
#include "test_support.h"

namespace pointvis {
namespace {

namespace fs = std::filesystem;

std::string model_dir() { return test::corpus_path("colmap/all_models"); }

const ColmapImage& image_named(const ColmapModel& model, const std::string& name) {
  for (const auto& image : model.images)
    if (image.name == name) return image;
  ADD_FAILURE() << "no image " << name;
  return model.images.front();
}

using Mat3 = std::array<double, 9>;

/// Rotation by `angle` about the unit `axis` (Rodrigues), built without quaternions.
Mat3 axis_angle(Vec3d axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double x = axis.x, y = axis.y, z = axis.z;
  return {t * x * x + c,     t * x * y - s * z, t * x * z + s * y,
          t * x * y + s * z, t * y * y + c,     t * y * z - s * x,
          t * x * z - s * y, t * y * z + s * x, t * z * z + c};
}

Mat3 rotation_of(const Camera& c) {
  const auto& m = c.world_to_camera;
  return {m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]};
}

void expect_rotation(const Camera& c, const Mat3& expected, double tolerance = 1e-12) {
  const Mat3 r = rotation_of(c);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r[i], expected[i], tolerance) << "entry " << i;
  const auto& m = c.world_to_camera;
  EXPECT_EQ(m[12], 0);
  EXPECT_EQ(m[13], 0);
  EXPECT_EQ(m[14], 0);
  EXPECT_EQ(m[15], 1);
}

/// COLMAP's projection as its camera models write it: normalised coordinates (x, y) = X/Z, Y/Z,
/// then (du, dv) added by the model's Distortion(), then u = fx x + cx, v = fy y + cy.
struct ColmapIntrinsics {
  double fx, fy, cx, cy, k1 = 0, k2 = 0, p1 = 0, p2 = 0;
};
std::array<double, 2> colmap_project(const ColmapIntrinsics& k, const Mat3& R, Vec3d t, Vec3d world) {
  const double X = R[0] * world.x + R[1] * world.y + R[2] * world.z + t.x;
  const double Y = R[3] * world.x + R[4] * world.y + R[5] * world.z + t.y;
  const double Z = R[6] * world.x + R[7] * world.y + R[8] * world.z + t.z;
  double u = X / Z, v = Y / Z;
  const double u2 = u * u, uv = u * v, v2 = v * v, r2 = u2 + v2;
  const double radial = k.k1 * r2 + k.k2 * r2 * r2;
  const double du = u * radial + 2 * k.p1 * uv + k.p2 * (r2 + 2 * u2);
  const double dv = v * radial + 2 * k.p2 * uv + k.p1 * (r2 + 2 * v2);
  u += du;
  v += dv;
  return {k.fx * u + k.cx, k.fy * v + k.cy};
}

void expect_projects_like_colmap(const ColmapImage& image, const ColmapIntrinsics& k, const Mat3& R, Vec3d t,
                                 Vec3d world) {
  const auto expected = colmap_project(k, R, t, world);
  const ImagePoint p = project(image.camera, world);
  EXPECT_GT(p.depth, 0) << image.name;
  EXPECT_NEAR(p.u, expected[0], 1e-9) << image.name;
  EXPECT_NEAR(p.v, expected[1], 1e-9) << image.name;
  // The float path every hot loop uses agrees to float precision.
  float u = 0, v = 0, z = 0;
  ASSERT_TRUE(detail::project_image(detail::projection_matrix(image.camera), to_float(world), u, v, z)) << image.name;
  EXPECT_NEAR(u, expected[0], 1e-3) << image.name;
  EXPECT_NEAR(v, expected[1], 1e-3) << image.name;
}

const Mat3 kIdentity{1, 0, 0, 0, 1, 0, 0, 0, 1};

TEST(ColmapText, ReadsEveryImageInFileOrder) {
  const ColmapModel model = read_colmap_text(model_dir());
  ASSERT_EQ(model.images.size(), 6u);
  const int ids[] = {1, 2, 3, 4, 5, 10};
  const int cameras[] = {1, 2, 3, 4, 5, 1};
  const char* models[] = {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV", "SIMPLE_PINHOLE"};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(model.images[i].image_id, ids[i]);
    EXPECT_EQ(model.images[i].camera_id, cameras[i]);
    EXPECT_EQ(model.images[i].model, models[i]);
    EXPECT_NO_THROW(validate_camera(model.images[i].camera));
  }
  // NAME is the rest of the line: spaces and folders kept.
  EXPECT_EQ(model.images[3].name, "sub dir/image 4.jpg");
  EXPECT_EQ(fs::path(model.directory), fs::path(model_dir()));
}

TEST(ColmapText, SimplePinholeIdentityPoseProjectsByHand) {
  const ColmapModel model = read_colmap_text(model_dir());
  const ColmapImage& image = image_named(model, "identity.jpg");
  const Camera& c = image.camera;
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.fx, 500);
  EXPECT_EQ(c.fy, 500);
  EXPECT_EQ(c.cx, 320);
  EXPECT_EQ(c.cy, 240);
  EXPECT_FALSE(c.distortion.any());
  expect_rotation(c, kIdentity);
  // World (0.3, 0.4, 3) + t (0.1, -0.2, 2) = camera (0.4, 0.2, 5): u = 500 * 0.4 / 5 + 320 = 360,
  // v = 500 * 0.2 / 5 + 240 = 260, i.e. the centre of pixel (359, 259) is (359.5, 259.5).
  const ImagePoint p = project(c, {0.3, 0.4, 3});
  EXPECT_NEAR(p.u, 360, 1e-12);
  EXPECT_NEAR(p.v, 260, 1e-12);
  EXPECT_NEAR(p.depth, 5, 1e-12);
  EXPECT_EQ(pixel_of(c, {0.3 - 0.5 * 5 / 500.0, 0.4 - 0.5 * 5 / 500.0, 3}), 259 * 640 + 359);
}

TEST(ColmapText, QuarterTurnAboutYGivesTheExpectedWorldToCamera) {
  const ColmapModel model = read_colmap_text(model_dir());
  const ColmapImage& image = image_named(model, "quarter_turn_y.jpg");
  // q = (cos 45, 0, sin 45, 0): 90 degrees about +y. R maps world +z to camera +x and world -x
  // to camera +z (the camera looks along world -x).
  expect_rotation(image.camera, {0, 0, 1, 0, 1, 0, -1, 0, 0}, 1e-15);
  const auto& m = image.camera.world_to_camera;
  EXPECT_EQ(m[3], 0);
  EXPECT_EQ(m[7], 0);
  EXPECT_EQ(m[11], 3);
  // Eye = -R^T t = -(row 2 of R) * 3 = (3, 0, 0): on +x, looking towards -x.
  const Vec3d eye = eye_position(image.camera);
  EXPECT_NEAR(eye.x, 3, 1e-12);
  EXPECT_NEAR(eye.y, 0, 1e-12);
  EXPECT_NEAR(eye.z, 0, 1e-12);
  const Vec3d forward = view_direction(image.camera);
  EXPECT_NEAR(forward.x, -1, 1e-12);
  // PINHOLE fx fy cx cy.
  const Camera& c = image.camera;
  EXPECT_EQ(c.fx, 700);
  EXPECT_EQ(c.fy, 710);
  EXPECT_EQ(c.cx, 401.5);
  EXPECT_EQ(c.cy, 299.5);
  expect_projects_like_colmap(image, {700, 710, 401.5, 299.5}, {0, 0, 1, 0, 1, 0, -1, 0, 0}, {0, 0, 3},
                              {-1.0, 0.3, 0.45});
}

TEST(ColmapText, UnnormalisedQuaternionIsNormalised) {
  const ColmapModel model = read_colmap_text(model_dir());
  const ColmapImage& image = image_named(model, "unnormalised.png");
  expect_rotation(image.camera, kIdentity);  // (2, 0, 0, 0)
  EXPECT_EQ(image.camera.distortion.k1, -0.08);  // SIMPLE_RADIAL k
  expect_projects_like_colmap(image, {900, 900, 512, 384, -0.08}, kIdentity, {0.5, 0.5, 4}, {0.4, -0.9, 1.5});
}

TEST(ColmapText, GeneralRotationMatchesAxisAngle) {
  const ColmapModel model = read_colmap_text(model_dir());
  const ColmapImage& image = image_named(model, "sub dir/image 4.jpg");
  const double n = std::sqrt(14.0);
  const Mat3 R = axis_angle({1 / n, 2 / n, 3 / n}, 0.7);
  expect_rotation(image.camera, R, 1e-12);
  EXPECT_EQ(image.camera.distortion.k1, 0.03);
  EXPECT_EQ(image.camera.distortion.k2, -0.01);
  expect_projects_like_colmap(image, {880, 880, 510.5, 380.25, 0.03, -0.01}, R, {-0.3, 0.2, 5}, {0.7, 0.5, -0.2});
}

TEST(ColmapText, OpenCvDistortionProjectsLikeColmap) {
  const ColmapModel model = read_colmap_text(model_dir());
  const ColmapImage& image = image_named(model, "opencv.jpg");
  const Distortion& d = image.camera.distortion;
  EXPECT_EQ(d.k1, 0.1);
  EXPECT_EQ(d.k2, -0.05);
  EXPECT_EQ(d.p1, 0.01);
  EXPECT_EQ(d.p2, -0.02);
  EXPECT_EQ(d.k3, 0);
  const ColmapIntrinsics k{1000, 990, 640.5, 360.5, 0.1, -0.05, 0.01, -0.02};
  // Off-axis in both directions so every term of the model matters.
  expect_projects_like_colmap(image, k, kIdentity, {0, 0, 0}, {0.5, 0.25, 1});
  expect_projects_like_colmap(image, k, kIdentity, {0, 0, 0}, {-0.3, 0.2, 1.2});
  // By hand for (0.5, 0.25, 1): r2 = 0.3125, radial = 1 + 0.1 r2 - 0.05 r2^2 = 1.0263671875;
  // x' = 0.5 radial + 2 p1 (0.125) + p2 (r2 + 0.5) = 0.49943359375, u = 1000 x' + 640.5.
  EXPECT_NEAR(project(image.camera, {0.5, 0.25, 1}).u, 1000 * 0.49943359375 + 640.5, 1e-9);
}

TEST(ColmapText, SharedCameraAndMissingPointsLineAtTheEnd) {
  const ColmapModel model = read_colmap_text(model_dir());
  const ColmapImage& image = image_named(model, "shares_camera_1.jpg");
  EXPECT_EQ(image.camera.fx, 500);
  EXPECT_EQ(image.camera.width, 640);
  EXPECT_EQ(image.camera.world_to_camera[11], 1);
}

TEST(ColmapText, RotationFromQuaternionIsOrthonormal) {
  const double qs[][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0.3, -0.4, 0.5, 0.6}, {-2, 1, 7, -3}};
  for (const auto& q : qs) {
    const Mat3 r = rotation_from_quaternion(q[0], q[1], q[2], q[3]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += r[3 * i + k] * r[3 * j + k];
        EXPECT_NEAR(d, i == j ? 1.0 : 0.0, 1e-12);
      }
  }
  // q and -q are the same rotation.
  EXPECT_EQ(rotation_from_quaternion(0.3, -0.4, 0.5, 0.6)[5], rotation_from_quaternion(-0.3, 0.4, -0.5, -0.6)[5]);
  EXPECT_THROW(rotation_from_quaternion(0, 0, 0, 0), Error);
  EXPECT_THROW(rotation_from_quaternion(NAN, 0, 0, 1), Error);
}

// ---- folders ----------------------------------------------------------------------------------

void copy_model(const fs::path& to) {
  fs::create_directories(to);
  fs::copy_file(fs::path(model_dir()) / "cameras.txt", to / "cameras.txt");
  fs::copy_file(fs::path(model_dir()) / "images.txt", to / "images.txt");
}

TEST(ColmapText, FindsTheModelInAProjectFolder) {
  for (const char* layout : {"sparse/0", "0", "sparse"}) {
    test::TempDir dir;
    copy_model(dir.path() / layout);
    const ColmapModel model = read_colmap_text(dir.path().string());
    EXPECT_EQ(model.images.size(), 6u) << layout;
    EXPECT_EQ(fs::path(model.directory), dir.path() / layout) << layout;
  }
}

/// Runs `read` and returns the Error it throws (failing when it does not throw).
template <class F>
Error error_of(F read) {
  try {
    read();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected an Error";
  return Error(ErrorKind::bad_input, {}, "");
}

TEST(ColmapText, BinaryModelSaysHowToConvert) {
  test::TempDir dir;
  fs::create_directories(dir.path() / "sparse" / "0");
  test::write_bytes((dir.path() / "sparse" / "0" / "cameras.bin").string(), {1, 0, 0, 0, 0, 0, 0, 0});
  test::write_bytes((dir.path() / "sparse" / "0" / "images.bin").string(), {0, 0, 0, 0, 0, 0, 0, 0});
  const Error e = error_of([&] { read_colmap_text(dir.path().string()); });
  EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  EXPECT_NE(e.message().find("binary"), std::string::npos) << e.what();
  EXPECT_NE(e.message().find("colmap model_converter"), std::string::npos) << e.what();
  EXPECT_NE(e.message().find("--output_type TXT"), std::string::npos) << e.what();
}

TEST(ColmapText, MissingImagesTxtIsNamed) {
  test::TempDir dir;
  fs::copy_file(fs::path(model_dir()) / "cameras.txt", dir.path() / "cameras.txt");
  const Error e = error_of([&] { read_colmap_text(dir.path().string()); });
  EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  EXPECT_EQ(fs::path(e.where().file), dir.path() / "images.txt") << e.what();
  EXPECT_NE(e.message().find("missing"), std::string::npos) << e.what();
}

TEST(ColmapText, MissingModelAndMissingFolder) {
  test::TempDir dir;
  Error e = error_of([&] { read_colmap_text(dir.path().string()); });
  EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  EXPECT_NE(std::string(e.what()).find("cameras.txt"), std::string::npos) << e.what();
  e = error_of([&] { read_colmap_text(dir.file("no_such_folder")); });
  EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  EXPECT_NE(e.message().find("not a folder"), std::string::npos) << e.what();
}

// ---- malformed text: each names the file, the line and what was expected -----------------------

struct Malformed {
  const char* what;
  const char* cameras;
  const char* images;
  bool in_images;          ///< the error is in images.txt (else cameras.txt)
  std::int64_t line;
  const char* must_say;    ///< a phrase of the message
};

const char* const kOneCamera = "# header\n1 PINHOLE 640 480 500 500 320 240\n";
const char* const kOneImage = "1 1 0 0 0 0 0 0 1 a.jpg\n\n";

const Malformed kMalformed[] = {
    {"too few parameters", "# c\n\n2 PINHOLE 640 480 500 320 240\n", kOneImage, false, 3, "PINHOLE has 4 parameters"},
    {"too many parameters", "1 SIMPLE_RADIAL 64 48 50 32 24 0.1 0.2\n", kOneImage, false, 1,
     "SIMPLE_RADIAL has 4 parameters (f, cx, cy, k); got 5"},
    {"unknown model", "1 PINHOLE 640 480 500 500 320 240\n2 FOO 640 480 1 2 3\n", kOneImage, false, 2,
     "'FOO' is unknown"},
    {"unsupported model", "1 OPENCV_FISHEYE 640 480 1 1 1 1 0 0 0 0\n", kOneImage, false, 1,
     "'OPENCV_FISHEYE' is not supported"},
    {"non-numeric parameter", "1 PINHOLE 640 480 500 abc 320 240\n", kOneImage, false, 1, "'abc' is not a number"},
    {"NaN parameter", "1 PINHOLE 640 480 500 500 nan 240\n", kOneImage, false, 1, "NaN or infinite"},
    {"zero width", "1 PINHOLE 0 480 500 500 320 240\n", kOneImage, false, 1, "image size 0x480 is out of range"},
    {"negative focal length", "1 SIMPLE_PINHOLE 640 480 -5 320 240\n", kOneImage, false, 1,
     "expected positive values"},
    {"duplicate camera id", "1 SIMPLE_PINHOLE 640 480 5 320 240\n1 SIMPLE_PINHOLE 640 480 5 320 240\n", kOneImage,
     false, 2, "appears twice"},
    {"camera line too short", "1 PINHOLE 640\n", kOneImage, false, 1, "expected CAMERA_ID MODEL WIDTH HEIGHT"},
    {"unknown camera id", kOneCamera, "# h\n1 1 0 0 0 0 0 0 1 a.jpg\n\n2 1 0 0 0 0 0 0 7 b.jpg\n\n", true, 4,
     "CAMERA_ID 7 is not in"},
    {"image line too short", kOneCamera, "1 1 0 0 0 0 0 0 1\n\n", true, 1, "(10 fields); got 9"},
    {"non-numeric quaternion", kOneCamera, "1 one 0 0 0 0 0 0 1 a.jpg\n\n", true, 1, "QW = 'one' is not a number"},
    {"NaN translation", kOneCamera, "1 1 0 0 0 0 NaN 0 1 a.jpg\n\n", true, 1, "TY = 'NaN' is NaN or infinite"},
    {"zero quaternion", kOneCamera, "1 0 0 0 0 0 0 0 1 a.jpg\n\n", true, 1, "quaternion QW QX QY QZ is zero"},
    {"duplicate image id", kOneCamera, "1 1 0 0 0 0 0 0 1 a.jpg\n\n1 1 0 0 0 0 0 0 1 b.jpg\n\n", true, 3,
     "IMAGE_ID 1 appears twice"},
    {"negative image id", kOneCamera, "-1 1 0 0 0 0 0 0 1 a.jpg\n\n", true, 1, "IMAGE_ID = '-1'"},
    {"points lines dropped", kOneCamera, "1 1 0 0 0 0 0 0 1 a.jpg\n2 1 0 0 0 0 0 0 1 b.jpg\n", true, 2,
     "expected the 2D points line of image 1"},
    // Issue 10 item 12: these exited 2 (a usage error) without file or line.
    {"tiny quaternion", kOneCamera, "# h\n1 1e-200 0 0 1e-200 0 0 0 1 a.jpg\n\n", true, 2,
     "quaternion QW QX QY QZ has norm 1.41421e-200; expected a unit quaternion"},
    {"huge quaternion", kOneCamera, "1 1e200 1e200 0 0 0 0 0 1 a.jpg\n\n", true, 1, "has norm 1.41421e+200"},
    {"model with no images", kOneCamera, "# images registered: 0\n", true, -1, "lists no images"},
};

TEST(ColmapText, MalformedFilesNameFileLineAndExpectation) {
  for (const Malformed& m : kMalformed) {
    const Error e = error_of([&] { parse_colmap_text(m.cameras, m.images, "cams.txt", "imgs.txt"); });
    EXPECT_EQ(e.kind(), ErrorKind::bad_input) << m.what;
    EXPECT_EQ(e.where().file, m.in_images ? "imgs.txt" : "cams.txt") << m.what << ": " << e.what();
    EXPECT_EQ(e.where().line, m.line) << m.what << ": " << e.what();
    EXPECT_NE(e.message().find(m.must_say), std::string::npos) << m.what << ": " << e.what();
  }
}

TEST(ColmapText, MalformedFileOnDiskNamesItsPath) {
  test::TempDir dir;
  test::write_text(dir.file("cameras.txt"), "1 PINHOLE 640 480 500 500 320\n");
  test::write_text(dir.file("images.txt"), kOneImage);
  const Error e = error_of([&] { read_colmap_text(dir.path().string()); });
  EXPECT_EQ(fs::path(e.where().file), dir.path() / "cameras.txt");
  EXPECT_EQ(e.where().line, 1);
  EXPECT_NE(std::string(e.what()).find("cameras.txt:1: "), std::string::npos) << e.what();
}

TEST(ColmapText, CrLfLineEndsAndScaledQuaternions) {
  // A quaternion scaled by 1e5 is the same rotation, normalised without overflow.
  const ColmapModel scaled = parse_colmap_text("1 SIMPLE_PINHOLE 64 48 50 32 24\n", "1 0 1e5 0 0 0 0 2 1 a.jpg\n\n", "c", "i");
  EXPECT_NEAR(scaled.images[0].camera.world_to_camera[5], -1, 1e-15);  // half turn about x
  EXPECT_NEAR(scaled.images[0].camera.world_to_camera[0], 1, 1e-15);
  const ColmapModel m = parse_colmap_text("1 SIMPLE_PINHOLE 64 48 50 32 24\r\n", "1 1 0 0 0 0 0 2 1 a b.jpg\r\n\r\n",
                                          "c", "i");
  ASSERT_EQ(m.images.size(), 1u);
  EXPECT_EQ(m.images[0].name, "a b.jpg");
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// ---- binary models (issue 9): fixtures made by COLMAP 3.8's own model_converter ---------------------
//
// tests/corpus/colmap/binary_model was written by `colmap model_converter --output_type BIN` from a
// text model, and text_model by converting that binary model back to text: the same reconstruction
// in both forms, as the real tool writes them.

std::string binary_dir() { return test::corpus_path("colmap/binary_model"); }
std::string text_dir() { return test::corpus_path("colmap/text_model"); }

TEST(ColmapBinary, ReadsTheSameCamerasAsTheTextModel) {
  const ColmapModel binary = read_colmap_binary(binary_dir());
  const ColmapModel text = read_colmap_text(text_dir());
  EXPECT_TRUE(binary.binary);
  EXPECT_FALSE(text.binary);
  ASSERT_EQ(binary.images.size(), 5u);
  ASSERT_EQ(text.images.size(), binary.images.size());
  for (std::size_t i = 0; i < binary.images.size(); ++i) {
    const ColmapImage& b = binary.images[i];
    const ColmapImage* t = nullptr;
    for (const ColmapImage& candidate : text.images)
      if (candidate.image_id == b.image_id) t = &candidate;
    ASSERT_NE(t, nullptr) << b.image_id;
    EXPECT_EQ(b.name, t->name);
    EXPECT_EQ(b.camera_id, t->camera_id);
    EXPECT_EQ(b.model, t->model);
    EXPECT_EQ(b.camera.width, t->camera.width);
    EXPECT_EQ(b.camera.fx, t->camera.fx);
    EXPECT_EQ(b.camera.cy, t->camera.cy);
    EXPECT_EQ(b.camera.distortion.k1, t->camera.distortion.k1);
    // The text holds 17 significant digits: the same doubles, up to the last bit of the rotation.
    for (std::size_t k = 0; k < 16; ++k) EXPECT_NEAR(b.camera.world_to_camera[k], t->camera.world_to_camera[k], 1e-15);
  }
  EXPECT_EQ(read_colmap_model(binary_dir()).images.size(), 5u);
  EXPECT_TRUE(read_colmap_model(binary_dir()).binary);
  EXPECT_FALSE(read_colmap_model(text_dir()).binary);
}

TEST(ColmapBinary, ProjectsAsComputedByHand) {
  const ColmapModel model = read_colmap_binary(binary_dir());
  // Image 2: a quarter turn about y, q = (cos 45, 0, sin 45, 0): R = [[0,0,1],[0,1,0],[-1,0,0]],
  // t = (0, 0, 3); camera 2 PINHOLE 800x600, fx 700, fy 710, cx 401.5, cy 299.5. World (-1, 0.2,
  // 0.5): R p = (0.5, 0.2, 1), + t = (0.5, 0.2, 4): u = 700 * 0.125 + 401.5 = 489,
  // v = 710 * 0.05 + 299.5 = 335.
  const ColmapImage& quarter = image_named(model, "quarter_turn_y.jpg");
  EXPECT_EQ(quarter.model, "PINHOLE");
  const ImagePoint p = project(quarter.camera, {-1, 0.2, 0.5});
  EXPECT_NEAR(p.u, 489, 1e-9);
  EXPECT_NEAR(p.v, 335, 1e-9);
  EXPECT_NEAR(p.depth, 4, 1e-12);
  // Image 10 shares camera 1 (SIMPLE_PINHOLE 640x480, f 500, cx 320, cy 240), identity rotation,
  // t = (0, 0, 1): world (0.2, -0.1, 1) is at (0.2, -0.1, 2): u = 500 * 0.1 + 320 = 370, v = 215.
  const ImagePoint q = project(image_named(model, "shares_camera_1.jpg").camera, {0.2, -0.1, 1});
  EXPECT_NEAR(q.u, 370, 1e-9);
  EXPECT_NEAR(q.v, 215, 1e-9);
  // A name with a folder part is kept as it is.
  EXPECT_EQ(image_named(model, "sub/image_4.jpg").model, "RADIAL");
}

TEST(ColmapBinary, PointsOfBothFormsAgree) {
  const PointCloud binary = read_colmap_points(binary_dir());
  const PointCloud text = read_colmap_points(text_dir());
  ASSERT_EQ(binary.size(), 3u);
  ASSERT_EQ(text.size(), 3u);
  ASSERT_EQ(binary.extra.size(), 3u);
  EXPECT_EQ(binary.extra[0].name, "point3d_id");
  EXPECT_EQ(binary.extra[1].name, "error");
  EXPECT_EQ(binary.extra[2].name, "track_length");
  // COLMAP writes the two files in different orders: compare point by POINT3D_ID.
  for (std::size_t i = 0; i < 3; ++i) {
    std::size_t j = 0;
    while (j < 3 && text.extra[0].values[j] != binary.extra[0].values[i]) ++j;
    ASSERT_LT(j, 3u);
    EXPECT_EQ(binary.positions[i], text.positions[j]);
    EXPECT_EQ(binary.colors[i], text.colors[j]);
    for (std::size_t k = 1; k < 3; ++k) EXPECT_EQ(binary.extra[k].values[i], text.extra[k].values[j]);
  }
  // Point 7 as points3D.txt gives it: 0.5 -0.25 4, colour 255 128 0, error 0.75, one observation.
  std::size_t seven = 0;
  while (binary.extra[0].values[seven] != 7) ++seven;
  EXPECT_EQ(binary.positions[seven], (Vec3f{0.5f, -0.25f, 4}));
  EXPECT_EQ(binary.colors[seven], (Rgb8{255, 128, 0}));
  EXPECT_EQ(binary.extra[1].values[seven], 0.75);
  EXPECT_EQ(binary.extra[2].values[seven], 1);
}

std::vector<std::byte> file_bytes(const std::string& path) { return read_file_bytes(path); }

TEST(ColmapBinary, EveryTruncationIsAnErrorNeverACrash) {
  const std::vector<std::byte> cameras = file_bytes(binary_dir() + "/cameras.bin");
  const std::vector<std::byte> images = file_bytes(binary_dir() + "/images.bin");
  for (std::size_t cut = 0; cut < cameras.size(); ++cut) {
    const Error e = error_of([&] { parse_colmap_binary(std::span(cameras.data(), cut), images, "c.bin", "i.bin"); });
    EXPECT_EQ(e.kind(), ErrorKind::bad_input) << cut;
    EXPECT_EQ(e.where().file, "c.bin") << cut;
    EXPECT_GE(e.where().byte_offset, 0) << cut;
  }
  for (std::size_t cut = 0; cut < images.size(); ++cut) {
    const Error e = error_of([&] { parse_colmap_binary(cameras, std::span(images.data(), cut), "c.bin", "i.bin"); });
    EXPECT_EQ(e.kind(), ErrorKind::bad_input) << cut;
    EXPECT_EQ(e.where().file, "i.bin") << cut;
  }
  const std::vector<std::byte> points = file_bytes(binary_dir() + "/points3D.bin");
  for (std::size_t cut = 0; cut < points.size(); ++cut)
    EXPECT_THROW(parse_colmap_points_binary(std::span(points.data(), cut), "p.bin"), Error) << cut;
}

// Builds images.bin bytes for one image of camera 1 with the given quaternion.
std::vector<std::byte> one_image(std::array<double, 4> q, std::uint64_t count = 1, const char* name = "a.jpg") {
  std::vector<std::byte> out;
  auto put = [&](const auto& v) {
    const auto* p = reinterpret_cast<const std::byte*>(&v);
    out.insert(out.end(), p, p + sizeof v);
  };
  put(count);
  if (count == 0) return out;
  put(std::uint32_t{1});
  for (double v : q) put(v);
  for (double v : {0.0, 0.0, 1.0}) put(v);
  put(std::uint32_t{1});
  for (const char* c = name; *c; ++c) put(*c);
  put('\0');
  put(std::uint64_t{0});
  return out;
}

TEST(ColmapBinary, BadValuesNameTheFileTheImageAndTheByte) {
  const std::vector<std::byte> cameras = file_bytes(binary_dir() + "/cameras.bin");
  const auto parse = [&](const std::vector<std::byte>& images) {
    return error_of([&] { parse_colmap_binary(cameras, images, "c.bin", "i.bin"); });
  };
  ASSERT_EQ(parse_colmap_binary(cameras, one_image({1, 0, 0, 0}), "c.bin", "i.bin").images.size(), 1u);
  Error e = parse(one_image({1e-200, 0, 0, 1e-200}));
  EXPECT_EQ(e.where().element_name, "image");
  EXPECT_EQ(e.where().element, 0);
  EXPECT_EQ(e.where().byte_offset, 12);  // the quaternion, after the count and IMAGE_ID
  EXPECT_NE(e.message().find("norm 1.41421e-200"), std::string::npos) << e.what();
  EXPECT_NE(parse(one_image({0, 0, 0, 0})).message().find("is zero"), std::string::npos);
  EXPECT_NE(parse(one_image({1, 0, 0, 0}, 0)).message().find("lists no images"), std::string::npos);
  EXPECT_NE(parse(one_image({1, 0, 0, 0}, 1000000000000)).message().find("a count the file can hold"), std::string::npos);
  std::vector<std::byte> trailing = one_image({1, 0, 0, 0});
  trailing.push_back(std::byte{7});
  EXPECT_NE(parse(trailing).message().find("1 bytes after the last record"), std::string::npos);
  std::vector<std::byte> no_nul = one_image({1, 0, 0, 0}, 1, "a_long_enough_name.jpg");
  no_nul.resize(no_nul.size() - 9);  // drops the NUL and the point count
  EXPECT_NE(parse(no_nul).message().find("no terminating NUL"), std::string::npos);
  // An unsupported model id: 5 is OPENCV_FISHEYE.
  std::vector<std::byte> fisheye = cameras;
  const std::int32_t id = 5;
  std::memcpy(fisheye.data() + 12, &id, 4);  // the first camera's model id
  const Error model = error_of([&] { parse_colmap_binary(fisheye, one_image({1, 0, 0, 0}), "c.bin", "i.bin"); });
  EXPECT_NE(model.message().find("model id 5 is not supported"), std::string::npos) << model.what();
  EXPECT_EQ(model.where().element, 0);
}

}  // namespace
}  // namespace pointvis
