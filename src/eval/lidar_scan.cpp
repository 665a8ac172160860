// A terrestrial LiDAR scan simulated by ray casting (scan_simulation.h): scan lines at fixed
// elevations, a fixed azimuth step along each, Gaussian range noise along the ray.
#include <cmath>
#include <numbers>
#include <string>

#include "pointvis/error.h"
#include "pointvis/scan_simulation.h"
#include "random.h"

namespace pointvis {
namespace {

void check(const LidarScanSettings& s) {
  if (s.stations.empty()) throw_bad_argument("LiDAR scan: no station; expected at least one scanner position");
  for (const Vec3d& p : s.stations)
    if (!is_finite(p)) throw_bad_argument("LiDAR scan: a station has a NaN or infinite coordinate");
  auto step_ok = [](double d) { return std::isfinite(d) && d > 0 && d <= 10; };
  if (!step_ok(s.azimuth_step_deg) || !step_ok(s.elevation_step_deg))
    throw_bad_argument("LiDAR scan: azimuth and elevation steps must be in (0, 10] degrees; got " +
                       std::to_string(s.azimuth_step_deg) + " and " + std::to_string(s.elevation_step_deg));
  if (!(s.min_elevation_deg >= -90 && s.max_elevation_deg <= 90 && s.min_elevation_deg <= s.max_elevation_deg))
    throw_bad_argument("LiDAR scan: elevations must satisfy -90 <= min <= max <= 90 degrees");
  if (!(std::isfinite(s.range_noise) && s.range_noise >= 0 && std::isfinite(s.range_noise_per_unit) &&
        s.range_noise_per_unit >= 0))
    throw_bad_argument("LiDAR scan: range noise must be finite and >= 0");
  if (!is_finite(s.up) || !(length(s.up) > 0)) throw_bad_argument("LiDAR scan: the up axis must be a finite, non-zero vector");
}

}  // namespace

ScanPoints simulate_lidar_scan(const RayCaster& scene, const LidarScanSettings& s) {
  check(s);
  const Vec3d up = normalize(s.up);
  // Two horizontal axes: any direction not parallel to up, made perpendicular to it.
  const Vec3d seed_axis = std::abs(up.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 0, 1};
  const Vec3d east = normalize(seed_axis - dot(seed_axis, up) * up);
  const Vec3d north = cross(up, east);
  const double deg = std::numbers::pi / 180;
  const auto lines = static_cast<long>(std::floor((s.max_elevation_deg - s.min_elevation_deg) / s.elevation_step_deg + 1e-9)) + 1;
  const auto per_line = static_cast<long>(std::llround(360.0 / s.azimuth_step_deg));
  std::vector<Vec3f> directions;
  directions.reserve(static_cast<std::size_t>(lines * per_line));
  for (long l = 0; l < lines; ++l) {
    const double e = (s.min_elevation_deg + static_cast<double>(l) * s.elevation_step_deg) * deg;
    for (long a = 0; a < per_line; ++a) {
      const double az = static_cast<double>(a) * 2 * std::numbers::pi / static_cast<double>(per_line);
      directions.push_back(to_float(std::cos(e) * (std::cos(az) * east + std::sin(az) * north) + std::sin(e) * up));
    }
  }
  ScanPoints scan;
  std::uint64_t counter = 0;  // one noise draw per ray of every station, so stations do not share noise
  for (std::size_t station = 0; station < s.stations.size(); ++station) {
    const Vec3f origin = to_float(s.stations[station]);
    const std::vector<float> hits = scene.first_hits({&origin, 1}, directions, s.threads);
    for (std::size_t r = 0; r < hits.size(); ++r, ++counter) {
      if (!std::isfinite(hits[r])) continue;
      const Vec3d o = to_double(origin), d = normalize(to_double(directions[r]));
      const double range = hits[r];
      const double sigma = s.range_noise + s.range_noise_per_unit * range;
      const double measured = range + sigma * detail::standard_normal(s.seed, counter);
      scan.surface.push_back(to_float(o + range * d));
      scan.cloud.positions.push_back(to_float(o + measured * d));
      scan.sensor.push_back(static_cast<std::uint32_t>(station));
    }
    scan.sensor_positions.push_back(to_double(origin));
  }
  return scan;
}

}  // namespace pointvis
