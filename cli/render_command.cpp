// `pointvis render`: visibility (pixel mode) then a PNG of what the camera sees.
#include <ostream>

#include "cli.h"

namespace pointvis::cli {

int run_render(const RenderOptions& o, std::ostream& out, std::ostream& err) {
  Stages stages = parse_stages("--stages", o.stages);
  RenderSettings render;
  render.background = parse_color("--background", o.background);
  render.splat_size = o.splat;
  render.splat_shape = o.splat_shape;
  render.shading = !o.no_shading;
  // Without stage 2 nothing decides which point owns a pixel; draw in input order, later over
  // earlier, which shows the points seen through gaps (paper Figure 1).
  render.depth_test = stages.depth;
  require_output_folder(o.output);
  if (!o.stats_path.empty()) require_output_folder(o.stats_path);

  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  Camera camera = resolve_camera(o.camera, cloud, /*allow_framing=*/true);

  VisibilitySettings settings;
  settings.mode = VisibilityMode::pixel;
  settings.stages = stages;
  settings.window.k = o.k;
  settings.gaps = o.gaps;
  // Estimated normals also shade the picture; nothing of the cloud is written back.
  cloud.normals = normals_for_visibility(cloud, !o.no_estimate_normals, o.quiet, err, {&camera, 1}).normals;
  VisibilityResult result = compute_visibility(camera, view(cloud), settings);
  if (!o.quiet) print_warnings(result.warnings, err);

  Image image = render_visibility(camera, cloud, result, o.gaps, render);
  write_png(o.output, image);

  if (!o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "render";
    j["input"] = o.input;
    j["points"] = cloud.size();
    j["output"] = o.output;
    j["image"] = {{"width", image.width}, {"height", image.height}};
    j["camera"] = camera_to_json_value(camera);
    j["settings"] = {{"mode", "pixel"}, {"stages", stages_to_json(stages)}, {"gaps", gap_mode_name(o.gaps)},
                     {"k", o.k}, {"splat", o.splat}, {"shading", render.shading}, {"depth_test", render.depth_test}};
    j["stats"] = stats_to_json(result.stats);
    j["warnings"] = result.warnings;
    write_json_file(o.stats_path, j);
  }
  if (!o.quiet)
    out << o.input << ": " << cloud.size() << " points, " << result.stats.visible << " visible, "
        << result.stats.filled << " inserted; " << image.width << "x" << image.height << " -> " << o.output << " ("
        << format_ms(result.stats.ms_total) << " ms)\n";
  return kExitSuccess;
}

}  // namespace pointvis::cli
