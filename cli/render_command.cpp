// `pointvis render`: visibility (pixel mode), then a picture of what the camera sees; or, with
// --cameras / --colmap, one picture per camera. One render_views call (pipeline.h) either way.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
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

nlohmann::json settings_json(const RenderOptions& o, const Stages& stages, const RenderSettings& render,
                             const std::vector<ScreenScale>& scales) {
  nlohmann::json j = {{"mode", "pixel"}, {"stages", stages_to_json(stages)}, {"gaps", gap_mode_name(o.gaps)}, {"k", o.k},
                      {"splat", o.splat}, {"shading", render.shading}, {"depth_test", render.depth_test}};
  if (!scales.empty()) j["splat_used"] = scales[0].splat_size, j["pixel_scale"] = scales[0].pixel_scale;
  if (!o.color_by.empty()) j["color_by"] = o.color_by;
  return j;
}

// --color-by: the per-point values the name asks for, coloured, with their legend (color_map.h).
PointColoring coloring_for(const RenderOptions& o, const PointCloud& cloud) {
  if (o.color_by == "visible") {
    if (o.mask_path.empty())
      throw UsageError("--color-by visible needs --mask FILE: a mask of the input's points (`pointvis visible --mask`, "
                       "or a view_NNNN.bits of `visible --out-dir`)");
    return color_by_mask(read_point_mask(o.mask_path, cloud.size()), fs::path(o.mask_path).filename().string() + ":");
  }
  if (o.color_by == "view_count" && !o.view_count_path.empty())
    return color_by_values(read_view_counts(o.view_count_path, cloud.size()), "view count");
  if (o.color_by == "view_count" && std::none_of(cloud.extra.begin(), cloud.extra.end(),
                                                 [](const ScalarAttribute& a) { return a.name == "view_count"; }))
    throw UsageError("--color-by view_count needs --view-count FILE (what `visible --view-count` wrote), or an INPUT "
                     "with a view_count property");
  return color_by_values(point_property(cloud, o.color_by), o.color_by);
}

}  // namespace

int run_render(const RenderOptions& o, std::ostream& out, std::ostream& err) {
  const Stages stages = parse_stages("--stages", o.stages);
  RenderSettings render;
  render.background = parse_color("--background", o.background);
  render.splat_size = o.splat;  // 0: from the point spacing, per view (render_views)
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
  if (o.color_by.empty() && (!o.mask_path.empty() || !o.view_count_path.empty()))
    throw UsageError("--mask and --view-count give the values of --color-by visible / view_count: add --color-by");
  if (!o.mask_path.empty() && o.color_by != "visible") throw UsageError("--mask goes with --color-by visible");
  if (!o.view_count_path.empty() && o.color_by != "view_count")
    throw UsageError("--view-count goes with --color-by view_count");
  prepare_command_outputs({{o.input, "INPUT"}, {o.camera.camera_path, "--camera"}, {o.cameras_path, "--cameras"},
                           {o.mask_path, "--mask"}, {o.view_count_path, "--view-count"}},
                          {{o.output, "-o"}, {o.stats_path, "--stats"}}, {{o.out_dir, "--out-dir"}});
  if (!many) image_format_for_path(o.output);  // refuses an extension it cannot write, before any work

  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  PointColoring coloring;
  if (!o.color_by.empty()) {
    coloring = coloring_for(o, cloud);
    cloud.colors = coloring.colors;
    // Lighting still shows the shape, but a highlight would shift the colours off the map.
    render.material.specular = 0;
  }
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
  settings.memory_budget = o.memory_budget.empty() ? 0 : parse_byte_size("--memory-budget", o.memory_budget);
  StepProgressLines steps(err, progress_mode(o.quiet, o.progress, err));
  settings.progress = steps.callback();
  std::vector<ScreenScale> scales;
  // The images are written on a thread of their own, so that no view waits for a file's flush.
  FileWriteQueue images;
  VisibleMasksResult result = render_closed_views(
      view(cloud), cameras.cameras, settings, render,
      [&](std::size_t k, const Image& image, const VisibilityStats&) {
        const std::string path = many ? (fs::path(o.out_dir) / view_image_name(k, o.image_format)).string() : o.output;
        if (o.color_by.empty()) {
          images.write(path, encode_image(path, image), k);
        } else {
          Image with_legend = image;
          draw_legend(with_legend, coloring.legend);
          images.write(path, encode_image(path, with_legend), k);
        }
      },
      &scales);
  record_failed_writes(images.finish(), result);
  steps.finish();
  if (!o.quiet) {
    print_normals_note(result, err);
    print_warnings(result.warnings, err);
  }

  if (many || !o.stats_path.empty()) {
    nlohmann::json j;
    j["command"] = "render";
    j["input"] = o.input;
    j["points"] = cloud.size();
    j["settings"] = settings_json(o, stages, render, scales);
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
  if (!o.quiet && !o.color_by.empty() && o.color_by != "visible")
    out << "coloured by " << o.color_by << ": " << legend_number(coloring.legend.range.lo, coloring.legend.integers)
        << " (dark purple) to " << legend_number(coloring.legend.range.hi, coloring.legend.integers) << " (yellow)"
        << (coloring.legend.swatches.empty() ? "" : ", one colour per value") << "\n";
  if (!o.quiet) {
    if (many) {
      out << o.input << ": " << cloud.size() << " points, " << cameras.cameras.size() << " views -> " << o.out_dir
          << " (" << format_ms(result.ms_total) << " ms)\n";
    } else {
      const Camera& camera = cameras.cameras[0];
      const VisibilityStats& s = result.stats[0];
      out << o.input << ": " << cloud.size() << " points, " << s.visible << " visible, " << s.filled << " inserted; "
          << camera.width << "x" << camera.height << ", splat " << scales[0].splat_size << " -> " << o.output << " ("
          << format_ms(s.ms_total) << " ms)\n";
    }
  }
  return kExitSuccess;
}

}  // namespace pointvis::cli
