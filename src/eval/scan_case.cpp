// Benchmark cases described by a JSON file (scan_simulation.h, load_scan_case): a simulated LiDAR
// scan, a simulated fused RGB-D scan, or real RGB-D frames, with the views to score.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>
#include <string>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_simulation.h"

namespace pointvis {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Spec {
  std::string path;
  fs::path folder;
  json j;

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw_bad_input(in_file(path), "key \"" + key + "\": " + message);
  }
  bool has(const char* key) const { return j.contains(key); }
  double number(const char* key, double fallback) const {
    if (!has(key)) return fallback;
    if (!j[key].is_number() || !std::isfinite(j[key].get<double>())) fail(key, "expected a finite number, got " + j[key].dump());
    return j[key].get<double>();
  }
  int integer(const char* key, int fallback) const {
    if (!has(key)) return fallback;
    if (!j[key].is_number_integer()) fail(key, "expected an integer, got " + j[key].dump());
    return j[key].get<int>();
  }
  std::string file(const char* key) const {
    if (!has(key) || !j[key].is_string()) fail(key, "expected a file name (relative to the case file's folder)");
    return (folder / j[key].get<std::string>()).string();
  }
  Vec3d vec3(const json& v, const char* key) const {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      fail(key, "expected [x, y, z], got " + v.dump());
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  }
  std::vector<std::size_t> indices(const char* key, std::size_t count) const {
    if (!has(key) || !j[key].is_array() || j[key].empty()) fail(key, "expected a non-empty list of frame indices");
    std::vector<std::size_t> out;
    for (const json& v : j[key]) {
      if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<std::size_t>() >= count)
        fail(key, "frame index " + v.dump() + " out of range; expected 0.." + std::to_string(count - 1));
      out.push_back(v.get<std::size_t>());
    }
    return out;
  }
};

std::string settings_text(const json& j) {
  json shown = j;
  shown.erase("kind");
  return shown.dump();
}

ScanCase lidar_case(const Spec& spec) {
  ScanCase c;
  c.mesh_path = spec.file("mesh");
  c.scene.emplace(read_mesh(c.mesh_path));
  LidarScanSettings s;
  if (!spec.has("stations") || !spec.j["stations"].is_array()) spec.fail("stations", "expected a list of [x, y, z]");
  for (const json& v : spec.j["stations"]) s.stations.push_back(spec.vec3(v, "stations"));
  s.azimuth_step_deg = spec.number("azimuth_step_deg", s.azimuth_step_deg);
  s.elevation_step_deg = spec.number("elevation_step_deg", s.elevation_step_deg);
  s.min_elevation_deg = spec.number("min_elevation_deg", s.min_elevation_deg);
  s.max_elevation_deg = spec.number("max_elevation_deg", s.max_elevation_deg);
  s.range_noise = spec.number("range_noise", s.range_noise);
  s.range_noise_per_unit = spec.number("range_noise_per_unit", s.range_noise_per_unit);
  if (spec.has("up")) s.up = spec.vec3(spec.j["up"], "up");
  s.seed = static_cast<std::uint64_t>(spec.integer("seed", 1));
  c.points = simulate_lidar_scan(*c.scene, s);
  c.views = read_cameras_json(spec.file("views"));
  std::ostringstream d;
  d << "Simulated terrestrial LiDAR scan of " << c.mesh_path << " from " << s.stations.size() << " station(s): "
    << c.points.cloud.size() << " points, positions only, " << s.azimuth_step_deg << " degrees along a line, "
    << s.elevation_step_deg << " between lines, range noise sigma " << s.range_noise << " + " << s.range_noise_per_unit
    << " x range; ground truth by ray casting at each point's true hit, from " << c.views.size() << " other cameras.";
  c.description = d.str();
  return c;
}

ScanCase fused_case(const Spec& spec) {
  ScanCase c;
  c.mesh_path = spec.file("mesh");
  c.scene.emplace(read_mesh(c.mesh_path));
  const std::vector<Camera> trajectory = read_cameras_json(spec.file("trajectory"));
  FusedScanSettings s;
  s.noise.quadratic = spec.number("noise_quadratic", s.noise.quadratic);
  s.noise.constant = spec.number("noise_constant", s.noise.constant);
  s.drift_rotation_deg = spec.number("drift_rotation_deg", s.drift_rotation_deg);
  s.drift_translation = spec.number("drift_translation", s.drift_translation);
  s.stride = spec.integer("stride", s.stride);
  s.seed = static_cast<std::uint64_t>(spec.integer("seed", 1));
  std::vector<Camera> fused;
  for (std::size_t k : spec.indices("fuse", trajectory.size())) fused.push_back(trajectory[k]);
  for (std::size_t k : spec.indices("held_out", trajectory.size())) c.views.push_back(trajectory[k]);
  c.points = simulate_fused_scan(*c.scene, fused, s);
  std::ostringstream d;
  d << "Simulated fused RGB-D scan of " << c.mesh_path << ": " << fused.size() << " depth frames fused (every "
    << s.stride << " pixel(s)), depth noise sigma " << s.noise.quadratic << " z^2 + " << s.noise.constant
    << ", pose drift per frame " << s.drift_rotation_deg << " degrees and " << s.drift_translation
    << " units (random walk): " << c.points.cloud.size() << " points, positions only; " << c.views.size()
    << " held-out frames scored against ray-cast truth at each point's true hit.";
  c.description = d.str();
  return c;
}

ScanCase rgbd_frames_case(const Spec& spec) {
  ScanCase c;
  if (!spec.has("depth") || !spec.j["depth"].is_array() || spec.j["depth"].empty())
    spec.fail("depth", "expected a list of 16-bit depth PNGs, one per trajectory pose");
  const double units = spec.number("depth_units_per_step", 0.001);
  std::vector<DepthImage> images;
  for (const json& v : spec.j["depth"]) {
    if (!v.is_string()) spec.fail("depth", "expected file names, got " + v.dump());
    images.push_back(read_depth_png((spec.folder / v.get<std::string>()).string(), units));
  }
  const Camera intrinsics = read_camera_json(spec.file("intrinsics"));
  const std::vector<Camera> poses = read_trajectory_log(spec.file("trajectory"), intrinsics);
  if (poses.size() != images.size())
    spec.fail("trajectory", std::to_string(poses.size()) + " poses for " + std::to_string(images.size()) + " depth images");
  const std::vector<std::size_t> fuse = spec.indices("fuse", poses.size());
  const std::vector<std::size_t> held_out = spec.indices("held_out", poses.size());
  std::vector<DepthImage> fused_images;
  std::vector<Camera> fused_cameras;
  for (std::size_t k : fuse) {
    fused_images.push_back(images[k]);
    fused_cameras.push_back(poses[k]);
  }
  c.points = fuse_depth_images(fused_images, fused_cameras, spec.integer("stride", 1));
  DepthNoiseModel noise;
  noise.quadratic = spec.number("noise_quadratic", noise.quadratic);
  noise.constant = spec.number("noise_constant", noise.constant);
  const double band = spec.number("band_sigmas", 3);
  for (std::size_t k : held_out) {
    c.views.push_back(poses[k]);
    c.labels.push_back(depth_image_labels(poses[k], images[k], c.points.cloud.positions, noise, band));
  }
  std::ostringstream d;
  d << "Real RGB-D frames (" << spec.path << "): " << fuse.size() << " frames fused, " << c.points.cloud.size()
    << " points, positions only; " << held_out.size() << " held-out frames, each scored against its own measured depth: "
    << "visible within " << band << " sigma of the difference of two measurements (sigma = " << noise.quadratic
    << " z^2 + " << noise.constant << "), hidden behind that band; in front of it or without depth not scored.";
  c.description = d.str();
  return c;
}

}  // namespace

ScanCase load_scan_case(const std::string& path) {
  Spec spec;
  spec.path = path;
  spec.folder = fs::path(path).parent_path();
  const std::vector<std::byte> bytes = read_file_bytes(path);
  try {
    spec.j = json::parse(reinterpret_cast<const char*>(bytes.data()), reinterpret_cast<const char*>(bytes.data()) + bytes.size());
  } catch (const json::parse_error& e) {
    throw_bad_input(in_file(path), std::string("not valid JSON: ") + e.what());
  }
  if (!spec.j.is_object() || !spec.j.contains("kind") || !spec.j["kind"].is_string())
    throw_bad_input(in_file(path), "expected an object with \"kind\": \"lidar\", \"fused\" or \"rgbd_frames\"");
  const std::string kind = spec.j["kind"].get<std::string>();
  ScanCase c;
  if (kind == "lidar") c = lidar_case(spec);
  else if (kind == "fused") c = fused_case(spec);
  else if (kind == "rgbd_frames") c = rgbd_frames_case(spec);
  else spec.fail("kind", "\"" + kind + "\"; expected \"lidar\", \"fused\" or \"rgbd_frames\"");
  if (c.points.cloud.empty()) throw_bad_input(in_file(path), "the scan has no points (did the rays miss the scene?)");
  c.description += " Settings: " + settings_text(spec.j) + ".";
  return c;
}

}  // namespace pointvis
