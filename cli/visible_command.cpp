// `pointvis visible`: which input points a camera sees, as a PLY property, a mask file and stats.
#include <algorithm>
#include <ostream>

#include "cli.h"

namespace pointvis::cli {

int run_visible(const VisibleOptions& o, std::ostream& out, std::ostream& err) {
  if (o.output.empty() && o.mask_path.empty() && o.stats_path.empty())
    throw UsageError("nothing to write: give at least one of -o OUT.ply, --mask MASK.txt, --stats STATS.json");
  if (!o.output.empty() && lower_extension(o.output) != ".ply")
    throw UsageError("-o must name a .ply file (the visibility is written as the PLY vertex property 'visible'); got '" +
                     o.output + "'");
  if (o.tolerance_given && o.mode != VisibilityMode::surface)
    throw UsageError("--tolerance applies to --mode surface only");
  Stages stages = parse_stages("--stages", o.stages);
  for (const auto* path : {&o.output, &o.mask_path, &o.stats_path})
    if (!path->empty()) require_output_folder(*path);

  PointCloud cloud = read_point_cloud(o.input);
  Camera camera = resolve_camera(o.camera, cloud, /*allow_framing=*/false);

  VisibilitySettings settings;
  settings.mode = o.mode;
  settings.stages = stages;
  settings.window.k = o.k;
  settings.surface_tolerance = o.tolerance;
  const std::vector<Vec3f> normals = normals_for_visibility(cloud, !o.no_estimate_normals, o.quiet, err);
  PointsView points = view(cloud);
  points.normals = normals;
  VisibilityResult result = compute_visibility(camera, points, settings);
  if (!o.quiet) print_warnings(result.warnings, err);

  if (!o.output.empty()) {
    // A cloud read back from an earlier run already carries `visible`; replace it, never duplicate it.
    std::erase_if(cloud.extra, [](const ScalarAttribute& a) { return a.name == "visible"; });
    PlyWriteOptions ply;
    ply.visible = result.visible;
    write_ply(o.output, cloud, ply);
  }
  if (!o.mask_path.empty()) {
    std::string text;
    text.reserve(result.visible.size() * 2);
    for (auto v : result.visible) text += v ? "1\n" : "0\n";
    write_file_atomic(o.mask_path, text);
  }
  if (!o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "visible";
    j["input"] = o.input;
    j["points"] = cloud.size();
    j["image"] = {{"width", camera.width}, {"height", camera.height}};
    j["camera"] = camera_to_json_value(camera);
    j["settings"] = {{"mode", visibility_mode_name(o.mode)}, {"stages", stages_to_json(stages)}, {"k", o.k},
                     {"tolerance", o.tolerance}};
    j["stats"] = stats_to_json(result.stats);
    j["warnings"] = result.warnings;
    write_json_file(o.stats_path, j);
  }
  if (!o.quiet)
    out << o.input << ": " << cloud.size() << " points, " << result.stats.visible << " visible ("
        << visibility_mode_name(o.mode) << " mode), " << format_ms(result.stats.ms_total) << " ms\n";
  return kExitSuccess;
}

}  // namespace pointvis::cli
