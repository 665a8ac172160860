// `pointvis colorize`: paint a cloud with the colours of the photos of a COLMAP reconstruction,
// each point from the photos whose camera sees it (include/pointvis/colorize.h), and write it out
// with a per-point `views` property (how many photos coloured it).
//
// main.cpp hooks it in through register_colorize_command (below): it adds the subcommand and
// hands back the function to run once CLI11 has parsed the line. Photos are read one at a time,
// so memory holds the cloud and one photo, never the whole photo set.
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
#include "pointvis/colmap.h"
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
  bool no_estimate_normals = false;
  bool quiet = false;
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
  std::error_code ec;
  if (!fs::is_directory(o.images_dir, ec))
    throw_bad_input(in_file(o.images_dir), "not a folder; expected the folder holding the photos named in images.txt");
  require_output_folder(o.output);

  const auto start = std::chrono::steady_clock::now();
  PointCloud cloud = read_cloud_with_status(o.input, o.quiet, err);
  const ColmapModel model = read_colmap_text(o.colmap_dir);
  if (model.images.empty())
    throw_bad_input(in_file((fs::path(model.directory) / "images.txt").string()),
                    "lists no images; expected at least one registered image");

  // Progress goes to a terminal only: a log file or a pipe gets the summary alone.
  const bool progress = !o.quiet && &err == &std::cerr && stderr_is_terminal();
  // A scan without normals gets estimated ones, turned piece by piece to face what the photos see,
  // so that back-point removal keeps the far side of an object from taking the colours of its
  // near side. They are used here only; the output keeps the input's.
  std::vector<Camera> photo_cameras;
  for (const ColmapImage& image : model.images) photo_cameras.push_back(image.camera);
  const std::vector<Vec3f> normals = normals_for_visibility(cloud, !o.no_estimate_normals, o.quiet, err, photo_cameras).normals;
  PointsView points = view(cloud);
  points.normals = normals;
  ColorAccumulator acc = make_color_accumulator(cloud.size());
  std::vector<std::string> warnings;
  std::size_t used_views = 0;
  for (std::size_t v = 0; v < model.images.size(); ++v) {
    const ColmapImage& entry = model.images[v];
    const std::string path = (fs::path(o.images_dir) / entry.name).string();
    if (o.skip_missing && !fs::is_regular_file(path, ec)) {
      warnings.push_back("skipped image " + std::to_string(entry.image_id) + ": " + path + " does not exist");
      continue;
    }
    const Image image = read_image(path);
    if (image.width != entry.camera.width || image.height != entry.camera.height)
      throw_bad_input(in_file(path), "is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                         " pixels; expected " + std::to_string(entry.camera.width) + "x" +
                                         std::to_string(entry.camera.height) + " as camera " +
                                         std::to_string(entry.camera_id) + " of the COLMAP model says "
                                         "(photos resized after the reconstruction?)");
    const ColorizeViewStats s = add_view_colors(acc, points, entry.camera, image, settings, v);
    ++used_views;
    if (progress)
      err << "pointvis: view " << v + 1 << "/" << model.images.size() << " " << entry.name << ": " << s.visible
          << " visible, " << s.coloured << " coloured (" << format_ms(s.ms) << " ms)\n";
  }
  ColorizeResult result = finish_colors(acc, points, settings);

  const bool had_colors = cloud.has_colors();
  std::vector<double> views(result.views.begin(), result.views.end());
  cloud.colors = std::move(result.colors);
  std::erase_if(cloud.extra, [](const ScalarAttribute& a) { return a.name == "views"; });
  cloud.extra.push_back({"views", ScalarType::uint16, std::move(views)});
  write_point_cloud(o.output, cloud);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  if (!o.quiet) {
    for (const auto& w : result.warnings) warnings.push_back(w);
    print_warnings(warnings, err);
    const std::size_t unseen = cloud.size() - result.coloured_count;
    std::size_t samples = 0;
    for (auto c : result.views) samples += c;
    char mean[32];
    std::snprintf(mean, sizeof mean, "%.1f",
                  result.coloured_count > 0 ? static_cast<double>(samples) / static_cast<double>(result.coloured_count)
                                            : 0.0);
    const bool kept = had_colors && !settings.flag_unseen;
    out << o.input << ": " << cloud.size() << " points, " << result.coloured_count << " coloured from " << used_views
        << " photos (" << mean << " per coloured point), " << unseen << " seen by none ("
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
  auto o = std::make_shared<ColorizeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "colorize", "Colour a point cloud from the photos of a COLMAP reconstruction, each point only from photos that see it");
  cmd->add_option("CLOUD", o->input, "Point cloud (.ply, .las, .pcd, .xyz, ...)")->required();
  cmd->add_option("--colmap", o->colmap_dir,
                  "COLMAP text model folder (cameras.txt, images.txt), or a project folder with sparse/0")
      ->required();
  cmd->add_option("--images", o->images_dir, "Folder of the photos; images.txt names them relative to it")->required();
  cmd->add_option("-o,--output", o->output, "Output cloud (.ply gets a uint16 'views' property per point)")->required();
  cmd->add_option("--unseen-color", o->unseen_color,
                  "Colour r,g,b of points no photo sees, when the cloud has no colours (or with --flag-unseen)")
      ->capture_default_str();
  cmd->add_flag("--flag-unseen", o->flag_unseen, "Paint unseen points --unseen-color even when the cloud has colours");
  cmd->add_option("--margin", o->margin,
                  "Pixels around an occluding edge from which a photo does not colour the surface behind")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  cmd->add_option("--k", o->k, "Window filter k: hide points behind depth jumps of more than 1/k of their depth")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--skip-missing", o->skip_missing,
                "Skip images of the model missing under --images (with a warning) instead of failing");
  cmd->add_flag("--no-estimate-normals", o->no_estimate_normals,
                "For a cloud without normals, skip back-point removal instead of estimating normals");
  cmd->add_flag("-q,--quiet", o->quiet, "No progress, summary or warnings");
  *run = [o](std::ostream& out, std::ostream& err) { return run_colorize(*o, out, err); };
  return cmd;
}

}  // namespace pointvis::cli
