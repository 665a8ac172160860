// `pointvis colorize`: paint a cloud with the colours of the photos of a COLMAP reconstruction,
// each point from the photos whose camera sees it (include/pointvis/colorize.h), and write it out
// with a per-point `views` property (how many photos coloured it).
//
// main.cpp hooks it in through register_colorize_command (below): it adds the subcommand and
// hands back the function to run once CLI11 has parsed the line. The work is one library call,
// colorize_colmap (colorize.h).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "progress.h"
#include "pointvis/colorize.h"

namespace pointvis::cli {
namespace {

namespace fs = std::filesystem;

struct ColorizeOptions {
  std::string input, colmap_dir, images_dir, output;
  std::string unseen_color = "255,0,255";
  bool flag_unseen = false;
  int margin = ColorizeSettings{}.occlusion_margin_px;
  double k = WindowFilterSettings{}.k;
  bool skip_missing = false;
  bool allow_outside_images = false;
  bool no_estimate_normals = false;
  bool quiet = false;
  bool progress = false;  ///< --progress
};

std::string rgb_text(Rgb8 c) {
  return std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b);
}


int run_colorize(const ColorizeOptions& o, std::ostream& out, std::ostream& err) {
  ColorizeSettings settings;
  settings.unseen_color = parse_color("--unseen-color", o.unseen_color);
  settings.flag_unseen = o.flag_unseen;
  settings.occlusion_margin_px = o.margin;
  settings.visibility.window.k = o.k;
  settings.estimate_missing_normals = !o.no_estimate_normals;
  ColmapPhotoSettings photos;
  photos.skip_missing = o.skip_missing;
  photos.allow_outside_folder = o.allow_outside_images;
  prepare_command_outputs({{o.input, "INPUT"}, {(fs::path(o.colmap_dir) / "cameras.txt").string(), "--colmap"},
                           {(fs::path(o.colmap_dir) / "images.txt").string(), "--colmap"}},
                          {{o.output, "-o"}});

  const auto start = std::chrono::steady_clock::now();
  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  // A line per photo, on a terminal or with --progress: a log file or a pipe gets the summary alone.
  const bool progress = progress_mode(o.quiet, o.progress, err) != ProgressMode::off;
  const ColmapColorizeResult result = colorize_colmap(
      view(cloud), o.colmap_dir, o.images_dir, settings, photos,
      [&](std::size_t v, std::size_t views, const ColorizeViewStats& s) {
        if (progress && !s.skipped)
          err << "pointvis: view " << v + 1 << "/" << views << " " << s.photo << ": " << s.visible << " visible, "
              << s.coloured << " coloured (" << format_ms(s.ms) << " ms)\n";
      });
  const ColorizeResult& colors = result.colors;

  const bool had_colors = cloud.has_colors();
  cloud.colors = colors.colors;
  std::erase_if(cloud.extra, [](const ScalarAttribute& a) { return a.name == "views"; });
  cloud.extra.push_back({"views", ScalarType::uint16, std::vector<double>(colors.views.begin(), colors.views.end())});
  write_point_cloud(o.output, cloud);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  if (!o.quiet) {
    print_warnings(colors.warnings, err);
    const std::size_t unseen = cloud.size() - colors.coloured_count;
    std::size_t samples = 0;
    for (auto c : colors.views) samples += c;
    char mean[32];
    std::snprintf(mean, sizeof mean, "%.1f",
                  colors.coloured_count > 0 ? static_cast<double>(samples) / static_cast<double>(colors.coloured_count)
                                            : 0.0);
    const bool kept = had_colors && !settings.flag_unseen;
    out << o.input << ": " << cloud.size() << " points, " << colors.coloured_count << " coloured from "
        << result.photos_used << " photos (" << mean << " per coloured point), " << unseen << " seen by none ("
        << (kept ? std::string("kept their colour") : "painted " + rgb_text(settings.unseen_color)) << "), in "
        << format_ms(ms) << " ms -> " << o.output << "\n";
  }
  return kExitSuccess;
}

}  // namespace

/// Adds `colorize` to `app` (declared in cli.h); after app.parse(), when the returned subcommand was
/// parsed, `*run` runs it (summary to `out`, warnings and per-view progress to `err`) and returns
/// the exit code. Failures are thrown (UsageError, pointvis::Error) for main's handlers.
CLI::App* register_colorize_command(CLI::App& app, CommandRunner* run) {
  const auto [cmd, o] = add_command<ColorizeOptions>(
      app, run, "colorize",
      "Colour a point cloud from the photos of a COLMAP reconstruction, each point only from photos that see it",
      run_colorize);
  cmd->add_option("CLOUD", o->input, std::string("Point cloud (") + kCloudFormats + ")")->required();
  cmd->add_option("--colmap", o->colmap_dir,
                  "COLMAP text model folder (cameras.txt, images.txt), or a project folder with sparse/0")
      ->required();
  cmd->add_option("--images", o->images_dir, "Folder of the photos; images.txt names them relative to it")->required();
  cmd->add_option("-o,--output", o->output,
                  "Output cloud (.ply, .pcd, .las, .xyz, .txt; .ply and .pcd get a uint16 'views' property per point)")
      ->required();
  cmd->add_option("--unseen-color", o->unseen_color,
                  "Colour r,g,b of points no photo sees, when the cloud has no colours (or with --flag-unseen)")
      ->capture_default_str();
  cmd->add_flag("--flag-unseen", o->flag_unseen, "Paint unseen points --unseen-color even when the cloud has colours");
  cmd->add_option("--margin", o->margin,
                  "Pixels around an occluding edge from which a photo does not colour the surface behind")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  add_k(cmd, &o->k);
  cmd->add_flag("--skip-missing", o->skip_missing,
                "Skip images of the model missing under --images (with a warning) instead of failing");
  cmd->add_flag("--allow-outside-images", o->allow_outside_images,
                "Read photos whose names in images.txt lead outside --images (an absolute path or ../); refused "
                "otherwise");
  add_no_estimate_normals(cmd, &o->no_estimate_normals);
  cmd->add_flag("-q,--quiet", o->quiet, "No progress, summary or warnings");
  add_progress_flag(*cmd, o->progress);
  return cmd;
}

}  // namespace pointvis::cli
