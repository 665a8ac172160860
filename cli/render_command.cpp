// `pointvis render`: visibility (pixel mode), then a picture of what the camera sees; or, with
// --cameras / --colmap, one picture per camera. One render_views call (pipeline.h) either way.
#include <cstdio>
#include <filesystem>
#include <ostream>

#include "cli.h"
#include "progress.h"

namespace pointvis::cli {
namespace {

namespace fs = std::filesystem;

std::string view_image_name(std::size_t index, const std::string& format) {
  char name[32];
  std::snprintf(name, sizeof name, "view_%04zu.%s", index, format.c_str());
  return name;
}

nlohmann::json settings_json(const RenderOptions& o, const Stages& stages, const RenderSettings& render) {
  return {{"mode", "pixel"}, {"stages", stages_to_json(stages)}, {"gaps", gap_mode_name(o.gaps)}, {"k", o.k},
          {"splat", o.splat}, {"shading", render.shading}, {"depth_test", render.depth_test}};
}

}  // namespace

int run_render(const RenderOptions& o, std::ostream& out, std::ostream& err) {
  const Stages stages = parse_stages("--stages", o.stages);
  RenderSettings render;
  render.background = parse_color("--background", o.background);
  render.splat_size = o.splat;
  render.splat_shape = o.splat_shape;
  render.shading = !o.no_shading;
  // Without stage 2 nothing decides which point owns a pixel; draw in input order, later over
  // earlier, which shows the points seen through gaps (paper Figure 1).
  render.depth_test = stages.depth;
  const bool many = !o.cameras_path.empty() || !o.colmap_dir.empty();
  if (many) {
    if (o.out_dir.empty()) throw UsageError("--cameras / --colmap draw one image per view: give --out-dir DIR");
    if (!o.output.empty()) throw UsageError("-o is for one camera; with --cameras / --colmap the images go to --out-dir");
    if (!o.camera.camera_path.empty() || !o.camera.eye.empty())
      throw UsageError("--camera / --eye give one camera; --cameras and --colmap give the list, use one or the other");
  } else {
    if (o.output.empty()) throw UsageError("give -o IMAGE (.png or .jpg), or --cameras / --colmap with --out-dir");
    if (!o.out_dir.empty()) throw UsageError("--out-dir goes with a camera list: give --cameras CAMS.json or --colmap DIR");
  }
  prepare_command_outputs({{o.input, "INPUT"}, {o.camera.camera_path, "--camera"}, {o.cameras_path, "--cameras"}},
                          {{o.output, "-o"}, {o.stats_path, "--stats"}}, {{o.out_dir, "--out-dir"}});
  if (!many) image_format_for_path(o.output);  // refuses an extension it cannot write, before any work

  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  NamedCameras cameras;
  if (many)
    cameras = read_camera_list(o.cameras_path, o.colmap_dir);
  else
    cameras.cameras = {resolve_camera(o.camera, cloud, /*allow_framing=*/true)}, cameras.names = {""};

  VisibleMasksSettings settings;
  settings.visibility.mode = VisibilityMode::pixel;
  settings.visibility.stages = stages;
  settings.visibility.window.k = o.k;
  settings.visibility.gaps = o.gaps;
  settings.visibility.threads = o.threads;
  settings.estimate_missing_normals = !o.no_estimate_normals;
  settings.memory_budget = static_cast<std::uint64_t>(o.memory_budget_mib) << 20;
  ProgressLine progress(err, "views", cameras.cameras.size(), many && !o.quiet);
  const VisibleMasksResult result =
      render_views(view(cloud), cameras.cameras, settings, render, [&](std::size_t k, const Image& image, const VisibilityStats&) {
        write_image(many ? (fs::path(o.out_dir) / view_image_name(k, o.image_format)).string() : o.output, image);
        progress.advance();
      });
  progress.finish();
  if (!o.quiet) {
    print_normals_note(result, err);
    print_warnings(result.warnings, err);
  }

  if (many || !o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "render";
    j["input"] = o.input;
    j["points"] = cloud.size();
    j["settings"] = settings_json(o, stages, render);
    j["warnings"] = result.warnings;
    if (many) {
      nlohmann::json views = nlohmann::json::array(), missing = nlohmann::json::array();
      for (std::size_t k = 0; k < cameras.cameras.size(); ++k) {
        nlohmann::json v = {{"index", k}, {"camera", camera_to_json_value(cameras.cameras[k])}};
        if (!cameras.names[k].empty()) v["name"] = cameras.names[k];
        if (result.status[k] == ViewStatus::done) {
          v["file"] = view_image_name(k, o.image_format);
          v["stats"] = stats_to_json(result.stats[k]);
        } else {
          v["status"] = result.status[k] == ViewStatus::failed ? "failed" : "not run";
          missing.push_back(k);
        }
        views.push_back(std::move(v));
      }
      j["complete"] = result.complete();
      j["views_written"] = result.views_done();
      j["views_missing"] = missing;
      j["views"] = std::move(views);
      write_json_file((fs::path(o.out_dir) / "views.json").string(), j);
    } else {
      const Camera& camera = cameras.cameras[0];
      j["output"] = o.output;
      j["image"] = {{"width", camera.width}, {"height", camera.height}};
      j["camera"] = camera_to_json_value(camera);
      j["stats"] = stats_to_json(result.stats[0]);
    }
    if (!o.stats_path.empty() && result.complete()) write_json_file(o.stats_path, j);
  }
  if (!result.complete()) {
    err << "pointvis: " << result.views_done() << " of " << cameras.cameras.size() << " views drawn";
    if (many) err << " (the missing ones are listed in " << (fs::path(o.out_dir) / "views.json").string() << ")";
    err << "\n";
    result.rethrow_if_failed();
  }
  if (!o.quiet) {
    if (many) {
      out << o.input << ": " << cloud.size() << " points, " << cameras.cameras.size() << " views -> " << o.out_dir
          << " (" << format_ms(result.ms_total) << " ms)\n";
    } else {
      const Camera& camera = cameras.cameras[0];
      const VisibilityStats& s = result.stats[0];
      out << o.input << ": " << cloud.size() << " points, " << s.visible << " visible, " << s.filled << " inserted; "
          << camera.width << "x" << camera.height << " -> " << o.output << " (" << format_ms(s.ms_total) << " ms)\n";
    }
  }
  return kExitSuccess;
}

}  // namespace pointvis::cli
