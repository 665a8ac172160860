// `pointvis visible`: which input points a camera sees, as a PLY property, a mask file and stats;
// or, with --cameras / --colmap, which points each of many cameras sees: one mask per view, how
// many views see each point, and views.json. Both are one compute_visible_masks call (pipeline.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>

#include "cli.h"
#include "pointvis/pipeline.h"
#include "progress.h"

namespace pointvis::cli {
namespace {

namespace fs = std::filesystem;

VisibleMasksSettings settings_from(const VisibleOptions& o, const Stages& stages) {
  VisibleMasksSettings s;
  s.visibility.mode = o.mode;
  s.visibility.stages = stages;
  s.visibility.window.k = o.k;
  s.visibility.surface_tolerance = o.tolerance;
  s.visibility.point_spacing = o.point_spacing;
  s.visibility.threads = o.threads;
  s.estimate_missing_normals = !o.no_estimate_normals;
  s.noise_follows_cloud = !o.no_measure_noise;
  s.memory_budget = o.memory_budget.empty() ? 0 : parse_byte_size("--memory-budget", o.memory_budget);
  return s;
}

nlohmann::json settings_json(const VisibleOptions& o, const Stages& stages) {
  nlohmann::json j = {{"mode", visibility_mode_name(o.mode)}, {"stages", stages_to_json(stages)}, {"k", o.k},
                      {"tolerance", o.tolerance}, {"threads", o.threads}, {"measure_noise", !o.no_measure_noise}};
  if (!o.sensors_path.empty()) j["sensors"] = o.sensors_path;
  return j;
}

// --sensors: the estimated normals face the sensor that measured each point
// (ViewOrientation::toward_sensors) instead of being voted per view. `held` (read_scan_sensors,
// before the cloud) keeps what the settings' spans point at.
void use_sensors(const VisibleOptions& o, const PointCloud& cloud, ScanSensors& held, VisibleMasksSettings& s,
                 std::ostream& err) {
  if (o.sensors_path.empty()) return;
  if (cloud.has_normals()) {
    if (!o.quiet)
      err << "pointvis: warning: " << o.input << " has normals of its own; --sensors turns estimated normals only, "
          << "so it is not used\n";
    return;
  }
  assign_scan_sensors(held, cloud, o.sensor_property, o.input, o.sensors_path);
  s.normals.orientation = ViewOrientation::toward_sensors;
  s.normals.sensor_positions = held.list.positions;
  s.normals.sensor_of_point = held.of_point;
  if (!o.quiet)
    err << "pointvis: note: the estimated normals face the sensor that measured each point: "
        << describe_scan_sensors(held, o.sensors_path) << "\n";
}

// The --preview picture: the splat from the point spacing, so the surface looks closed.
RenderSettings preview_settings() {
  RenderSettings r;
  r.splat_size = 0;
  return r;
}

// ---- one view -----------------------------------------------------------------------------------
int run_one_view(const VisibleOptions& o, const Stages& stages, std::ostream& out, std::ostream& err) {
  if (o.output.empty() && o.mask_path.empty() && o.stats_path.empty() && o.preview_path.empty())
    throw UsageError(
        "nothing to write: give at least one of -o OUT.ply, --mask MASK.txt, --stats STATS.json, --preview IMAGE.png");
  if (!o.output.empty() && lower_extension(o.output) != ".ply")
    throw UsageError("-o must name a .ply file (the visibility is written as the PLY vertex property 'visible'); got '" +
                     o.output + "'");
  prepare_command_outputs({{o.input, "INPUT"}, {o.camera.camera_path, "--camera"}, {o.sensors_path, "--sensors"}},
                          {{o.output, "-o"}, {o.mask_path, "--mask"}, {o.stats_path, "--stats"},
                           {o.preview_path, "--preview"}});
  if (!o.preview_path.empty()) image_format_for_path(o.preview_path);  // before any work

  ScanSensors sensors = read_scan_sensors(o.sensors_path);
  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  const Camera camera = resolve_camera(o.camera, cloud, /*allow_framing=*/false);
  std::vector<std::uint8_t> visible;
  StepProgressLines steps(err, progress_mode(o.quiet, o.progress, err));
  VisibleMasksSettings settings = settings_from(o, stages);
  settings.progress = steps.callback();
  use_sensors(o, cloud, sensors, settings, err);
  const VisibleMasksResult result = compute_visible_masks(
      view(cloud), {&camera, 1}, settings,
      [&](const VisibleView& v) {
        visible.assign(v.visible.begin(), v.visible.end());
        // Here, while v.points carries the normals the view used (estimated ones shade it too).
        if (!o.preview_path.empty()) write_image(o.preview_path, render_mask_preview(v.camera, v.points, v.visible, preview_settings()));
      });
  steps.finish();
  result.rethrow_if_failed();
  const VisibilityStats& stats = result.stats[0];
  if (!o.quiet) {
    print_normals_note(result, err);
    print_warnings(result.warnings, err);
  }

  if (!o.output.empty()) {
    // A cloud read back from an earlier run already carries `visible`; replace it, never duplicate it.
    std::erase_if(cloud.extra, [](const ScalarAttribute& a) { return a.name == "visible"; });
    PlyWriteOptions ply;
    ply.visible = visible;
    write_ply(o.output, cloud, ply);
  }
  if (!o.mask_path.empty()) write_mask_file(o.mask_path, visible);
  if (!o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "visible";
    j["input"] = o.input;
    j["points"] = cloud.size();
    j["image"] = {{"width", camera.width}, {"height", camera.height}};
    j["camera"] = camera_to_json_value(camera);
    j["settings"] = settings_json(o, stages);
    j["stats"] = stats_to_json(stats);
    j["warnings"] = result.warnings;
    write_json_file(o.stats_path, j);
  }
  if (!o.quiet)
    out << o.input << ": " << cloud.size() << " points, " << stats.visible << " visible ("
        << visibility_mode_name(o.mode) << " mode), " << format_ms(stats.ms_total) << " ms\n";
  return kExitSuccess;
}

// ---- many views ---------------------------------------------------------------------------------
std::string view_file_name(std::size_t index, const std::string& format) {
  char name[32];
  std::snprintf(name, sizeof name, "view_%04zu.%s", index, format == "bits" ? "bits" : "mask");
  return name;
}

void write_view_count(const std::string& path, PointCloud& cloud, const std::vector<std::uint32_t>& view_count,
                      std::size_t views) {
  if (lower_extension(path) == ".ply") {
    ScalarAttribute a{"view_count", views < 65536 ? ScalarType::uint16 : ScalarType::uint32, {}};
    a.values.assign(view_count.begin(), view_count.end());
    std::erase_if(cloud.extra, [](const ScalarAttribute& e) { return e.name == "view_count"; });
    cloud.extra.push_back(std::move(a));
    write_ply(path, cloud);
    return;
  }
  std::string text;
  text.reserve(view_count.size() * 3);
  for (std::uint32_t c : view_count) (text += std::to_string(c)) += '\n';
  write_file_atomic(path, text);
}

int run_many_views(const VisibleOptions& o, const Stages& stages, std::ostream& out, std::ostream& err) {
  if (o.out_dir.empty() && o.view_count_path.empty() && o.stats_path.empty())
    throw UsageError("--cameras / --colmap: nothing to write; give --out-dir DIR (one mask per view), "
                     "--view-count FILE and/or --stats FILE");
  if (!o.output.empty() || !o.mask_path.empty())
    throw UsageError("-o and --mask are for one camera; with --cameras / --colmap the masks go to --out-dir");
  if (!o.camera.camera_path.empty() || !o.camera.eye.empty())
    throw UsageError("--camera / --eye give one camera; --cameras and --colmap give the list, use one or the other");
  prepare_command_outputs({{o.input, "INPUT"}, {o.cameras_path, "--cameras"}, {o.sensors_path, "--sensors"}},
                          {{o.view_count_path, "--view-count"}, {o.stats_path, "--stats"}},
                          {{o.out_dir, "--out-dir"}});

  const NamedCameras cameras = read_camera_list(o.cameras_path, o.colmap_dir);
  ScanSensors sensors = read_scan_sensors(o.sensors_path);
  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);

  VisibleMasksSettings settings = settings_from(o, stages);
  use_sensors(o, cloud, sensors, settings, err);
  settings.count_views = !o.view_count_path.empty();
  StepProgressLines steps(err, progress_mode(o.quiet, o.progress, err));
  settings.progress = steps.callback();
  const bool write_masks = !o.out_dir.empty();
  // The masks are written on a thread of their own, so that no view waits for a file's flush.
  FileWriteQueue masks;
  VisibleMasksResult result =
      compute_visible_masks(view(cloud), cameras.cameras, settings, [&](const VisibleView& v) {
        if (write_masks)
          masks.write((fs::path(o.out_dir) / view_file_name(v.index, o.mask_format)).string(),
                      o.mask_format == "bits" ? pack_mask_bits(v.visible) : mask_file_text(v.visible), v.index);
      });
  record_failed_writes(masks.finish(), result);
  steps.finish();

  // A view count over some of the views would be a wrong answer; it is written only when all ran.
  if (!o.view_count_path.empty() && result.complete())
    write_view_count(o.view_count_path, cloud, result.view_count, cameras.cameras.size());

  nlohmann::json views = nlohmann::json::array();
  nlohmann::json missing = nlohmann::json::array();
  std::size_t visible_sum = 0;
  for (std::size_t k = 0; k < cameras.cameras.size(); ++k) {
    const bool done = result.status[k] == ViewStatus::done;
    nlohmann::json v = {{"index", k}, {"camera", camera_to_json_value(cameras.cameras[k])}};
    if (!cameras.names[k].empty()) v["name"] = cameras.names[k];
    if (done) {
      visible_sum += result.stats[k].visible;
      if (write_masks) v["file"] = view_file_name(k, o.mask_format);
      v["visible"] = result.stats[k].visible;
      v["stats"] = stats_to_json(result.stats[k]);
    } else {
      v["status"] = result.status[k] == ViewStatus::failed ? "failed" : "not run";
      missing.push_back(k);
    }
    views.push_back(std::move(v));
  }
  nlohmann::json failures = nlohmann::json::array();
  for (const ViewFailure& f : result.failures) failures.push_back({{"view", f.view}, {"error", f.message}});
  nlohmann::json j;
  j["command"] = "visible";
  j["input"] = o.input;
  j["points"] = cloud.size();
  j["complete"] = result.complete();
  j["views_written"] = result.views_done();
  j["views_missing"] = missing;
  if (!failures.empty()) j["failures"] = failures;
  if (write_masks) {
    j["mask_format"] = o.mask_format;
    j["mask_format_help"] = o.mask_format == "bits"
                                ? "ceil(points / 8) bytes; point i is bit (i % 8) of byte i / 8, least significant "
                                  "bit first: numpy.unpackbits(numpy.fromfile(f, numpy.uint8), bitorder='little')[:points]"
                                : "one line per point, 1 (visible) or 0";
  }
  nlohmann::json s = settings_json(o, stages);
  s["point_spacing"] = result.point_spacing;
  s["concurrent_views"] = result.concurrent_views;
  s["threads_per_view"] = result.threads_per_view;
  j["settings"] = s;
  j["ms_load"] = result.ms_prepare;
  j["ms_total"] = result.ms_total;
  j["views"] = std::move(views);
  j["warnings"] = result.warnings;
  if (write_masks) write_json_file((fs::path(o.out_dir) / "views.json").string(), j);
  if (!o.stats_path.empty()) write_json_file(o.stats_path, j);

  if (!o.quiet) {
    print_normals_note(result, err);
    print_warnings(result.warnings, err);
  }
  if (!result.complete()) {
    err << "pointvis: " << result.views_done() << " of " << cameras.cameras.size() << " views done, "
        << missing.size() << " missing";
    if (write_masks) err << " (listed in " << (fs::path(o.out_dir) / "views.json").string() << ")";
    if (!o.view_count_path.empty()) err << "; " << o.view_count_path << " not written";
    err << "\n";
    result.rethrow_if_failed();
  }
  if (!o.quiet) {
    const double done = static_cast<double>(std::max<std::size_t>(1, result.views_done()));
    out << o.input << ": " << cloud.size() << " points, " << cameras.cameras.size() << " views, "
        << std::llround(static_cast<double>(visible_sum) / done) << " visible per view ("
        << visibility_mode_name(o.mode) << " mode), " << format_ms(result.ms_total) << " ms in all ("
        << format_ms(result.ms_prepare) << " ms to prepare)";
    if (write_masks) out << "; masks in " << o.out_dir;
    out << "\n";
  }
  return kExitSuccess;
}

}  // namespace

int run_visible(const VisibleOptions& o, std::ostream& out, std::ostream& err) {
  if (o.tolerance_given && o.mode != VisibilityMode::surface)
    throw UsageError("--tolerance applies to --mode surface only");
  const Stages stages = parse_stages("--stages", o.stages);
  const bool many = !o.cameras_path.empty() || !o.colmap_dir.empty();
  if (many && !o.preview_path.empty())
    throw UsageError("--preview draws one view: give --camera or --eye (for many views, `pointvis render --cameras`)");
  if (!many && (!o.out_dir.empty() || !o.view_count_path.empty()))
    throw UsageError("--out-dir and --view-count go with a camera list: give --cameras CAMS.json or --colmap DIR");
  check_sensor_options(o.sensors_path, o.sensor_property);
  if (!o.sensors_path.empty() && o.no_estimate_normals)
    throw UsageError("--sensors turns the normals that are estimated, and --no-estimate-normals estimates none: use one or the other");
  if (should_stream(o, err)) {
    if (!o.sensors_path.empty())
      throw UsageError("--sensors turns estimated normals, and a streamed run (--stream, or a cloud over the memory "
                       "budget, --memory-budget) estimates none");
    return run_visible_streamed(o, stages, out, err);  // visible_stream_command.cpp
  }
  return many ? run_many_views(o, stages, out, err) : run_one_view(o, stages, out, err);
}

}  // namespace pointvis::cli
