// `pointvis visible --sensors` and `pointvis normals --sensors`: a scan without normals, its
// estimated normals turned toward the sensor that measured each point (ViewOrientation::
// toward_sensors, orient_toward_sensors) instead of voted per view or by one rule.
// The scene is known by construction: two sheets in the plane z = 0, one scanned from above and
// one from below. A scan holds only the side its sensor saw, so a camera above sees the first
// sheet's points and not the second's, whose measured side is its underside.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "pointvis/camera_io.h"
#include "pointvis/pipeline.h"
#include "pointvis/pointvis.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

// Sheet A (x in [0, 1]) measured by sensor `id_a` above it, sheet B (x in [1.5, 2.5]) by sensor
// `id_b` below it; jittered grids, no normals; `ids` adds the 'sensor' property.
PointCloud two_sheets(bool ids, double id_a = 0, double id_b = 1) {
  PointCloud c;
  std::mt19937_64 random(7);
  std::uniform_real_distribution<float> jitter(-0.004f, 0.004f);
  ScalarAttribute sensor{"sensor", ScalarType::uint16, {}};
  for (int sheet = 0; sheet < 2; ++sheet)
    for (int i = 0; i < 60; ++i)
      for (int j = 0; j < 60; ++j) {
        const float x = (sheet == 0 ? 0.0f : 1.5f) + (static_cast<float>(i) + 0.5f) / 60 + jitter(random);
        const float y = (static_cast<float>(j) + 0.5f) / 60 + jitter(random);
        c.positions.push_back({x, y, 0});
        sensor.values.push_back(sheet == 0 ? id_a : id_b);
      }
  if (ids) c.extra.push_back(std::move(sensor));
  return c;
}

constexpr const char* kSensors = "[[0.5, 0.5, 2], [2, 0.5, -2]]";

struct Counts {
  std::size_t a = 0, b = 0;
};
Counts visible_per_sheet(const std::string& mask_path) {
  Counts n;
  std::size_t i = 0;
  for (char ch : test::read_text(mask_path)) {
    if (ch != '0' && ch != '1') continue;
    if (ch == '1') (i < 3600 ? n.a : n.b) += 1;
    ++i;
  }
  EXPECT_EQ(i, 7200u) << mask_path;
  return n;
}

Camera camera_above() { return test::look_at({1.25, 0.5, 4}, {1.25, 0.5, 0}, 256, 256); }

TEST(CliVisibleSensors, NormalsFacingTheirSensorsHideTheSheetScannedFromBelow) {
  test::TempDir dir;
  write_ply(dir.file("scan.ply"), two_sheets(true));
  test::write_text(dir.file("sensors.json"), kSensors);
  test::write_text(dir.file("cam.json"), camera_to_json(camera_above()));
  const std::string run = "visible " + shell_quote(dir.file("scan.ply")) + " --camera " + shell_quote(dir.file("cam.json"));
  std::string log;
  ASSERT_EQ(pointvis_cli(run + " --sensors " + shell_quote(dir.file("sensors.json")) + " --mask " +
                             shell_quote(dir.file("sensors.txt")) + " --stats " + shell_quote(dir.file("stats.json")),
                         &log),
            0)
      << log;
  EXPECT_NE(log.find("face the sensor"), std::string::npos) << log;
  EXPECT_NE(test::read_text(dir.file("stats.json")).find("\"sensors\""), std::string::npos);
  const Counts with = visible_per_sheet(dir.file("sensors.txt"));
  EXPECT_GE(with.a, 3564u);  // 99 % of the sheet seen from its measured side
  EXPECT_EQ(with.b, 0u);     // every point of the sheet seen from behind is a back point
  // Without the sensors, the votes of the one view turn both sheets to face it: they cannot know
  // which side of the second sheet was measured.
  ASSERT_EQ(pointvis_cli(run + " --mask " + shell_quote(dir.file("votes.txt")), &log), 0) << log;
  const Counts votes = visible_per_sheet(dir.file("votes.txt"));
  EXPECT_GE(votes.a, 3564u);
  EXPECT_GE(votes.b, 3564u);
}

TEST(CliVisibleSensors, ManyViewsAndSensorIdsThatAreNotListIndices) {
  test::TempDir dir;
  // Ids as a LAS file's point_source_id would give them.
  write_ply(dir.file("scan.ply"), two_sheets(true, 17, 3));
  test::write_text(dir.file("sensors.json"),
                   R"([{"id": 3, "position": [2, 0.5, -2]}, {"id": 17, "position": [0.5, 0.5, 2]}])");
  const Camera above = camera_above(), below = test::look_at({1.25, 0.5, -4}, {1.25, 0.5, 0}, 256, 256);
  std::string list = "[";
  list += camera_to_json(above);
  list += ",";
  list += camera_to_json(below);
  list += "]";
  test::write_text(dir.file("cams.json"), list);
  std::string log;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("scan.ply")) + " --cameras " + shell_quote(dir.file("cams.json")) +
                             " --sensors " + shell_quote(dir.file("sensors.json")) + " --out-dir " +
                             shell_quote(dir.file("out")) + " --mask-format text -q",
                         &log),
            0)
      << log;
  const Counts from_above = visible_per_sheet(dir.file("out/view_0000.mask"));
  const Counts from_below = visible_per_sheet(dir.file("out/view_0001.mask"));
  EXPECT_GE(from_above.a, 3564u);
  EXPECT_EQ(from_above.b, 0u);
  EXPECT_EQ(from_below.a, 0u);
  EXPECT_GE(from_below.b, 3564u);
}

// A LAS file's point_source_id names the sensors without --sensor-property.
TEST(CliVisibleSensors, ALasFilesPointSourceIdIsTheDefaultProperty) {
  test::TempDir dir;
  PointCloud scan = two_sheets(true, 17, 3);
  scan.extra[0].name = "point_source_id";
  write_point_cloud(dir.file("scan.las"), scan);
  test::write_text(dir.file("sensors.json"),
                   R"([{"id": 17, "position": [0.5, 0.5, 2]}, {"id": 3, "position": [2, 0.5, -2]}])");
  test::write_text(dir.file("cam.json"), camera_to_json(camera_above()));
  std::string log;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("scan.las")) + " --camera " + shell_quote(dir.file("cam.json")) +
                             " --sensors " + shell_quote(dir.file("sensors.json")) + " --mask " + shell_quote(dir.file("m.txt")),
                         &log),
            0)
      << log;
  EXPECT_NE(log.find("'point_source_id'"), std::string::npos) << log;
  const Counts n = visible_per_sheet(dir.file("m.txt"));
  EXPECT_GE(n.a, 3564u);
  EXPECT_EQ(n.b, 0u);
}

TEST(CliVisibleSensors, OneSensorNeedsNoProperty) {
  test::TempDir dir;
  write_ply(dir.file("scan.ply"), two_sheets(false));
  test::write_text(dir.file("one.json"), "[[1.25, 0.5, -3]]");  // below both sheets
  test::write_text(dir.file("cam.json"), camera_to_json(camera_above()));
  std::string log;
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("scan.ply")) + " --camera " + shell_quote(dir.file("cam.json")) +
                             " --sensors " + shell_quote(dir.file("one.json")) + " --mask " + shell_quote(dir.file("m.txt")) + " -q",
                         &log),
            0)
      << log;
  const Counts n = visible_per_sheet(dir.file("m.txt"));
  EXPECT_EQ(n.a + n.b, 0u);  // both measured from below, seen from above
}

TEST(CliVisibleSensors, BadSensorsAreClearErrors) {
  test::TempDir dir;
  write_ply(dir.file("ids.ply"), two_sheets(true, 0, 5));
  write_ply(dir.file("bare.ply"), two_sheets(false));
  test::write_text(dir.file("two.json"), kSensors);
  test::write_text(dir.file("short.json"), "[[0, 0, 1], [1, 2]]");
  test::write_text(dir.file("twice.json"), R"([{"id": 4, "position": [0, 0, 1]}, {"id": 4, "position": [1, 0, 1]}])");
  test::write_text(dir.file("cam.json"), camera_to_json(camera_above()));
  const std::string cam = " --camera " + shell_quote(dir.file("cam.json")) + " --mask " + shell_quote(dir.file("m.txt"));
  const std::string ids = "visible " + shell_quote(dir.file("ids.ply")) + cam;
  std::string log;
  // Point 3600, the first of sheet B, names sensor 5 of a list with ids 0 and 1.
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("two.json")), &log), 3) << log;
  EXPECT_NE(log.find("point 3600"), std::string::npos) << log;
  EXPECT_NE(log.find("'sensor' is 5"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(dir.file("bare.ply")) + cam + " --sensors " + shell_quote(dir.file("two.json")), &log), 2)
      << log;
  EXPECT_NE(log.find("--sensor-property"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("two.json")) + " --sensor-property intensity", &log), 3) << log;
  EXPECT_NE(log.find("no per-point property 'intensity'"), std::string::npos) << log;
  EXPECT_NE(log.find("sensor"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("short.json")), &log), 3) << log;
  EXPECT_NE(log.find("sensor 1"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("twice.json")), &log), 3) << log;
  EXPECT_NE(log.find("id 4"), std::string::npos) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensor-property sensor", &log), 2) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("two.json")) + " --no-estimate-normals", &log), 2) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("two.json")) + " --stream", &log), 2) << log;
  EXPECT_EQ(pointvis_cli(ids + " --sensors " + shell_quote(dir.file("missing.json")), &log), 3) << log;
  // An output over the sensor list is refused, the list kept.
  EXPECT_EQ(pointvis_cli("visible " + shell_quote(dir.file("ids.ply")) + " --camera " + shell_quote(dir.file("cam.json")) +
                             " --sensors " + shell_quote(dir.file("two.json")) + " --mask " + shell_quote(dir.file("two.json")),
                         &log),
            2)
      << log;
  EXPECT_EQ(test::read_text(dir.file("two.json")), kSensors);
  // A cloud with normals of its own keeps them, and is told so.
  PointCloud with_normals = two_sheets(false);
  with_normals.normals.assign(with_normals.size(), Vec3f{0, 0, 1});
  write_ply(dir.file("normals.ply"), with_normals);
  ASSERT_EQ(pointvis_cli("visible " + shell_quote(dir.file("normals.ply")) + cam + " --sensors " + shell_quote(dir.file("two.json")), &log), 0)
      << log;
  EXPECT_NE(log.find("has normals of its own"), std::string::npos) << log;
}

TEST(CliNormalsSensors, EachNormalFacesItsPointsSensor) {
  test::TempDir dir;
  PointCloud scan = two_sheets(true, 17, 3);
  scan.extra[0].name = "point_source_id";
  scan.origin = {500000.0, 4000000.0, 100.0};  // a georeferenced LAS: the sensors are in world coordinates
  write_point_cloud(dir.file("scan.las"), scan);
  test::write_text(dir.file("sensors.json"), R"([{"id": 17, "position": [500000.5, 4000000.5, 102]},
                                                  {"id": 3, "position": [500002, 4000000.5, 98]}])");
  std::string log;
  ASSERT_EQ(pointvis_cli("normals " + shell_quote(dir.file("scan.las")) + " -o " + shell_quote(dir.file("n.ply")) +
                             " --sensors " + shell_quote(dir.file("sensors.json")),
                         &log),
            0)
      << log;
  EXPECT_NE(log.find("each facing its point's sensor (2 sensors of"), std::string::npos) << log;
  const PointCloud out = read_point_cloud(dir.file("n.ply"));
  ASSERT_EQ(out.size(), scan.size());
  ASSERT_TRUE(out.has_normals());
  std::size_t up = 0, down = 0;
  for (std::size_t i = 0; i < out.size(); ++i) (i < 3600 ? up : down) += (i < 3600 ? out.normals[i].z > 0.99f : out.normals[i].z < -0.99f);
  EXPECT_EQ(up, 3600u);
  EXPECT_EQ(down, 3600u);
  // --sensors orients on its own: not with --sensor, --camera or --orient; --sensor-property needs it.
  const std::string base = "normals " + shell_quote(dir.file("scan.las")) + " -o " + shell_quote(dir.file("m.ply"));
  EXPECT_EQ(pointvis_cli(base + " --sensors " + shell_quote(dir.file("sensors.json")) + " --orient none", &log), 2) << log;
  EXPECT_EQ(pointvis_cli(base + " --sensors " + shell_quote(dir.file("sensors.json")) + " --sensor 0,0,1", &log), 2) << log;
  EXPECT_EQ(pointvis_cli(base + " --sensor-property point_source_id", &log), 2) << log;
}

// The sensors are in world coordinates, as the cameras: a georeferenced cloud (its points relative
// to a large origin) gets the mask of the same scene at the origin.
TEST(VisibleMasksSensors, SensorsAreInWorldCoordinates) {
  const PointCloud local = two_sheets(false);
  const Vec3d origin{500000.0, 4000000.0, 120.0};
  std::vector<std::uint32_t> of_point(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) of_point[i] = i < 3600 ? 0 : 1;
  std::vector<std::uint8_t> masks[2];
  for (int k = 0; k < 2; ++k) {
    const Vec3d shift = k == 0 ? Vec3d{} : origin;
    const std::vector<Vec3d> sensors = {Vec3d{0.5, 0.5, 2} + shift, Vec3d{2, 0.5, -2} + shift};
    Camera camera = camera_above();
    camera = camera_relative_to(camera, -shift);  // the same camera, in world coordinates
    PointsView points = view(local);
    points.origin = shift;
    VisibleMasksSettings s;
    s.normals.orientation = ViewOrientation::toward_sensors;
    s.normals.sensor_positions = sensors;
    s.normals.sensor_of_point = of_point;
    const VisibleMasksResult r = compute_visible_masks(points, {&camera, 1}, s, [&](const VisibleView& v) {
      masks[k].assign(v.visible.begin(), v.visible.end());
    });
    r.rethrow_if_failed();
  }
  ASSERT_EQ(masks[0].size(), local.size());
  EXPECT_EQ(masks[0], masks[1]);
  std::size_t b = 0;
  for (std::size_t i = 3600; i < local.size(); ++i) b += masks[1][i];
  EXPECT_EQ(b, 0u);
}

}  // namespace
}  // namespace pointvis
