// The commands of issue 10, item 5, on a UTM-sized LAS file: the camera options, camera files and
// COLMAP models are world coordinates, the answers line up with the points, and every output keeps
// the file's world coordinates.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

constexpr Vec3d kOrigin{500000, 4000000, 0};

// A 10 m patch of ground at 100 m (0.25 m apart) and a ball of 2 m radius standing on it, with no
// normals, as a georeferenced scan comes: written as LAS, so read back relative to an origin.
std::string write_utm_las(const test::TempDir& dir) {
  PointCloud cloud = test::concat(test::grid_plane(0, 10, 0, 10, 100, 41, 41),
                                  test::random_sphere({5, 5, 103}, 2, 2000, 7));
  cloud.normals.clear();
  cloud.origin = kOrigin;
  const std::string path = dir.file("utm.las");
  write_point_cloud(path, cloud);
  return path;
}

std::size_t visible_in(const std::string& stats_path) {
  const nlohmann::json j = nlohmann::json::parse(test::read_text(stats_path));
  return j.at("stats").at("visible").get<std::size_t>();
}

TEST(GeoreferencedCli, VisibleWithWorldEyeAndTargetSeesThePoints) {
  const test::TempDir dir;
  const std::string las = write_utm_las(dir);
  const PointCloud cloud = read_point_cloud(las);
  ASSERT_NE(cloud.origin.x, 0) << "the LAS reader keeps large coordinates relative to an origin";
  std::string output;
  // The issue's command: straight down onto the ground from 30 m above it.
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(las) +
                             " --eye 500005,4000005,130 --target 500005,4000005,100 --stats " +
                             shell_quote(dir.file("down.json")),
                         &output),
            0)
      << output;
  const std::size_t down = visible_in(dir.file("down.json"));
  // The ball's upper half and the ground around it: a large part of the cloud, never 0.
  EXPECT_GT(down, cloud.size() / 3) << output;
  EXPECT_LT(down, cloud.size()) << "the ground under the ball and the ball's lower half are hidden";
  // --eye alone aims at the box centre, which is a world point too.
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(las) + " --eye 500005,3999980,115 --stats " +
                             shell_quote(dir.file("side.json")),
                         &output),
            0)
      << output;
  EXPECT_GT(visible_in(dir.file("side.json")), cloud.size() / 10) << output;
  // A camera file in world coordinates, and the same camera as a COLMAP model.
  test::write_text(dir.file("cam.json"),
                   R"({"width":256,"height":256,"eye":[500005,4000005,130],"target":[500005,4000005,100]})");
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(las) + " --camera " + shell_quote(dir.file("cam.json")) +
                             " --stats " + shell_quote(dir.file("file.json")),
                         &output),
            0)
      << output;
  EXPECT_GT(visible_in(dir.file("file.json")), cloud.size() / 3) << output;
  // COLMAP: world_to_camera of a camera at (500005, 4000005, 130) looking down -z (a half turn
  // about x: q = (0, 1, 0, 0)); t = -R c.
  std::filesystem::create_directories(dir.path() / "model");
  test::write_text(dir.file("model/cameras.txt"), "1 PINHOLE 256 256 200 200 128 128\n");
  test::write_text(dir.file("model/images.txt"), "1 0 1 0 0 -500005 4000005 130 1 down.png\n\n");
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(las) + " --colmap " + shell_quote(dir.file("model")) +
                             " --stats " + shell_quote(dir.file("colmap.json")),
                         &output),
            0)
      << output;
  const nlohmann::json colmap = nlohmann::json::parse(test::read_text(dir.file("colmap.json")));
  EXPECT_GT(colmap.at("views").at(0).at("visible").get<std::size_t>(), cloud.size() / 3) << output;
}

TEST(GeoreferencedCli, NormalsKeepWorldCoordinatesAndFaceAWorldSensor) {
  const test::TempDir dir;
  const std::string las = write_utm_las(dir);
  const PointCloud cloud = read_point_cloud(las);
  std::string output;
  // The sensor at the ball's centre: every normal of the ball must face it (inward).
  ASSERT_EQ(pointvis_cli("normals " + shell_quote(las) + " --sensor 500005,4000005,103 -o " +
                             shell_quote(dir.file("out.ply")),
                         &output),
            0)
      << output;
  const PointCloud out = read_point_cloud(dir.file("out.ply"));
  ASSERT_EQ(out.size(), cloud.size());
  ASSERT_TRUE(out.has_normals());
  std::size_t ball = 0, facing = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Vec3d want = cloud.origin + to_double(cloud.positions[i]);
    const Vec3d got = out.origin + to_double(out.positions[i]);
    ASSERT_LT(length(got - want), 1e-3) << "point " << i << " moved";
    if (std::abs(got.z - 100) < 0.01) continue;  // the ground
    ++ball;
    facing += dot(to_double(out.normals[i]), Vec3d{500005, 4000005, 103} - got) > 0;
  }
  EXPECT_GT(ball, 1900u);
  EXPECT_EQ(facing, ball);
  // LAS out keeps them too (the issue's `normals utm.las -o out.las`).
  ASSERT_EQ(pointvis_cli("normals " + shell_quote(las) + " -o " + shell_quote(dir.file("out.las")), &output), 0)
      << output;
  const PointCloud back = read_point_cloud(dir.file("out.las"));
  ASSERT_EQ(back.size(), cloud.size());
  const Vec3d first = back.origin + to_double(back.positions[0]);
  EXPECT_NEAR(first.x, 500000, 1e-3);
  EXPECT_NEAR(first.y, 4000000, 1e-3);
  EXPECT_NEAR(first.z, 100, 1e-3);
}

TEST(GeoreferencedCli, RenderFramesAndAimsAtTheCloud) {
  const test::TempDir dir;
  const std::string las = write_utm_las(dir);
  std::string output;
  for (const std::string& camera : {std::string(), std::string(" --eye 500005,4000005,130 --target 500005,4000005,100")}) {
    ASSERT_EQ(pointvis_cli("render " + shell_quote(las) + camera + " --size 64x64 -o " + shell_quote(dir.file("r.png")) +
                               " --stats " + shell_quote(dir.file("r.json")),
                           &output),
              0)
        << output;
    EXPECT_GT(visible_in(dir.file("r.json")), 100u) << camera << "\n" << output;
  }
}

}  // namespace
}  // namespace pointvis
