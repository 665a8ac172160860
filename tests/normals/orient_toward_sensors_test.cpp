// orient_toward_sensors (normals.h): each normal turned toward its own point's sensor.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/normals.h"

namespace pointvis {
namespace {

TEST(OrientTowardSensors, EachNormalFacesItsOwnSensor) {
  // Two points on the plane z = 0, one measured from above and one from below, both normals +z to
  // start with; a third with no normal (0, 0, 0) and a fourth with a NaN one stay as they are.
  const std::vector<Vec3f> p = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  std::vector<Vec3f> n = {{0, 0, 1}, {0, 0, 1}, {0, 0, 0}, {NAN, 0, 1}};
  const std::vector<Vec3d> sensors = {{0, 0, 5}, {1, 0, -5}};
  const std::vector<std::uint32_t> of = {0, 1, 1, 0};
  EXPECT_EQ(orient_toward_sensors(p, n, sensors, of), 1u);
  EXPECT_EQ(n[0], (Vec3f{0, 0, 1}));
  EXPECT_EQ(n[1], (Vec3f{0, 0, -1}));
  EXPECT_EQ(n[2], (Vec3f{0, 0, 0}));
  EXPECT_TRUE(std::isnan(n[3].x));
  // Turned once, they stay.
  EXPECT_EQ(orient_toward_sensors(p, n, sensors, of), 0u);
}

TEST(OrientTowardSensors, BadArgumentsAreErrors) {
  const std::vector<Vec3f> p = {{0, 0, 0}, {1, 0, 0}};
  std::vector<Vec3f> n = {{0, 0, 1}, {0, 0, 1}};
  const std::vector<Vec3d> sensors = {{0, 0, 5}};
  const std::vector<std::uint32_t> of = {0, 1};
  EXPECT_THROW(orient_toward_sensors(p, n, sensors, of), Error);  // sensor 1 of 1
  EXPECT_THROW(orient_toward_sensors(p, n, sensors, std::vector<std::uint32_t>{0}), Error);
  EXPECT_THROW(orient_toward_sensors(p, n, std::vector<Vec3d>{{0, 0, INFINITY}}, std::vector<std::uint32_t>{0, 0}), Error);
  EXPECT_EQ(n[0], (Vec3f{0, 0, 1}));  // nothing turned by a refused call
}

}  // namespace
}  // namespace pointvis
