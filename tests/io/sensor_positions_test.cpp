// read_sensor_positions and sensor_of_each_point (camera_io.h): the sensor list of a scan and each
// point's sensor, with errors that name the file, the entry or point, and what was expected.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pointvis/camera_io.h"
#include "pointvis/error.h"
#include "test_support.h"

namespace pointvis {
namespace {

std::string error_of(const auto& call) {
  try {
    call();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

TEST(SensorPositions, ListsAndIdsAreRead) {
  test::TempDir dir;
  test::write_text(dir.file("plain.json"), "[[1, 2, 3], [-4.5, 0, 1e3]]");
  const SensorPositions plain = read_sensor_positions(dir.file("plain.json"));
  ASSERT_EQ(plain.positions.size(), 2u);
  EXPECT_EQ(plain.positions[1], (Vec3d{-4.5, 0, 1000}));
  EXPECT_EQ(plain.ids, (std::vector<std::int64_t>{0, 1}));
  test::write_text(dir.file("ids.json"), R"([{"id": 17, "position": [500000.25, 4000000.5, 120]}, {"position": [0, 0, 0]}])");
  const SensorPositions ids = read_sensor_positions(dir.file("ids.json"));
  EXPECT_EQ(ids.positions[0], (Vec3d{500000.25, 4000000.5, 120}));
  EXPECT_EQ(ids.ids, (std::vector<std::int64_t>{17, 1}));  // without an id, its place in the list
}

TEST(SensorPositions, BadListsNameTheFileAndTheEntry) {
  test::TempDir dir;
  const auto read = [&](const std::string& text) {
    test::write_text(dir.file("s.json"), text);
    return error_of([&] { read_sensor_positions(dir.file("s.json")); });
  };
  EXPECT_NE(read("[]").find("expected a list of sensor positions"), std::string::npos);
  EXPECT_NE(read("{\"x\": 1}").find("s.json"), std::string::npos);
  const std::string short_entry = read("[[0, 0, 1], [1, 2]]");
  EXPECT_NE(short_entry.find("sensor 1"), std::string::npos) << short_entry;
  EXPECT_NE(short_entry.find("[x, y, z]"), std::string::npos) << short_entry;
  EXPECT_NE(read("[[0, 0, \"1\"]]").find("coordinate 2"), std::string::npos);
  EXPECT_NE(read(R"([{"id": 1.5, "position": [0, 0, 0]}])").find("id"), std::string::npos);
  EXPECT_NE(read(R"([{"id": 2, "place": [0, 0, 0]}])").find("place"), std::string::npos);
  const std::string twice = read(R"([{"id": 4, "position": [0, 0, 1]}, {"id": 4, "position": [1, 0, 1]}])");
  EXPECT_NE(twice.find("id 4"), std::string::npos) << twice;
  EXPECT_NE(twice.find("sensor 1"), std::string::npos) << twice;
}

TEST(SensorPositions, EachPointsSensorByItsId) {
  SensorPositions sensors;
  sensors.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  sensors.ids = {17, 3, 250};
  PointCloud cloud;
  cloud.positions.assign(4, Vec3f{0, 0, 0});
  cloud.extra.push_back({"intensity", ScalarType::uint16, {1, 2, 3, 4}});
  cloud.extra.push_back({"point_source_id", ScalarType::uint16, {3, 250, 17, 3}});
  EXPECT_EQ(sensor_of_each_point(cloud, "point_source_id", sensors, "scan.las", "sensors.json"),
            (std::vector<std::uint32_t>{1, 2, 0, 1}));

  cloud.extra[1].values[2] = 4;  // no sensor has id 4
  const std::string unknown = error_of([&] { sensor_of_each_point(cloud, "point_source_id", sensors, "scan.las", "sensors.json"); });
  EXPECT_NE(unknown.find("scan.las"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("point 2"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("'point_source_id' is 4"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("ids 3 to 250"), std::string::npos) << unknown;
  cloud.extra[1].values[2] = std::nan("");
  EXPECT_NE(error_of([&] { sensor_of_each_point(cloud, "point_source_id", sensors, "scan.las", "s.json"); }).find("is nan"),
            std::string::npos);
  cloud.extra[1].values[2] = 16.5;
  EXPECT_NE(error_of([&] { sensor_of_each_point(cloud, "point_source_id", sensors, "scan.las", "s.json"); }).find("is 16.5"),
            std::string::npos);
  const std::string missing = error_of([&] { sensor_of_each_point(cloud, "scan", sensors, "scan.las", "s.json"); });
  EXPECT_NE(missing.find("no per-point property 'scan'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("intensity, point_source_id"), std::string::npos) << missing;
}

}  // namespace
}  // namespace pointvis
