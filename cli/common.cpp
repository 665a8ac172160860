// Helpers shared by the subcommands: option values, camera options, JSON, drawing a result.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>

#include <CLI/CLI.hpp>

#include "cli.h"
#include "progress.h"

namespace pointvis::cli {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string::size_type start = 0;
  while (true) {
    auto end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

int report_error(const Error& e, std::ostream& err) {
  err << "pointvis: error: " << e.what() << "\n" << std::flush;
  return exit_code(e.kind());
}

std::string trim(const std::string& s) {
  auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return {};
  auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

bool to_double(const std::string& text, double* value) {
  std::string t = trim(text);
  if (t.empty()) return false;
  // from_chars rejects a leading '+', which people type; accept it.
  const char* first = t.data() + (t[0] == '+' ? 1 : 0);
  const char* last = t.data() + t.size();
  auto r = std::from_chars(first, last, *value);
  return r.ec == std::errc() && r.ptr == last && std::isfinite(*value);
}

bool to_int(const std::string& text, int* value) {
  std::string t = trim(text);
  if (t.empty()) return false;
  auto r = std::from_chars(t.data(), t.data() + t.size(), *value);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

namespace {

[[noreturn]] void usage(const std::string& option, const std::string& expected, const std::string& text) {
  throw UsageError(option + " expects " + expected + "; got '" + text + "'");
}

}  // namespace

ImageSize parse_size(const std::string& option, const std::string& text) {
  auto parts = split(text, 'x');
  if (parts.size() != 2) parts = split(text, 'X');
  ImageSize s;
  if (parts.size() != 2 || !to_int(parts[0], &s.width) || !to_int(parts[1], &s.height))
    usage(option, "WIDTHxHEIGHT in pixels, e.g. 1024x768", text);
  if (s.width < 1 || s.height < 1 || s.width > kMaxImageSide || s.height > kMaxImageSide)
    usage(option, "width and height in [1, " + std::to_string(kMaxImageSide) + "]", text);
  return s;
}

void apply_size_option(const std::string& text, int* width, int* height) {
  if (text.empty()) return;
  const ImageSize size = parse_size("--size", text);
  *width = size.width;
  *height = size.height;
}

Vec3d parse_vec3(const std::string& option, const std::string& text) {
  auto parts = split(text, ',');
  Vec3d v;
  if (parts.size() != 3 || !to_double(parts[0], &v.x) || !to_double(parts[1], &v.y) || !to_double(parts[2], &v.z))
    usage(option, "three finite numbers x,y,z", text);
  return v;
}

double parse_number(const std::string& option, const std::string& text) {
  double v = 0;
  if (!to_double(text, &v)) usage(option, "a finite number", text);
  return v;
}

Rgb8 parse_color(const std::string& option, const std::string& text) {
  auto parts = split(text, ',');
  int c[3] = {0, 0, 0};
  if (parts.size() != 3) usage(option, "r,g,b with integers 0..255", text);
  for (std::size_t i = 0; i < 3; ++i)
    if (!to_int(parts[i], &c[i]) || c[i] < 0 || c[i] > 255) usage(option, "r,g,b with integers 0..255", text);
  return {static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]), static_cast<std::uint8_t>(c[2])};
}

Stages parse_stages(const std::string& option, const std::string& text) {
  Stages stages{false, false, false};
  if (trim(text) == "none") return stages;
  for (const auto& raw : split(text, ',')) {
    std::string name = trim(raw);
    if (name == "back_points" || name == "cull") stages.back_points = true;
    else if (name == "depth") stages.depth = true;
    else if (name == "window") stages.window = true;
    else usage(option, "a comma-separated list of back_points, depth, window (or none)", text);
  }
  if (stages.window && !stages.depth)
    throw UsageError(option + ": the window stage filters the depth stage's buffer; add depth (got '" + text + "')");
  return stages;
}

// A number > 0, with a message that prints what was typed (CLI's PositiveNumber prints the smallest
/// double in full).
CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0;
        if (!to_double(text, &value) || !(value > 0)) return "expected a positive number; got '" + text + "'";
        return {};
      },
      "POSITIVE");
}

CLI::App* add_subcommand(CLI::App& app, const std::string& name, const std::string& description) {
  CLI::App* sub = app.add_subcommand(name, description);
  sub->footer(kExitCodesFooter);
  return sub;
}

CLI::Option* add_k(CLI::App* app, double* k) {
  return app->add_option("--k", *k, "Window filter k: hide points behind depth jumps of more than 1/k of their depth")
      ->check(positive_number())
      ->capture_default_str();
}

CLI::Option* add_no_measure_noise(CLI::App* app, bool* skip) {
  return app->add_flag("--no-measure-noise", *skip,
                       "Surface mode, a cloud with normals: take its points as given even where they are noisy "
                       "(faster there, less accurate; docs/cli.md)");
}

CLI::Option* add_no_estimate_normals(CLI::App* app, bool* skip) {
  return app->add_flag("--no-estimate-normals", *skip,
                       "For a cloud without normals, skip back-point removal instead of estimating normals");
}

Camera resolve_camera(const CameraOptions& o, const PointCloud& cloud, bool allow_framing) {
  if (!o.camera_path.empty()) {
    for (const auto& [name, value] : {std::pair{"--eye", &o.eye}, {"--target", &o.target}, {"--up", &o.up},
                                      {"--fov", &o.fov}, {"--size", &o.size}})
      if (!value->empty())
        throw UsageError(std::string("--camera cannot be combined with ") + name + ": the camera file fixes the view");
    return read_camera_json(o.camera_path);
  }
  LookAt look_at;
  look_at.width = look_at.height = kDefaultImageSide;
  look_at.fov_y_deg = kDefaultFovDeg;
  apply_size_option(o.size, &look_at.width, &look_at.height);
  if (!o.fov.empty()) look_at.fov_y_deg = parse_number("--fov", o.fov);
  if (!o.up.empty()) look_at.up = parse_vec3("--up", o.up);
  if (o.eye.empty() && !o.target.empty()) throw UsageError("--target needs --eye (where the camera stands)");
  if (o.eye.empty() && !allow_framing)
    throw UsageError("a camera is required: give --camera CAM.json, or --eye x,y,z [--target x,y,z]");

  bool needs_bounds = o.eye.empty() || o.target.empty();
  Bounds box{};
  if (needs_bounds) {
    if (cloud.empty())
      throw UsageError("the input has no points, so there is no bounding box to frame or aim at; give "
                       "--camera, or --eye and --target");
    box = bounding_box(cloud.positions);
  }
  // The box is in the cloud's local frame; the camera returned is in world coordinates, as a
  // typed --eye is (world = cloud.origin + local).
  if (o.eye.empty())
    return camera_relative_to(frame_bounds(box.min, box.max, look_at.width, look_at.height, look_at.fov_y_deg,
                                           default_view_from(box), look_at.up),
                              -cloud.origin);
  look_at.eye = parse_vec3("--eye", o.eye);
  look_at.target = o.target.empty() ? cloud.origin + (to_double(box.min) + to_double(box.max)) * 0.5
                                    : parse_vec3("--target", o.target);
  return make_look_at_camera(look_at);
}

void prepare_command_outputs(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs,
                             const std::vector<NamedPath>& folders) {
  prepare_outputs(inputs, outputs, folders);
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

nlohmann::json stats_to_json(const VisibilityStats& s) { return nlohmann::json::parse(visibility_stats_json(s)); }

nlohmann::json camera_to_json_value(const Camera& camera) { return nlohmann::json::parse(camera_to_json(camera)); }

nlohmann::json stages_to_json(const Stages& stages) { return stage_names(stages); }

void write_json_file(const std::string& path, const nlohmann::json& value) {
  write_file_atomic(path, value.dump(2) + "\n");
}

std::string format_ms(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", ms);
  return buf;
}

NamedCameras read_camera_list(const std::string& cameras_path, const std::string& colmap_dir) {
  NamedCameras list;
  if (!cameras_path.empty()) {
    list.cameras = read_cameras_json(cameras_path);
    list.names.assign(list.cameras.size(), std::string());
    if (list.cameras.empty()) throw_bad_input(in_file(cameras_path), "the camera list is empty; expected at least one camera");
  }
  if (!colmap_dir.empty()) {
    ColmapModel model = read_colmap_text(colmap_dir);
    if (model.images.empty())
      throw_bad_input(in_file((std::filesystem::path(model.directory) / "images.txt").string()),
                      "lists no images; expected at least one registered image");
    for (ColmapImage& image : model.images) {
      list.cameras.push_back(std::move(image.camera));
      list.names.push_back(image.name);
    }
  }
  return list;
}

void print_normals_note(const VisibleMasksResult& r, std::ostream& err) {
  if (r.noise_measured) {
    char offset[32];
    std::snprintf(offset, sizeof offset, "%.2f", r.tangent_offset);
    err << "pointvis: note: the cloud is noisy (its points lie a median " << offset
        << " point spacings off their neighbours' tangent planes); measured its thickness and surface from the 16 "
           "nearest neighbours, as for a cloud without normals, and kept its normals for back-point removal "
           "(--no-measure-noise to take its points as given)\n";
  }
  if (!r.normals_estimated) return;
  err << "pointvis: note: the cloud has no normals; estimated them from the 16 nearest neighbours"
      << (r.normals_degenerate ? " (" + std::to_string(r.normals_degenerate) + " points without a plane around them)" : "")
      << (r.normals_turned ? ", " + std::to_string(r.normals_turned) + " turned to face the camera" : "")
      << " (--no-estimate-normals to skip back-point removal instead)\n";
}

void check_sensor_options(const std::string& sensors_path, const std::string& sensor_property) {
  if (!sensor_property.empty() && sensors_path.empty())
    throw UsageError("--sensor-property names each point's sensor of --sensors: give --sensors SENSORS.json too");
}

ScanSensors read_scan_sensors(const std::string& sensors_path) {
  ScanSensors held;
  if (!sensors_path.empty()) held.list = read_sensor_positions(sensors_path);
  return held;
}

void assign_scan_sensors(ScanSensors& held, const PointCloud& cloud, const std::string& property, const std::string& input,
                         const std::string& sensors_path) {
  const auto has = [&](const char* name) {
    return std::any_of(cloud.extra.begin(), cloud.extra.end(), [&](const ScalarAttribute& a) { return a.name == name; });
  };
  held.property = !property.empty() ? property : has("sensor") ? "sensor" : has("point_source_id") ? "point_source_id" : "";
  if (held.property.empty() && held.list.positions.size() > 1)
    throw UsageError("--sensors lists " + std::to_string(held.list.positions.size()) + " sensors and " + input +
                     " has no 'sensor' or 'point_source_id' property: name the per-point property that holds each "
                     "point's sensor id with --sensor-property");
  if (held.property.empty())
    held.of_point.assign(cloud.size(), 0);  // one sensor took every point
  else
    held.of_point = sensor_of_each_point(cloud, held.property, held.list, input, sensors_path);
}

std::string describe_scan_sensors(const ScanSensors& held, const std::string& sensors_path) {
  const std::size_t n = held.list.positions.size();
  return std::to_string(n) + (n == 1 ? " sensor" : " sensors") + " of " + sensors_path +
         (held.property.empty() ? "" : ", by each point's '" + held.property + "'");
}

void print_warnings(const std::vector<std::string>& warnings, std::ostream& err) {
  for (const auto& w : warnings) err << "pointvis: warning: " << w << "\n";
}

PointCloud read_cloud_with_status(const std::string& path, bool quiet, std::ostream& err) {
  // The readers report no progress of their own; for a file large enough to take seconds, a
  // terminal at least learns what is being read and how long it took.
  constexpr std::uintmax_t kLargeFile = std::uintmax_t{256} << 20;
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  const bool announce = !quiet && !ec && bytes >= kLargeFile && stderr_is_terminal();
  const auto t0 = std::chrono::steady_clock::now();
  if (announce) err << "pointvis: reading " << path << " (" << (bytes >> 20) << " MiB) ..." << std::flush;
  PointCloud cloud = read_point_cloud(path);
  if (announce)
    err << " " << cloud.size() << " points in "
        << format_ms(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count())
        << " ms\n";
  return cloud;
}

void record_failed_writes(const std::vector<FileWriteQueue::Failure>& failed, VisibleMasksResult& result) {
  for (const FileWriteQueue::Failure& f : failed) {
    if (f.tag >= result.status.size() || result.status[f.tag] != ViewStatus::done) continue;
    result.status[f.tag] = ViewStatus::failed;
    const auto at = std::find_if(result.failures.begin(), result.failures.end(),
                                 [&](const ViewFailure& v) { return v.view > f.tag; });
    result.failures.insert(at, ViewFailure{f.tag, f.message});
    if (!result.first_failure) result.first_failure = f.error;
  }
}

}  // namespace pointvis::cli
