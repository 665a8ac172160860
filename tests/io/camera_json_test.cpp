#include <gtest/gtest.h>

#include "pointvis/camera.h"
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
      R"({"width":64,"height":48,"eye":[0,0,3],"target":[0,0,0],"up":[0,1,0],"fov_y_deg":40,"comment":"ignored"})");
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
