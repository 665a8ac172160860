// Where a scan was taken from: the sensor list (camera_io.h, read_sensor_positions) and each
// point's sensor from a per-point property (sensor_of_each_point).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>

#include "io/json_fields.h"
#include "pointvis/camera_io.h"
#include "pointvis/error.h"

namespace pointvis {

namespace jf = json_fields;

namespace {

// Ids beyond 2^53 would not survive the double a PointCloud property holds.
constexpr long long kMaxId = (1LL << 53);

Vec3d position_of(const jf::json& value, const jf::Where& where) {
  if (!value.is_array() || value.size() != 3)
    jf::fail(where, "expected a position [x, y, z]; got " + jf::describe(value));
  std::array<double, 3> xyz{};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!value[k].is_number() || !std::isfinite(value[k].get<double>()))
      jf::fail(where, "expected a position of 3 finite numbers; coordinate " + std::to_string(k) + " is " +
                          jf::describe(value[k]));
    xyz[k] = value[k].get<double>();
  }
  return {xyz[0], xyz[1], xyz[2]};
}

}  // namespace

SensorPositions read_sensor_positions(const std::string& path) {
  const jf::json j = jf::parse_file(path);
  if (!j.is_array() || j.empty())
    jf::fail(jf::Where(path), "expected a list of sensor positions, [[x, y, z], ...] or [{\"id\": N, \"position\": "
                              "[x, y, z]}, ...]; got " + jf::describe(j));
  SensorPositions out;
  constexpr std::array<std::string_view, 2> kKeys = {"id", "position"};
  for (std::size_t k = 0; k < j.size(); ++k) {
    const jf::Where where(path, static_cast<std::int64_t>(k), "sensor");
    const jf::json& entry = j[k];
    if (entry.is_object()) {
      jf::check_keys(entry, kKeys, where);
      if (!entry.contains("position")) jf::fail(where, "expected \"position\": [x, y, z]");
      out.positions.push_back(position_of(entry["position"], where));
      out.ids.push_back(entry.contains("id") ? jf::whole_number(entry, "id", -kMaxId, kMaxId, where)
                                             : static_cast<std::int64_t>(k));
    } else {
      out.positions.push_back(position_of(entry, where));
      out.ids.push_back(static_cast<std::int64_t>(k));
    }
  }
  std::vector<std::pair<std::int64_t, std::size_t>> sorted;
  for (std::size_t k = 0; k < out.ids.size(); ++k) sorted.emplace_back(out.ids[k], k);
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 1; k < sorted.size(); ++k)
    if (sorted[k].first == sorted[k - 1].first)
      jf::fail(jf::Where(path, static_cast<std::int64_t>(sorted[k].second), "sensor"),
               "id " + std::to_string(sorted[k].first) + " is also sensor " + std::to_string(sorted[k - 1].second) +
                   "'s; expected each sensor's id once");
  return out;
}

std::vector<std::uint32_t> sensor_of_each_point(const PointCloud& cloud, const std::string& property,
                                                const SensorPositions& sensors, const std::string& cloud_source,
                                                const std::string& sensors_source) {
  const auto attribute = std::find_if(cloud.extra.begin(), cloud.extra.end(),
                                      [&](const ScalarAttribute& a) { return a.name == property; });
  if (attribute == cloud.extra.end()) {
    std::string names;
    for (const ScalarAttribute& a : cloud.extra) names += (names.empty() ? "" : ", ") + a.name;
    throw_bad_input(in_file(cloud_source), "no per-point property '" + property + "' to name each point's sensor" +
                                               (names.empty() ? std::string(" (the file has none)")
                                                              : " (the file has: " + names + ")"));
  }
  // Sorted ids, for a lookup per point.
  std::vector<std::pair<std::int64_t, std::uint32_t>> by_id;
  for (std::size_t k = 0; k < sensors.ids.size(); ++k) by_id.emplace_back(sensors.ids[k], static_cast<std::uint32_t>(k));
  std::sort(by_id.begin(), by_id.end());
  const auto [least, most] = std::minmax_element(sensors.ids.begin(), sensors.ids.end());
  std::vector<std::uint32_t> out(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double value = attribute->values[i];
    // Converted only when in range (a NaN or huge double has no integer value).
    const bool in_range = std::isfinite(value) && std::abs(value) <= static_cast<double>(kMaxId);
    const std::int64_t id = in_range ? static_cast<std::int64_t>(value) : 0;
    const bool whole = in_range && static_cast<double>(id) == value;
    const auto found = whole ? std::lower_bound(by_id.begin(), by_id.end(), std::pair<std::int64_t, std::uint32_t>{id, 0})
                             : by_id.end();
    if (found == by_id.end() || found->first != id) {
      char text[64];
      std::snprintf(text, sizeof text, "%.17g", value);
      throw_bad_input(at_element(cloud_source, "point", static_cast<std::int64_t>(i)),
                      "'" + property + "' is " + text + "; expected the id of a sensor of " + sensors_source + " (" +
                          std::to_string(sensors.ids.size()) + " sensors, ids " + std::to_string(*least) + " to " +
                          std::to_string(*most) + ")");
    }
    out[i] = found->second;
  }
  return out;
}

}  // namespace pointvis
