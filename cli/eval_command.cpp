// `pointvis eval`: visibility operators scored against ground truth (issue 3): one run_eval call
// (eval.h), which samples a mesh (or takes its vertices), ray-casts the truth per view, runs the
// library's operators and any external masks on exactly the same points and cameras, and writes
// eval.json, eval.md, index.html with error images and an F1-vs-density plot, points.ply and
// cameras.json. This file turns the options into EvalSettings and prints the table.
//
// main.cpp hooks it in through register_eval_command (cli.h): it adds the subcommand and hands back
// the function to run once CLI11 has parsed the line.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "cli.h"
#include "pointvis/eval.h"
#include "pointvis/report.h"

namespace pointvis::cli {

namespace {

namespace fs = std::filesystem;

constexpr int kDefaultSphereViews = 6;
constexpr int kDefaultCloseUps = 2;

struct EvalOptions {
  std::string mesh, labels, scan, output_dir, size;
  std::size_t points = EvalSettings{}.points;
  bool vertices = false;
  std::uint64_t seed = 1;
  int views = kDefaultSphereViews;
  int close_ups = kDefaultCloseUps;
  std::vector<std::string> cameras;
  double fov = kDefaultFovDeg;
  double k = WindowFilterSettings{}.k;
  std::vector<std::string> operator_masks;
  double noise = 0;
  double outliers = 0;
  bool alternatives = false;
  bool nonuniform = false;
  bool no_normals = false;
  double tolerance = GroundTruthSettings{}.relative_tolerance;
  int threads = 0;
  bool no_images = false;
  bool write_labels = false;
  int image_splat = 0;  ///< 0: from the point spacing on screen, per view
  bool quiet = false;
};

/// Which options the user typed (CLI11 knows; the run needs it for defaults and conflicts).
struct GivenOptions {
  CLI::Option *points, *vertices, *seed, *views, *close_ups, *noise, *nonuniform, *tolerance, *threads,
      *write_labels, *size, *fov;
  bool given(const CLI::Option* o) const { return o->count() > 0; }
};

std::string fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::vector<ExternalOperator> parse_operator_masks(const std::vector<std::string>& specs) {
  std::vector<ExternalOperator> result;
  for (const auto& spec : specs) {
    auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw UsageError("--operator-mask expects NAME=MASK.txt (MASK may hold {view}, the view index); got '" + spec + "'");
    result.push_back({spec.substr(0, eq), spec.substr(eq + 1)});
  }
  return result;
}

EvalSettings settings_from(const EvalOptions& o, const GivenOptions& given) {
  const bool labels_mode = !o.labels.empty();
  if (!o.scan.empty()) {
    if (labels_mode || !o.mesh.empty() || !o.cameras.empty())
      throw UsageError("--scan SPEC.json holds the scan, its views and their truth; give it without MESH, --labels or --camera");
    for (const auto& [name, option] :
         {std::pair{"--points", given.points}, {"--vertices", given.vertices}, {"--views", given.views},
          {"--close-ups", given.close_ups}, {"--noise", given.noise}, {"--nonuniform", given.nonuniform},
          {"--size", given.size}, {"--fov", given.fov}})
      if (given.given(option)) throw UsageError(std::string(name) + " applies to a sampled mesh; --scan SPEC.json fixes the points and views");
  } else if (labels_mode && !o.mesh.empty())
    throw UsageError("give MESH (ground truth by ray casting) or --labels GT.ply (ground truth read), not both");
  if (!labels_mode && o.mesh.empty() && o.scan.empty())
    throw UsageError("nothing to evaluate: give MESH, --scan SPEC.json, or --labels GT.ply --camera CAM.json");
  if (labels_mode) {
    for (const auto& [name, option] :
         {std::pair{"--points", given.points}, {"--vertices", given.vertices}, {"--seed", given.seed},
          {"--views", given.views}, {"--close-ups", given.close_ups}, {"--noise", given.noise},
          {"--nonuniform", given.nonuniform}, {"--tolerance", given.tolerance}, {"--threads", given.threads},
          {"--write-labels", given.write_labels}, {"--size", given.size}, {"--fov", given.fov}})
      if (given.given(option))
        throw UsageError(std::string(name) + " applies to a mesh; with --labels the points, their truth and the "
                                             "camera come from the files");
    if (o.cameras.empty()) throw UsageError("--labels needs --camera CAM.json: the view the labels were made for");
    if (lower_extension(o.labels) != ".ply")
      throw UsageError("--labels must name a .ply file with a 'uchar visible' vertex property; got '" + o.labels + "'");
  }
  if (o.output_dir.empty() && o.write_labels) throw UsageError("--write-labels writes into the output folder; give -o DIR");
  EvalSettings s;
  s.mesh = o.mesh;
  s.labels = o.labels;
  s.scan = o.scan;
  s.outliers = o.outliers;
  s.alternatives = o.alternatives;
  s.points = o.points;
  s.vertices = o.vertices;
  s.seed = o.seed;
  s.noise = o.noise;
  s.nonuniform = o.nonuniform;
  s.remove_normals = o.no_normals;
  s.truth.relative_tolerance = o.tolerance;
  s.threads = o.threads;
  s.camera_files = o.cameras;
  // Generated views: the defaults (6 on the sphere, 2 close-ups) without camera files; a count the
  // user gives is what it says (--views 2 alone is 2 views, no close-ups added).
  const bool views_given = given.given(given.views), close_ups_given = given.given(given.close_ups);
  const bool defaults = !views_given && !close_ups_given && o.cameras.empty();
  s.sphere_views = defaults || views_given ? o.views : 0;
  s.close_ups = defaults || close_ups_given ? o.close_ups : 0;
  apply_size_option(o.size, &s.width, &s.height);
  s.fov_y_deg = o.fov;
  s.paper_k = o.k;
  s.external = parse_operator_masks(o.operator_masks);
  s.output_dir = o.output_dir;
  s.images = !o.no_images;
  s.image_splat = o.image_splat;
  s.write_labels = o.write_labels;
  return s;
}

int run_eval_command(const EvalOptions& o, const GivenOptions& given, std::ostream& out, std::ostream& err) {
  EvalSettings settings = settings_from(o, given);
  if (!settings.output_dir.empty()) {
    fs::path dir(settings.output_dir);
    if (!dir.has_filename()) dir = dir.parent_path();  // "out/" names the folder "out"
    settings.output_dir = dir.string();
    // The folder is made (as mkdir -p) and checked writable before any work.
    prepare_command_outputs({{o.mesh, "MESH"}, {o.labels, "--labels"}, {o.scan, "--scan"}}, {}, {{settings.output_dir, "-o"}});
  }
  const EvalReport report = run_eval(settings, [&](const EvalReport& r, std::size_t v) {
    if (o.quiet) return;
    const EvalView& view = r.views[v];
    out << "view " << v + 1 << "/" << r.views.size() << " (" << view.kind << "): " << view.truly_visible << " of "
        << r.input.points << " points truly visible, density " << fixed(view.density, 2);
    for (std::size_t i = 0; i < r.operators.size(); ++i)
      out << ", " << r.operators[i].name << " F1 " << fixed(view.operators[i].scores.f1);
    out << "\n";
  });
  if (!o.quiet) {
    print_warnings(report.warnings, err);
    out << "\n" << eval_markdown(report);
    if (!settings.output_dir.empty()) out << "\nwrote " << (fs::path(settings.output_dir) / "index.html").string() << "\n";
  }
  return kExitSuccess;
}

}  // namespace

CLI::App* register_eval_command(CLI::App& app, CommandRunner* run) {
  auto given = std::make_shared<GivenOptions>();
  const auto [cmd, o] = add_command<EvalOptions>(
      app, run, "eval", "Score the visibility operators against ray-cast ground truth on a mesh (or against labels)",
      [given](const EvalOptions& options, std::ostream& out, std::ostream& err) {
        return run_eval_command(options, *given, out, err);
      });
  cmd->add_option("MESH", o->mesh, "Triangle mesh (.ply, .obj) to sample points on and ray-cast against");
  cmd->add_flag("--alternatives", o->alternatives,
                "Also score the alternatives to ours that docs/accuracy.md measures (alternative_operators in eval.h)");
  // The options below are shown in --help by group: each group's options, from where it is set.
  cmd->option_defaults()->group("Points");
  given->points = cmd->add_option("-n,--points", o->points, "Sample N points uniformly over the surface area")
                      ->check(CLI::Range(std::size_t{1}, kMaxEvalPoints))
                      ->capture_default_str();
  given->vertices = cmd->add_flag("--vertices", o->vertices, "Take the mesh's vertices (as the paper did)");
  given->vertices->excludes(given->points);
  given->seed =
      cmd->add_option("--seed", o->seed, "Random seed of sampling, noise and --nonuniform")->capture_default_str();
  given->noise = cmd->add_option("--noise", o->noise,
                                 "Gaussian position noise, sigma per coordinate as a fraction of the diagonal "
                                 "(truth stays that of the exact surface points)")
                     ->capture_default_str();
  given->nonuniform = cmd->add_flag("--nonuniform", o->nonuniform,
                                    "Keep every point with x below the centre and 1 in 10 of the others");
  cmd->add_flag("--no-normals", o->no_normals, "Remove the normals before running the operators");
  cmd->add_option("--outliers", o->outliers, "Add this fraction of outliers, uniform in the bounding box")
      ->capture_default_str();
  cmd->add_option("--scan", o->scan,
                  "SPEC.json: a simulated LiDAR or fused RGB-D scan, or real RGB-D frames, with its views and truth "
                  "(include/pointvis/scan_simulation.h); instead of MESH");

  cmd->option_defaults()->group("Views");
  given->views = cmd->add_option("--views", o->views,
                                 "Cameras on a Fibonacci sphere, framing the model; given alone (without --close-ups), "
                                 "the only generated views (default 6, plus 2 close-ups, none with --camera)")
                     ->check(CLI::Range(0, kMaxEvalViews))
                     ->capture_default_str();
  given->close_ups = cmd->add_option("--close-ups", o->close_ups,
                                     "Close-up cameras, points sparse on screen; given alone, the only generated views "
                                     "(default 2 with the 6 sphere views, none with --camera)")
                         ->check(CLI::Range(0, kMaxEvalViews))
                         ->capture_default_str();
  cmd->add_option("--camera", o->cameras,
                  "Camera JSON file(s), each one camera or a list; used before the generated views");
  given->size = cmd->add_option("--size", o->size, "Image size WxH of the generated views (default 1024x1024)");
  given->fov =
      cmd->add_option("--fov", o->fov, "Vertical field of view of the generated views, degrees")->capture_default_str();

  cmd->option_defaults()->group("Ground truth");
  cmd->add_option("--labels", o->labels,
                  "Score against this PLY's 'visible' vertex property instead of ray casting (no MESH)");
  given->tolerance = cmd->add_option("--tolerance", o->tolerance,
                                     "Ray-cast tolerance as a fraction of the mesh's bounding-box diagonal")
                         ->check(CLI::NonNegativeNumber)
                         ->capture_default_str();
  given->threads =
      cmd->add_option("--threads", o->threads, "Worker threads of the ray casting and the operators (0 = all cores)")
          ->check(CLI::Range(0, 1024))
          ->capture_default_str();

  cmd->option_defaults()->group("Operators");
  cmd->add_option("--k", o->k, "Window filter k of the paper's operators")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--operator-mask", o->operator_masks,
                  "NAME=MASK.txt: an external operator's masks, one 0/1 line per point of points.ply; {view} in "
                  "MASK is replaced by the view index");

  cmd->option_defaults()->group("Output");
  cmd->add_option("-o,--output", o->output_dir,
                  "Output folder (created if missing); without it only the table is printed");
  cmd->add_flag("--no-images", o->no_images, "Skip the per-view error images");
  cmd->add_option("--image-splat", o->image_splat,
                  "Error-image point size in pixels (0: the point spacing seen from the camera, per view)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  given->write_labels = cmd->add_flag("--write-labels", o->write_labels,
                                      "Also write labels_V.ply (points + 'visible' truth) and camera_V.json per view");
  cmd->add_flag("-q,--quiet", o->quiet, "No progress, table or warnings");

  return cmd;
}

}  // namespace pointvis::cli
