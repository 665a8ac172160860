// `pointvis`: the command line over the library. This file only declares options (CLI11) and maps
// failures to exit codes; the subcommands live in *_command.cpp.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <exception>
#include <functional>
#include <iostream>
#include <map>
#include <new>
#include <string>
#include <vector>

#include "cli.h"
#include "progress.h"

#ifndef POINTVIS_VERSION
#define POINTVIS_VERSION "unknown"
#endif

namespace pointvis::cli {
namespace {

const std::map<std::string, GapMode> kGapModes{{"hide", GapMode::hide}, {"fill", GapMode::fill}, {"mark", GapMode::mark}};
const std::map<std::string, VisibilityMode> kVisibilityModes{{"pixel", VisibilityMode::pixel},
                                                             {"surface", VisibilityMode::surface}};
const std::map<std::string, SplatShape> kSplatShapes{{"square", SplatShape::square}, {"disk", SplatShape::disk}};
const std::map<std::string, SampleNormals> kSampleNormals{{"face", SampleNormals::face},
                                                          {"interpolated", SampleNormals::interpolated}};

void add_camera_options(CLI::App* app, CameraOptions* c) {
  const char* group = "Camera";
  app->add_option("--camera", c->camera_path, "Camera JSON file (look-at or intrinsics form, see docs/cli.md)")
      ->group(group);
  app->add_option("--eye", c->eye, "Camera position x,y,z")->group(group);
  app->add_option("--target", c->target, "Point looked at x,y,z (default: the bounding-box centre)")->group(group);
  app->add_option("--up", c->up, "Up direction x,y,z (default 0,1,0)")->group(group);
  app->add_option("--fov", c->fov, "Vertical field of view in degrees (default 40)")->group(group);
  app->add_option("--size", c->size, "Image size WxH in pixels (default 1024x1024)")->group(group);
}

/// An option taking one of the names in `choices`; the default shown is the name of `*target`.
template <class Enum>
CLI::Option* add_choice(CLI::App* app, const std::string& name, Enum* target, const std::map<std::string, Enum>& choices,
                        const std::string& description) {
  std::vector<std::string> names;
  std::string shown_default;
  for (const auto& [key, value] : choices) {
    names.push_back(key);
    if (value == *target) shown_default = key;
  }
  return app
      ->add_option_function<std::string>(
          name, [target, &choices](const std::string& value) { *target = choices.at(value); }, description)
      ->check(CLI::IsMember(names).description(""))
      ->type_name(CLI::detail::join(names, "|"))
      ->default_str(shown_default);
}

void add_threads(CLI::App* app, int* threads) {
  app->add_option("--threads", *threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
}

void add_memory_budget(CLI::App* app, std::string* size) {
  app->add_option("--memory-budget", *size,
                  "Memory to stay within, e.g. 4G, 512M or a byte count (default: half the RAM): fewer views run at "
                  "once when they would not fit, and `visible` streams a cloud whose in-memory run would need more");
}
/// The name of `names` closest to `typed` (edit distance, at most 2 edits or a third of its length),
/// or empty when none is that close.
std::string nearest_name(const std::string& typed, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, typed.size() / 3) + 1;
  for (const std::string& name : names) {
    std::vector<std::size_t> row(name.size() + 1);
    for (std::size_t j = 0; j <= name.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= typed.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= name.size(); ++j) {
        const std::size_t above = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (typed[i - 1] == name[j - 1] ? 0 : 1)});
        diagonal = above;
      }
    }
    if (row[name.size()] < best_distance) {
      best_distance = row[name.size()];
      best = name;
    }
  }
  return best;
}

/// A first argument that is no option and no subcommand: say so and suggest the nearest one.
bool unknown_subcommand(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return false;
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
  const std::string typed = argv[1];
  if (std::find(names.begin(), names.end(), typed) != names.end()) return false;
  const std::string near = nearest_name(typed, names);
  std::cerr << "pointvis: error: unknown command '" << typed << "'"
            << (near.empty() ? "" : "; did you mean '" + near + "'?") << " (commands: " << CLI::detail::join(names, ", ")
            << "; see pointvis --help)\n";
  return true;
}

int run(int argc, char** argv) {
  CLI::App app("pointvis: which points of a point cloud a camera sees, and pictures of them.", "pointvis");
  app.set_version_flag("--version", std::string("pointvis ") + POINTVIS_VERSION);
  app.footer(kExitCodesFooter);
  app.require_subcommand(1);

  RenderOptions render;
  CLI::App* render_cmd = add_subcommand(app, "render", "Compute visibility and render what the camera sees to a PNG or JPEG");
  render_cmd->add_option("INPUT", render.input, std::string("Point cloud or mesh (") + kCloudFormats + ")")->required();
  render_cmd->add_option("-o,--output", render.output, "Output image: .png, .jpg or .jpeg");
  add_camera_options(render_cmd, &render.camera);
  render_cmd->add_option("--cameras", render.cameras_path,
                         "Many views: a JSON list of cameras (the --camera format); needs --out-dir")->group("Camera");
  render_cmd->add_option("--colmap", render.colmap_dir,
                         "Many views: the cameras of a COLMAP text model (cameras.txt, images.txt); needs --out-dir")
      ->group("Camera");
  render_cmd->add_option("--out-dir", render.out_dir, "Many views: folder for one image per view (view_0000.png, ...) and views.json");
  render_cmd->add_option("--image-format", render.image_format, "Many views: png or jpg")
      ->check(CLI::IsMember({"png", "jpg"}))
      ->capture_default_str();
  add_k(render_cmd, &render.k);
  add_choice(render_cmd, "--gaps", &render.gaps, kGapModes,
             "Window-hidden points: hide, fill (inserted points) or mark (pink)");
  render_cmd->add_option("--stages", render.stages,
                         "Stages to run, a subset of back_points,depth,window ('cull' is accepted for back_points)")
      ->capture_default_str();
  render_cmd->add_option("--splat", render.splat,
                         "Splat size in pixels; 0: from the point spacing on screen, so the surface looks closed")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  render_cmd->add_option("--color-by", render.color_by,
                         "Colour points by 'visible' (needs --mask), 'view_count' (--view-count, or the input's "
                         "property) or any numeric vertex property (x, y, z, intensity, ...), with a legend");
  render_cmd->add_option("--mask", render.mask_path,
                         "--color-by visible: a mask of the input's points (visible --mask text, or a .bits file)");
  render_cmd->add_option("--view-count", render.view_count_path,
                         "--color-by view_count: the counts `visible --view-count` wrote (.ply or text)");
  add_choice(render_cmd, "--splat-shape", &render.splat_shape, kSplatShapes, "Splat shape");
  render_cmd->add_flag("--no-shading", render.no_shading, "Flat colours instead of lighting");
  render_cmd->add_option("--background", render.background, "Background colour r,g,b")->capture_default_str();
  render_cmd->add_option("--stats", render.stats_path, "Write counts, timings and the camera as JSON");
  add_no_estimate_normals(render_cmd, &render.no_estimate_normals);
  add_threads(render_cmd, &render.threads);
  add_memory_budget(render_cmd, &render.memory_budget);
  render_cmd->add_flag("-q,--quiet", render.quiet, "No summary line, no warnings and no progress lines");
  add_progress_flag(*render_cmd, render.progress);

  VisibleOptions visible;
  CLI::App* visible_cmd = add_subcommand(app, "visible", "Per-point visibility: a PLY property, a mask file, stats");
  visible_cmd->add_option("INPUT", visible.input, std::string("Point cloud or mesh (") + kCloudFormats + ")")->required();
  visible_cmd->add_option("-o,--output", visible.output, "Output PLY with a uchar 'visible' vertex property");
  visible_cmd->add_option("--mask", visible.mask_path, "Output text file: one line per input point, 1 or 0");
  visible_cmd->add_option("--stats", visible.stats_path, "Write counts, timings and the camera as JSON");
  visible_cmd->add_option("--preview", visible.preview_path,
                          "Output image (.png, .jpg): the view, visible points in colour, hidden ones grey");
  add_camera_options(visible_cmd, &visible.camera);
  add_choice(visible_cmd, "--mode", &visible.mode, kVisibilityModes,
             "pixel (one point per pixel) or surface (every point on the seen surface)");
  add_k(visible_cmd, &visible.k);
  visible_cmd->add_option("--stages", visible.stages,
                          "Stages to run, a subset of back_points,depth,window ('cull' is accepted for back_points)")
      ->capture_default_str();
  CLI::Option* tolerance = visible_cmd->add_option(
      "--tolerance", visible.tolerance, "Surface mode: depth tolerance in world units (0 = from the point spacing)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  add_no_estimate_normals(visible_cmd, &visible.no_estimate_normals);
  add_no_measure_noise(visible_cmd, &visible.no_measure_noise);
  visible_cmd->add_option("--sensors", visible.sensors_path,
                          "A scan without normals: a JSON list of where it was taken from, [[x, y, z], ...] or "
                          "[{\"id\": N, \"position\": [x, y, z]}, ...] (world coordinates); the estimated normals face "
                          "the sensor that measured each point instead of being voted per view (docs/cli.md)");
  visible_cmd->add_option("--sensor-property", visible.sensor_property,
                          "With --sensors: the per-point property holding each point's sensor id (default: 'sensor', "
                          "else 'point_source_id'; none needed for one sensor)");
  visible_cmd->add_option("--cameras", visible.cameras_path,
                          "Many views: a JSON list of cameras (the --camera format); with --out-dir, --view-count or --stats");
  visible_cmd->add_option("--colmap", visible.colmap_dir,
                          "Many views: the cameras of a COLMAP text model (cameras.txt, images.txt); as --cameras");
  visible_cmd->add_option("--out-dir", visible.out_dir,
                          "Many views: folder for one mask per view (view_0000.bits, ...) and views.json");
  visible_cmd->add_option("--view-count", visible.view_count_path,
                          "Many views: per point, how many views see it (.ply: a 'view_count' property; else text)");
  visible_cmd->add_option("--mask-format", visible.mask_format,
                          "Many views: 'bits' (1 bit per point, LSB first) or 'text' (one 0/1 line per point)")
      ->check(CLI::IsMember({"bits", "text"}))
      ->capture_default_str();
  add_threads(visible_cmd, &visible.threads);
  add_memory_budget(visible_cmd, &visible.memory_budget);
  visible_cmd->add_flag("-q,--quiet", visible.quiet, "No summary line, no warnings and no progress lines");
  add_progress_flag(*visible_cmd, visible.progress);
  visible_cmd->add_option("--point-spacing", visible.point_spacing,
                          "Surface mode: the cloud's point spacing in world units (0 = estimated; views.json records it)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  const char* scale = "Large clouds";
  visible_cmd->add_flag("--stream", visible.stream,
                        "Read the cloud in chunks, never whole: two passes over the file per batch of views "
                        "(.ply, .las, .xyz; normals are not estimated)")
      ->group(scale);
  visible_cmd->add_option("--chunk-points", visible.chunk_points, "Points read and projected at a time when streaming")
      ->check(CLI::Range(std::size_t{8}, std::size_t{1} << 28))
      ->capture_default_str()
      ->group(scale);
  visible_cmd->add_option("--distribute", visible.distribute,
                          "Under mpirun: split the points or the views between processes (auto: by the rule of "
                          "docs/performance.md)")
      ->check(CLI::IsMember({"auto", "points", "views"}))
      ->capture_default_str()
      ->group(scale);

  SampleOptions sample;
  CLI::App* sample_cmd = add_subcommand(app, "sample", "Turn a mesh into a point cloud");
  sample_cmd->add_option("MESH", sample.mesh, "Triangle mesh (.ply, .obj)")->required();
  sample_cmd->add_option("-o,--output", sample.output,
                         "Output point cloud (.ply, .xyz, .txt, .pcd, .las); a .ply with -n is written as the points are "
                         "made, so any N fits")
      ->required();
  CLI::Option* vertices = sample_cmd->add_flag("--vertices", sample.vertices, "Take the mesh's vertices (as the paper did)");
  CLI::Option* count = sample_cmd->add_option("-n,--count", sample.count, "Sample N points uniformly over the surface area")
                           ->check(CLI::Range(std::size_t{1}, kMaxStreamedSampleCount));
  CLI::Option* seed = sample_cmd->add_option("--seed", sample.seed, "Random seed for -n")->capture_default_str();
  CLI::Option* normals = add_choice(sample_cmd, "--normals", &sample.normals, kSampleNormals, "Normals of the samples");
  vertices->excludes(count);
  seed->needs(count);
  normals->needs(count);
  sample_cmd->add_flag("--no-normals", sample.no_normals, "Write positions only (with -n)");
  sample_cmd->add_flag("-q,--quiet", sample.quiet, "No summary line");

  FiguresOptions figures;
  CLI::App* figures_cmd =
      add_subcommand(app, "figures", "Render the paper's figure sequence (Figures 1, 4, 6, 7, 8) with an index.html");
  figures_cmd->add_option("INPUT", figures.inputs, "Models (default: the bundled dragon_res2.ply and spot.ply)");
  figures_cmd->add_option("-o,--output", figures.output_dir, "Output folder (created if missing)")->required();
  figures_cmd->add_option("--size", figures.size, "Image size WxH in pixels (default 1024x1024)");
  add_k(figures_cmd, &figures.k);
  figures_cmd->add_option("--pixel-scale", figures.pixel_scale,
                          "Image pixels per visibility pixel (0: from the point spacing, about one point per pixel)")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  figures_cmd->add_flag("-q,--quiet", figures.quiet, "No progress lines and no warnings");

  int normals_exit_code = kExitSuccess;
  CLI::App* normals_cmd = register_normals_command(app, std::cout, std::cerr, &normals_exit_code);
  // Subcommands whose options live in their own files, run after parsing.
  struct Registered {
    CLI::App* command;
    CommandRunner run;
  };
  std::vector<Registered> registered(4);
  registered[0].command = register_eval_command(app, &registered[0].run);
  registered[1].command = register_colorize_command(app, &registered[1].run);
  registered[2].command = register_bench_command(app, &registered[2].run, argc > 0 ? argv[0] : "");
  registered[3].command = register_view_command(app, &registered[3].run);

  if (unknown_subcommand(app, argc, argv)) return kExitUsage;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string help = "pointvis --help";
    for (const CLI::App* sub : app.get_subcommands())
      if (sub->parsed()) help = "pointvis " + sub->get_name() + " --help";
    std::cerr << "pointvis: error: " << e.what() << " (see " << help << ")\n";
    return kExitUsage;
  }
  visible.tolerance_given = tolerance->count() > 0;
  sample.count_given = count->count() > 0;

  if (render_cmd->parsed()) return run_render(render, std::cout, std::cerr);
  if (visible_cmd->parsed()) return run_visible(visible, std::cout, std::cerr);
  if (sample_cmd->parsed()) return run_sample(sample, std::cout, std::cerr);
  if (normals_cmd->parsed()) return normals_exit_code;
  for (auto& r : registered)
    if (r.command->parsed()) return r.run(std::cout, std::cerr);
  if (figures_cmd->parsed()) return run_figures(figures, argc > 0 ? argv[0] : "", std::cout, std::cerr);
  return kExitUsage;  // require_subcommand(1) makes this unreachable
}

}  // namespace
}  // namespace pointvis::cli

int main(int argc, char** argv) {
  using namespace pointvis::cli;
  // An interrupted command (Ctrl-C, kill) leaves no temporary files behind.
  pointvis::remove_temporary_files_on_signals();
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "pointvis: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const pointvis::Error& e) {
    return report_error(e, std::cerr);
  } catch (const std::bad_alloc&) {
    std::cerr << "pointvis: error: out of memory\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "pointvis: error: " << e.what() << "\n";
    return kExitFailure;
  } catch (...) {
    std::cerr << "pointvis: error: unknown failure\n";
    return kExitFailure;
  }
}
