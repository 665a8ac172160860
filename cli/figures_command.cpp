// `pointvis figures`: the paper's figure sequence (Figures 1, 4, 6, 7, 8) for each model, with an
// index.html that shows them side by side and a stats.json: one write_paper_figures call (render.h).
#include <filesystem>
#include <ostream>

#include "cli.h"

#ifndef POINTVIS_VERSION
#define POINTVIS_VERSION "unknown"
#endif

namespace pointvis::cli {

namespace fs = std::filesystem;

std::vector<std::string> bundled_models(const std::string& exe_path) {
  std::vector<fs::path> candidates;
#ifdef POINTVIS_SOURCE_DATA_DIR
  candidates.emplace_back(POINTVIS_SOURCE_DATA_DIR);
#endif
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) exe = fs::absolute(exe_path, ec);
  if (!exe.empty()) candidates.push_back(exe.parent_path() / ".." / "share" / "pointvis" / "data");

  const char* names[] = {"dragon_res2.ply", "spot.ply"};
  std::string looked;
  for (const auto& dir : candidates) {
    bool complete = true;
    for (const char* n : names) complete = complete && fs::is_regular_file(dir / n, ec);
    if (complete) {
      std::vector<std::string> paths;
      for (const char* n : names) paths.push_back((dir / n).lexically_normal().string());
      return paths;
    }
    looked += (looked.empty() ? "" : ", ") + dir.lexically_normal().string();
  }
  ErrorLocation where;
  where.file = "dragon_res2.ply, spot.ply";
  throw_bad_input(where, "cannot find the bundled models (looked in: " + (looked.empty() ? "nowhere" : looked) +
                             "); pass the models to draw as INPUT arguments");
}

int run_figures(const FiguresOptions& o, const std::string& exe_path, std::ostream& out, std::ostream& err) {
  FiguresSettings settings;
  apply_size_option(o.size, &settings.width, &settings.height);
  settings.k = o.k;
  settings.pixel_scale = o.pixel_scale;
  settings.generator = std::string("pointvis ") + POINTVIS_VERSION;
  const std::vector<std::string> inputs = o.inputs.empty() ? bundled_models(exe_path) : o.inputs;

  // The output folder is created (as mkdir -p) and checked before any work.
  fs::path dir(o.output_dir);
  if (!dir.has_filename()) dir = dir.parent_path();  // "out/" names the folder "out"
  std::vector<NamedPath> input_paths;
  for (const std::string& input : inputs) input_paths.push_back({input, "INPUT"});
  prepare_command_outputs(input_paths, {}, {{dir.string(), "-o"}});

  // Every model is read before any figure is written, so a bad input leaves the folder as it was
  // rather than holding some models' figures and no index.html.
  std::vector<PointCloud> clouds;
  for (const auto& input : inputs) clouds.push_back(read_cloud_with_status(input, o.quiet, err));
  const PaperFiguresReport report = write_paper_figures(inputs, clouds, settings, dir.string());
  if (!o.quiet) {
    for (const PaperFiguresModel& m : report.models) {
      print_warnings(m.warnings, err);
      out << m.input << ": " << m.points << " points -> " << m.figures.size() << " figures in " << o.output_dir << "\n";
    }
    out << "wrote " << (dir / "index.html").string() << "\n";
  }
  return kExitSuccess;
}

}  // namespace pointvis::cli
