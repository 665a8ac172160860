// Normals turned toward the sensor that measured each point (normals.h, orient_toward_sensors):
// a scan's points were seen from their sensor's side, so that side is the surface's outside.
#include <string>

#include "pointvis/error.h"
#include "normals/normal_field.h"
#include "pointvis/normals.h"

namespace pointvis {

namespace detail {

void check_sensor_arguments(const char* who, std::size_t points, std::span<const Vec3d> sensors,
                            std::span<const std::uint32_t> sensor_of_point) {
  if (sensor_of_point.size() != points)
    throw_bad_argument(std::string(who) + ": " + std::to_string(sensor_of_point.size()) + " sensor indices for " +
                       std::to_string(points) + " points; expected one per point");
  for (const Vec3d& s : sensors)
    if (!is_finite(s)) throw_bad_argument(std::string(who) + ": a sensor position is not finite");
  for (std::size_t i = 0; i < points; ++i)
    if (sensor_of_point[i] >= sensors.size())
      throw_bad_argument(std::string(who) + ": point " + std::to_string(i) + " names sensor " +
                         std::to_string(sensor_of_point[i]) + " of " + std::to_string(sensors.size()));
}

}  // namespace detail

std::size_t orient_toward_sensors(std::span<const Vec3f> positions, std::span<Vec3f> normals,
                                  std::span<const Vec3d> sensors, std::span<const std::uint32_t> sensor_of_point) {
  if (normals.size() != positions.size())
    throw_bad_argument("orient_toward_sensors: " + std::to_string(positions.size()) + " positions and " +
                       std::to_string(normals.size()) + " normals; expected one of each per point");
  detail::check_sensor_arguments("orient_toward_sensors", positions.size(), sensors, sensor_of_point);
  std::size_t turned = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3d to_sensor = sensors[sensor_of_point[i]] - to_double(positions[i]);
    if (dot(to_double(normals[i]), to_sensor) < 0) {
      normals[i] = -normals[i];
      ++turned;
    }
  }
  return turned;
}

}  // namespace pointvis
