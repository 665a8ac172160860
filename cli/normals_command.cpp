// `pointvis normals`: estimate normals for a cloud that has none (a scan) and write it back out
// with its colours and other properties.
//
// Self-registering: register_normals_command adds the subcommand and its options to the parser and
// runs it from CLI11's callback once the whole line has parsed and validated, so main.cpp needs no
// options struct for it. Failures propagate as UsageError / pointvis::Error, mapped by main.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "progress.h"
#include "pointvis/normals.h"

namespace pointvis::cli {
namespace {

const std::map<std::string, NormalOrientation> kOrientations{{"outward", NormalOrientation::consistent_outward},
                                                             {"away-from-center", NormalOrientation::away_from_center},
                                                             {"none", NormalOrientation::none}};

struct NormalsOptions {
  std::string input, output;
  int k = NormalSettings{}.k;
  double radius = NormalSettings{}.radius;
  std::string sensor;       ///< "x,y,z"; empty: not given
  std::string camera_path;  ///< orient toward this camera's eye
  std::string sensors_path;     ///< --sensors: each point's normal faces its own sensor (read_sensor_positions)
  std::string sensor_property;  ///< --sensor-property: each point's sensor id; empty: the default rule
  std::string orient = "outward";  ///< --orient, used without --sensor / --sensors / --camera: a kOrientations name
  int threads = NormalSettings{}.threads;
  bool quiet = false;
  bool progress = false;  ///< --progress
};

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);  // a UTM sensor keeps its metres
  return text;
}

std::string orientation_description(const NormalSettings& s, const NormalsOptions& o) {
  switch (s.orientation) {
    case NormalOrientation::toward_viewpoint:
      return "facing " + std::string(o.camera_path.empty() ? "the sensor" : "the camera") + " at " +
             format_number(s.viewpoint.x) + "," + format_number(s.viewpoint.y) + "," + format_number(s.viewpoint.z);
    case NormalOrientation::consistent_outward:
      return "oriented consistently, facing away from the bounding-box centre";
    case NormalOrientation::away_from_center: return "each facing away from the bounding-box centre";
    case NormalOrientation::none: break;
  }
  return "unoriented";
}

int run_normals(const NormalsOptions& o, std::ostream& out, std::ostream& err) {
  NormalSettings settings;
  settings.k = o.k;
  settings.radius = o.radius;
  settings.threads = o.threads;
  // Without a sensor or camera: consistent and outward, right for objects; a scan taken from one
  // place should pass --sensor (see NormalOrientation in normals.h).
  settings.orientation = kOrientations.at(o.orient);  // the parser admits only these names
  if (!o.sensor.empty()) {
    settings.orientation = NormalOrientation::toward_viewpoint;
    settings.viewpoint = parse_vec3("--sensor", o.sensor);
  }
  check_sensor_options(o.sensors_path, o.sensor_property);
  prepare_command_outputs({{o.input, "INPUT"}, {o.camera_path, "--camera"}, {o.sensors_path, "--sensors"}},
                          {{o.output, "-o"}});
  if (!o.camera_path.empty()) {
    settings.orientation = NormalOrientation::toward_viewpoint;
    settings.viewpoint = eye_position(read_camera_json(o.camera_path));
  }
  // --sensors: estimated unoriented, then each normal turned toward its point's sensor.
  ScanSensors sensors = read_scan_sensors(o.sensors_path);
  if (!o.sensors_path.empty()) settings.orientation = NormalOrientation::none;

  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  if (!o.sensors_path.empty()) assign_scan_sensors(sensors, cloud, o.sensor_property, o.input, o.sensors_path);
  const bool replaced = cloud.has_normals();
  const auto start = std::chrono::steady_clock::now();
  // --sensor and --camera are in world coordinates; the positions are relative to the origin.
  NormalSettings local = settings;
  local.viewpoint = settings.viewpoint - cloud.origin;
  StepProgressLines steps(err, progress_mode(o.quiet, o.progress, err));
  NormalEstimate estimate = estimate_normals(cloud.positions, local,
                                             [&steps](std::size_t done, std::size_t total) { steps("normals", done, total); });
  if (!o.sensors_path.empty()) {
    // The sensors are in world coordinates; the positions are relative to the origin.
    std::vector<Vec3d> local_sensors;
    for (const Vec3d& p : sensors.list.positions) local_sensors.push_back(p - cloud.origin);
    orient_toward_sensors(cloud.positions, estimate.normals, local_sensors, sensors.of_point);
  }
  steps.finish();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  cloud.normals = std::move(estimate.normals);
  write_point_cloud(o.output, cloud);

  if (!o.quiet) {
    if (replaced) print_warnings({o.input + " already had normals; they were replaced"}, err);
    if (estimate.without_position > 0)
      print_warnings({std::to_string(estimate.without_position) +
                      " points have a NaN or infinite coordinate: they keep their place, with no normal (0, 0, 0)"},
                     err);
    if (estimate.degenerate > 0)
      print_warnings({std::to_string(estimate.degenerate) +
                      " points had fewer than 3 neighbours or neighbours on one line; their normals point along "
                      "the orientation direction (a larger --k or --radius may help)"},
                     err);
    out << o.input << ": " << cloud.size() << " points, normals from " << settings.k << " nearest neighbours"
        << (settings.radius > 0 ? " within " + format_number(settings.radius) : std::string()) << ", "
        << (o.sensors_path.empty() ? orientation_description(settings, o)
                                   : "each facing its point's sensor (" + describe_scan_sensors(sensors, o.sensors_path) + ")")
        << ", in " << format_ms(ms) << " ms -> " << o.output << "\n";
  }
  return kExitSuccess;
}

}  // namespace

/// Adds `normals` to `app`. When the line names it, the command runs from the subcommand's callback
/// (after every option has been checked) and stores its exit code in `*exit_code`; errors are thrown.
CLI::App* register_normals_command(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto options = std::make_shared<NormalsOptions>();
  CLI::App* cmd = add_subcommand(
      app, "normals", "Estimate normals for a cloud that has none (PCA over the k nearest neighbours) and write it out");
  cmd->add_option("INPUT", options->input, "Point cloud (.ply, .obj, .xyz, ...)")->required();
  cmd->add_option("-o,--output", options->output, "Output point cloud with normals (.ply, .xyz)")->required();
  cmd->add_option("--k", options->k, "Neighbours per point, the point itself included")
      ->check(CLI::Range(kMinNormalNeighbours, kMaxNormalNeighbours))
      ->capture_default_str();
  cmd->add_option("--radius", options->radius,
                  "Use only neighbours within this distance (world units); 0 = the k nearest however far")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  const char* group = "Orientation";
  CLI::Option* sensor =
      cmd->add_option("--sensor", options->sensor, "Scanner position x,y,z: normals face it")->group(group);
  CLI::Option* camera = cmd->add_option("--camera", options->camera_path, "Camera JSON: normals face its eye")
                            ->group(group);
  CLI::Option* sensors =
      cmd->add_option("--sensors", options->sensors_path,
                      "A scan from several places: a JSON list of the sensor positions, [[x, y, z], ...] or "
                      "[{\"id\": N, \"position\": [x, y, z]}, ...]; each normal faces its point's sensor")
          ->group(group);
  cmd->add_option("--sensor-property", options->sensor_property,
                  "With --sensors: the per-point property holding each point's sensor id (default: 'sensor', else "
                  "'point_source_id'; none needed for one sensor)")
      ->group(group);
  std::vector<std::string> orientation_names;
  for (const auto& [name, value] : kOrientations) orientation_names.push_back(name);
  CLI::Option* orient =
      cmd->add_option("--orient", options->orient,
                      "Without --sensor, --sensors or --camera: outward (neighbours agree, the whole faces away from the "
                      "bounding-box centre; right for objects), away-from-center (point by point), none")
          ->check(CLI::IsMember(orientation_names).description(""))
          ->type_name(CLI::detail::join(orientation_names, "|"))
          ->capture_default_str()
          ->group(group);
  sensor->excludes(camera);
  orient->excludes(sensor);
  orient->excludes(camera);
  sensors->excludes(sensor);
  sensors->excludes(camera);
  sensors->excludes(orient);
  cmd->add_option("--threads", options->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, kMaxNormalThreads))
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", options->quiet, "No summary line, no warnings and no progress line");
  add_progress_flag(*cmd, options->progress);
  cmd->callback([options, &out, &err, exit_code] { *exit_code = run_normals(*options, out, err); });
  return cmd;
}

}  // namespace pointvis::cli
