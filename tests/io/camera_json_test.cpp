#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pointvis/camera.h"
#include "pointvis/camera_io.h"
#include "io/json_fields.h"
#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

std::string error_of(const std::string& json) {
  try {
    camera_from_json(json, "cam.json");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << json;
  return {};
}

TEST(CameraJson, LookAtFormMatchesMakeLookAt) {
  Camera c = camera_from_json(
      R"({"width":64,"height":48,"eye":[0,0,3],"target":[0,0,0],"up":[0,1,0],"fov_y_deg":40,"comment":"ignored","name":"front"})");
  LookAt la;
  la.eye = {0, 0, 3};
  la.width = 64;
  la.height = 48;
  la.fov_y_deg = 40;
  Camera d = make_look_at_camera(la);
  EXPECT_EQ(c.width, 64);
  EXPECT_EQ(c.height, 48);
  EXPECT_DOUBLE_EQ(c.fy, d.fy);
  EXPECT_EQ(c.world_to_camera, d.world_to_camera);
}

TEST(CameraJson, UpAndFovDefault) {
  Camera c = camera_from_json(R"({"width":10,"height":10,"eye":[0,0,3],"target":[0,0,0]})");
  EXPECT_NEAR(c.fy, 5 / std::tan(20 * 3.14159265358979323846 / 180), 1e-9);
}

TEST(CameraJson, IntrinsicsFormRoundTrips) {
  const std::string text =
      R"({"width":640,"height":480,"fx":500,"fy":510,"cx":320.5,"cy":240,"world_to_camera":[1,0,0,0.5, 0,1,0,-1, 0,0,1,2, 0,0,0,1]})";
  Camera c = camera_from_json(text);
  EXPECT_DOUBLE_EQ(c.fy, 510);
  EXPECT_DOUBLE_EQ(c.world_to_camera[3], 0.5);
  Camera again = camera_from_json(camera_to_json(c));
  EXPECT_EQ(again.world_to_camera, c.world_to_camera);
  EXPECT_EQ(again.fx, c.fx);
  EXPECT_EQ(again.cx, c.cx);
  EXPECT_EQ(again.width, c.width);
}

TEST(CameraJson, ErrorsNameTheKey) {
  EXPECT_NE(error_of(R"({"height":10,"eye":[0,0,3],"target":[0,0,0]})").find("\"width\""), std::string::npos);
  EXPECT_NE(error_of(R"({"width":10,"height":10,"target":[0,0,0]})").find("\"eye\""), std::string::npos);
  EXPECT_NE(error_of(R"({"width":10,"height":10,"eye":[0,0],"target":[0,0,0]})").find("\"eye\""), std::string::npos);
  EXPECT_NE(error_of(R"({"width":10,"height":10,"eye":[0,0,3],"target":[0,0,0],"fx":5})").find("contradictory"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"width":10,"height":10,"fx":5,"fy":5,"cx":5,"cy":5})").find("\"world_to_camera\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"width":"10","height":10,"eye":[0,0,3],"target":[0,0,0]})").find("\"width\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"width":0,"height":10,"eye":[0,0,3],"target":[0,0,0]})").find("out of range"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"width":10,"height":10,"eye":[0,0,0],"target":[0,0,0]})").find("eye == target"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"width":10,)").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_of(R"([1,2])").find("camera"), std::string::npos);
}

TEST(CameraJson, ListFilesNameTheBadEntry) {
  test::TempDir dir;
  const std::string path = dir.file("cams.json");
  test::write_text(path, R"([{"width":8,"height":8,"eye":[0,0,3],"target":[0,0,0]},
                             {"width":8,"height":8,"eye":[0,0,3]}])");
  try {
    read_cameras_json(path);
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("camera 1"), std::string::npos) << m;
    EXPECT_NE(m.find("\"target\""), std::string::npos) << m;
  }
  test::write_text(path, R"([{"width":8,"height":8,"eye":[0,0,3],"target":[0,0,0]},
                             {"width":9,"height":8,"eye":[0,1,3],"target":[0,0,0]}])");
  auto cams = read_cameras_json(path);
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[1].width, 9);
  EXPECT_THROW(read_camera_json(path), Error);  // two cameras where one is expected
  EXPECT_THROW(read_camera_json(dir.file("missing.json")), Error);
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

TEST(CameraJson, OrthographicAndDistortionRoundTrip) {
  Camera o = camera_from_json(
      R"({"width":32,"height":16,"eye":[0,0,3],"target":[0,0,0],"projection":"orthographic","ortho_height":4})");
  EXPECT_EQ(o.projection, Projection::orthographic);
  EXPECT_DOUBLE_EQ(o.fy, 4.0);
  Camera o2 = camera_from_json(camera_to_json(o));
  EXPECT_EQ(o2.projection, Projection::orthographic);
  EXPECT_EQ(o2.world_to_camera, o.world_to_camera);
  Camera d = camera_from_json(
      R"({"width":64,"height":64,"fx":50,"fy":50,"cx":32,"cy":32,"world_to_camera":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1],
          "distortion":{"k1":-0.1,"p2":0.001}})");
  EXPECT_DOUBLE_EQ(d.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(d.distortion.p2, 0.001);
  EXPECT_DOUBLE_EQ(d.distortion.k2, 0);
  Camera d2 = camera_from_json(camera_to_json(d));
  EXPECT_DOUBLE_EQ(d2.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(d2.distortion.p2, 0.001);
  EXPECT_THROW(camera_from_json(R"({"width":8,"height":8,"eye":[0,0,3],"target":[0,0,0],"projection":"orthographic"})"),
               Error);
  EXPECT_THROW(camera_from_json(R"({"width":8,"height":8,"eye":[0,0,3],"target":[0,0,0],"projection":"fisheye"})"),
               Error);
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// Issue 9: an unknown or misspelled key used to be ignored (the default 40 degrees was used).
TEST(CameraJson, UnknownKeysAreErrorsSuggestingTheNearestKey) {
  const std::string look_at = R"("width":64,"height":48,"eye":[0,0,3],"target":[0,0,0])";
  const std::string fov = error_of("{" + look_at + R"(,"fov":60})");
  EXPECT_NE(fov.find("cam.json"), std::string::npos) << fov;
  EXPECT_NE(fov.find("unknown key \"fov\"; did you mean \"fov_y_deg\"?"), std::string::npos) << fov;
  const std::string fovy = error_of("{" + look_at + R"(,"fovy":60})");
  EXPECT_NE(fovy.find("unknown key \"fovy\"; did you mean \"fov_y_deg\"?"), std::string::npos) << fovy;
  const std::string widht = error_of(R"({"widht":64,"height":48,"eye":[0,0,3],"target":[0,0,0]})");
  EXPECT_NE(widht.find("did you mean \"width\"?"), std::string::npos) << widht;
  const std::string foo = error_of("{" + look_at + R"(,"foo":1})");
  EXPECT_NE(foo.find("unknown key \"foo\""), std::string::npos) << foo;
  EXPECT_NE(foo.find("known keys: width, height"), std::string::npos) << foo;
  const std::string distortion = error_of(
      R"({"width":8,"height":8,"fx":5,"fy":5,"cx":4,"cy":4,"world_to_camera":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1],
          "distortion":{"k4":0.1}})");
  EXPECT_NE(distortion.find("unknown key \"k4\""), std::string::npos) << distortion;
}

TEST(CameraJson, SuggestionsComeOnlyWhenNear) {
  constexpr std::string_view kValid[] = {"width", "height", "fov_y_deg", "fx", "fy", "eye", "target"};
  EXPECT_EQ(json_fields::nearest_name("fovy", kValid), "fov_y_deg");
  EXPECT_EQ(json_fields::nearest_name("heigth", kValid), "height");
  EXPECT_EQ(json_fields::nearest_name("eyes", kValid), "eye");
  EXPECT_EQ(json_fields::nearest_name("zebra", kValid), "");
}

// Issue 10 item 7: "ortho_height": 0 silently gave a perspective camera.
TEST(CameraJson, OrthoHeightZeroIsAnError) {
  const std::string m =
      error_of(R"({"width":8,"height":8,"eye":[0,0,3],"target":[0,0,0],"projection":"orthographic","ortho_height":0})");
  EXPECT_NE(m.find("\"ortho_height\" = 0; expected a positive number"), std::string::npos) << m;
  EXPECT_NE(error_of(R"({"width":8,"height":8,"eye":[0,0,3],"target":[0,0,0],"projection":"orthographic",
                        "ortho_height":-2})").find("ortho_height"), std::string::npos);
}

// Issue 10 item 12: "width": 1e400 gave exit 1 with nlohmann's raw message and no file name.
TEST(CameraJson, OverflowingNumberIsBadInputNamingTheFile) {
  test::TempDir dir;
  const std::string path = dir.file("wide.json");
  test::write_text(path, R"({"width":1e400,"height":48,"eye":[0,0,3],"target":[0,0,0]})");
  try {
    read_cameras_json(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
    // Readable: what was wrong, without nlohmann's internal exception tag.
    EXPECT_EQ(std::string(e.what()).find("json.exception"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1e400"), std::string::npos) << e.what();
  }
}

// Issue 10 item 8: 70,000 nested lists crashed the CLI and Python (stack overflow in dump()).
TEST(CameraJson, DeepNestingIsAnErrorFoundWhileParsing) {
  test::TempDir dir;
  const std::string path = dir.file("deep.json");
  test::write_text(path, std::string(70000, '[') + std::string(70000, ']'));
  try {
    read_cameras_json(path);
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("nested more than 64 levels"), std::string::npos) << m;
    EXPECT_LT(m.size(), 300u);
  }
  // Deep inside a key, and objects as well as lists.
  std::string objects;
  for (int i = 0; i < 70000; ++i) objects += "{\"a\":";
  objects += "1" + std::string(70000, '}');
  EXPECT_NE(error_of(objects).find("nested more than 64"), std::string::npos);
  // Messages describe values instead of dumping them.
  const std::string big_value = error_of(R"({"width":8,"height":8,"eye":")" + std::string(5000, 'x') + R"(","target":[0,0,0]})");
  EXPECT_LT(big_value.size(), 300u) << big_value;
}

// Issue 10 item 12: an eye at +-1e308 exited 2 without the file; numbers in messages as %g.
TEST(CameraJson, HugeEyeIsBadInputWithAReadableNumber) {
  const std::string m = error_of(R"({"width":8,"height":8,"eye":[1e308,1e308,1e308],"target":[0,0,0]})");
  EXPECT_NE(m.find("cam.json"), std::string::npos) << m;
  EXPECT_NE(m.find("1e+308"), std::string::npos) << m;
  EXPECT_NE(error_of(R"({"width":8,"height":8,"eye":[-1e308,0,0],"target":[1e308,0,0]})").find("too far out"),
            std::string::npos);
  // Far out but inside the range: still a valid camera, its direction computed without overflow.
  const Camera far = camera_from_json(R"({"width":8,"height":8,"eye":[1e20,0,0],"target":[0,0,0],"up":[0,0,1]})");
  EXPECT_NEAR(view_direction(far).x, -1, 1e-12);
}

// Camera JSON with K, a 3x4 [R|t], and camera-to-world poses in either convention, checked against
// projections by hand.
TEST(CameraJson, KMatrixAndThreeByFourPose) {
  // K: fx 100, fy 120, cx 32, cy 24; [R|t]: identity rotation, t = (0.5, -1, 4).
  const Camera c = camera_from_json(
      R"({"width":64,"height":48,"K":[[100,0,32],[0,120,24],[0,0,1]],"world_to_camera":[[1,0,0,0.5],[0,1,0,-1],[0,0,1,4]]})");
  // World (0.5, 1, 0) -> camera (1, 0, 4): u = 100 * 1/4 + 32 = 57, v = 120 * 0 + 24 = 24.
  const ImagePoint p = project(c, {0.5, 1, 0});
  EXPECT_NEAR(p.u, 57, 1e-12);
  EXPECT_NEAR(p.v, 24, 1e-12);
  EXPECT_NEAR(p.depth, 4, 1e-12);
  EXPECT_NE(error_of(R"({"width":64,"height":48,"K":[[100,1,32],[0,120,24],[0,0,1]],"world_to_camera":[1,0,0,0,0,1,0,0,0,0,1,0]})")
                .find("skew"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"width":64,"height":48,"K":[100,0,32,0,120,24,0,0,1],"fx":100,"world_to_camera":[1,0,0,0,0,1,0,0,0,0,1,0]})")
                .find("contradictory"),
            std::string::npos);
}

TEST(CameraJson, CameraToWorldNeedsAConventionAndFollowsIt) {
  // A camera at (0, 0, 5). OpenGL: it looks along its -z; with identity rotation that is world -z,
  // towards the origin, and its +y (up) is world +y. So world (1, 1, 0), 5 in front, is at camera
  // OpenCV (1, -1, 5): u = 50 * 1/5 + 32 = 42, v = 50 * (-1)/5 + 32 = 22.
  const std::string head = R"({"width":64,"height":64,"fx":50,"fy":50,"cx":32,"cy":32,)";
  const Camera gl = camera_from_json(head + R"("camera_to_world":[1,0,0,0, 0,1,0,0, 0,0,1,5, 0,0,0,1],"convention":"opengl"})");
  const ImagePoint a = project(gl, {1, 1, 0});
  EXPECT_NEAR(a.u, 42, 1e-12);
  EXPECT_NEAR(a.v, 22, 1e-12);
  EXPECT_NEAR(a.depth, 5, 1e-12);
  // OpenCV: the same matrix puts the camera at (0, 0, 5) looking along world +z, away from the
  // origin; world (1, 1, 10) is at camera (1, 1, 5): u = 42, v = 42.
  const Camera cv = camera_from_json(head + R"("camera_to_world":[1,0,0,0, 0,1,0,0, 0,0,1,5, 0,0,0,1],"convention":"opencv"})");
  const ImagePoint b = project(cv, {1, 1, 10});
  EXPECT_NEAR(b.u, 42, 1e-12);
  EXPECT_NEAR(b.v, 42, 1e-12);
  EXPECT_LT(project(cv, {0, 0, 0}).depth, 0);  // the origin is behind it
  // world_to_camera in OpenGL axes: the inverse of the first pose, negated rows y and z applied.
  const Camera gl_w2c = camera_from_json(head + R"("world_to_camera":[1,0,0,0, 0,1,0,0, 0,0,1,-5],"convention":"opengl"})");
  for (std::size_t i = 0; i < 16; ++i) EXPECT_NEAR(gl_w2c.world_to_camera[i], gl.world_to_camera[i], 1e-12) << i;
  EXPECT_NE(error_of(head + R"("camera_to_world":[1,0,0,0, 0,1,0,0, 0,0,1,5, 0,0,0,1]})").find("needs \"convention\""),
            std::string::npos);
  EXPECT_NE(error_of(head + R"("camera_to_world":[1,0,0,0, 0,1,0,0, 0,0,1,5],"convention":"vulkan"})").find("opencv"),
            std::string::npos);
}

// Issue 11: real trajectories have rotation blocks off orthonormal by 1-2e-4; they were refused.
TEST(CameraJson, NearlyOrthonormalRotationsAreRepairedWithANote) {
  test::TempDir dir;
  const std::string path = dir.file("cams.json");
  // Row 2 scaled by 1.0000567: row 2 . row 2 = 1.00011346, the figure of issue 11.
  test::write_text(path, R"([{"width":64,"height":64,"fx":50,"fy":50,"cx":32,"cy":32,
      "world_to_camera":[1,0,0,0, 0,1,0,0, 0,0,1.0000567,2, 0,0,0,1],"name":"frame 7"}])");
  const CameraSet set = read_camera_json_set(path);
  ASSERT_EQ(set.cameras.size(), 1u);
  EXPECT_EQ(set.cameras[0].name, "frame 7");
  EXPECT_NEAR(set.cameras[0].camera.world_to_camera[10], 1, 1e-15);  // the nearest rotation
  ASSERT_EQ(set.notes.size(), 1u);
  EXPECT_NE(set.notes[0].find(path + ": camera 0"), std::string::npos) << set.notes[0];
  EXPECT_NE(set.notes[0].find("off orthonormal by 0.000113"), std::string::npos) << set.notes[0];
  // Clearly not a rotation: a scale of 1.1, a shear, a mirror.
  const std::string head = R"({"width":64,"height":64,"fx":50,"fy":50,"cx":32,"cy":32,"world_to_camera":)";
  EXPECT_NE(error_of(head + "[1.1,0,0,0, 0,1,0,0, 0,0,1,2]}").find("not a rotation"), std::string::npos);
  EXPECT_NE(error_of(head + "[1,0.3,0,0, 0,1,0,0, 0,0,1,2]}").find("not a rotation"), std::string::npos);
  EXPECT_NE(error_of(head + "[-1,0,0,0, 0,1,0,0, 0,0,1,2]}").find("reflection"), std::string::npos);
}

}  // namespace
}  // namespace pointvis
