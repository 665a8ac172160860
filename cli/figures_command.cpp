// `pointvis figures`: the paper's figure sequence (Figures 1, 4, 6, 7, 8) for each model, with an
// index.html that shows them side by side and a stats.json.
#include <algorithm>
#include <cmath>
#include <cctype>
#include <filesystem>
#include <ostream>
#include <set>
#include <sstream>

#include "cli.h"

#ifndef POINTVIS_VERSION
#define POINTVIS_VERSION "unknown"
#endif

namespace pointvis::cli {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxPixelScale = 16;

struct FigureSpec {
  int number;
  const char* title;    ///< short, for alt text
  const char* caption;  ///< what the picture shows, for the page
  Stages stages;
  GapMode gaps;
};

// The paper's sequence: what each of its figures shows and which stages produce it.
const FigureSpec kFigures[] = {
    {1, "after back-point removal",
     "After back-point removal only (section 2.4), drawn in input order without a depth test: points of "
     "hidden surfaces show through the gaps between the front points.",
     {true, false, false}, GapMode::hide},
    {4, "after view-point visibility",
     "After back-point removal and view-point visibility (section 2.5): the nearest point of every pixel. "
     "Points behind the surface still win pixels that the front points leave empty.",
     {true, true, false}, GapMode::hide},
    {6, "window-hidden points marked",
     "Window-dependent depth (section 2.6): the points the window filter finds hidden, painted pink.",
     {true, true, true}, GapMode::mark},
    {7, "after the window filter",
     "After the window filter (section 2.6): the hidden points removed; their pixels show the background.",
     {true, true, true}, GapMode::hide},
    {8, "final, gaps filled",
     "Final image: hidden points replaced by inserted points on the front surface, with "
     "normals from four neighbours (Figure 5), shaded.",
     {true, true, true}, GapMode::fill},
};

}  // namespace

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

namespace {

/// A name safe for file names and HTML: letters, digits, '-', '_' and '.'.
std::string model_name(const std::string& path, std::set<std::string>* taken) {
  std::string stem = fs::path(path).stem().string();
  for (char& c : stem)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  if (stem.empty()) stem = "model";
  std::string name = stem;
  for (int i = 2; taken->count(name); ++i) name = stem + "_" + std::to_string(i);
  taken->insert(name);
  return name;
}

std::string html_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default: r += c;
    }
  }
  return r;
}

struct FigureResult {
  const FigureSpec* spec;
  std::string file;
  VisibilityStats stats;
};

struct ModelResult {
  std::string name, input;
  std::size_t points = 0;
  int pixel_scale = 1;
  int splat_size = 1;
  int visibility_width = 0, visibility_height = 0;
  std::vector<FigureResult> figures;
};

/// How many image pixels one visibility pixel spans: the median point spacing seen from the camera,
/// rounded. The paper's per-pixel rules assume about one point per pixel ("assuming there is no
/// gap between points", section 2.5); a sparse model drawn one pixel per point at a large size
/// would be dust, so the figures compute visibility at that resolution and draw each point over its
/// block.
int pixel_scale_for(const PointCloud& cloud, const Bounds& box, const Camera& camera) {
  Vec3d centre = (to_double(box.min) + to_double(box.max)) * 0.5;
  double distance = length(eye_position(camera) - centre);
  double spacing_px = estimate_point_spacing(cloud.positions) * camera.fy / distance;
  if (!(spacing_px > 1)) return 1;
  return static_cast<int>(std::min(std::round(spacing_px), static_cast<double>(kMaxPixelScale)));
}

std::string index_html(const std::vector<ModelResult>& models, const ImageSize& size, double k) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>pointvis: the paper's figure sequence</title>\n<style>\n"
    << "body{font-family:system-ui,sans-serif;margin:2em;color:#222;background:#fafafa}\n"
    << ".row{display:flex;flex-wrap:wrap;gap:1em}\n"
    << "figure{margin:0;flex:1 1 18%;min-width:180px;background:#fff;padding:.5em;border:1px solid #ddd}\n"
    << "figure img{width:100%;height:auto;display:block}\n"
    << "figcaption{font-size:.85em;margin-top:.4em}\n"
    << "table{border-collapse:collapse;margin:1em 0 2.5em}\n"
    << "td,th{border:1px solid #ccc;padding:.25em .7em;text-align:right}\n"
    << "th:first-child,td:first-child{text-align:left}\n"
    << "</style>\n</head>\n<body>\n"
    << "<h1>Visibility of point clouds: the paper's figure sequence</h1>\n"
    << "<p>Each row runs the pipeline of the paper one stage further. Images " << size.width << "&times;"
    << size.height << ", window filter k = " << k << ". Made by pointvis " << POINTVIS_VERSION
    << "; the numbers are in <a href=\"stats.json\">stats.json</a>.</p>\n";
  for (const auto& m : models) {
    h << "<section>\n<h2>" << html_escape(m.name) << " (" << m.points << " points)</h2>\n"
      << "<p>Visibility computed at " << m.visibility_width << "&times;" << m.visibility_height
      << " pixels (about one point per pixel, as the paper's rules assume); each point drawn "
      << m.splat_size << " image pixel" << (m.splat_size > 1 ? "s" : "") << " across.</p>\n<div class=\"row\">\n";
    for (const auto& f : m.figures) {
      h << "<figure><img src=\"" << html_escape(f.file) << "\" alt=\"" << html_escape(m.name) << ", Figure "
        << f.spec->number << ": " << f.spec->title << "\" width=\"" << size.width << "\" height=\"" << size.height
        << "\">\n<figcaption><b>Figure " << f.spec->number << "</b>: " << f.spec->caption << "<br>"
        << f.stats.visible << " points drawn";
      if (f.stats.filled) h << " + " << f.stats.filled << " inserted";
      if (f.spec->gaps == GapMode::mark) h << ", " << f.stats.window_hidden << " marked";
      h << ".</figcaption></figure>\n";
    }
    h << "</div>\n";
    // The full pipeline (Figure 8's run) says what each stage removed and what it cost.
    const VisibilityStats& s = m.figures.back().stats;
    h << "<table>\n<tr><th>stage</th><th>points removed</th><th>ms</th></tr>\n"
      << "<tr><td>outside the view</td><td>" << s.outside_view << "</td><td></td></tr>\n"
      << "<tr><td>1. back points (2.4)</td><td>" << s.back_points << "</td><td>" << format_ms(s.ms_back_points)
      << "</td></tr>\n"
      << "<tr><td>2. view-point visibility (2.5)</td><td>" << s.depth_hidden << "</td><td>" << format_ms(s.ms_depth)
      << "</td></tr>\n"
      << "<tr><td>3. window-dependent depth (2.6)</td><td>" << s.window_hidden << "</td><td>" << format_ms(s.ms_window)
      << "</td></tr>\n"
      << "<tr><td>gap filling: points inserted</td><td>" << s.filled << " added</td><td>" << format_ms(s.ms_fill)
      << "</td></tr>\n"
      << "<tr><th>visible of " << s.points_in << "</th><th>" << s.visible << "</th><th>" << format_ms(s.ms_total)
      << " total</th></tr>\n</table>\n</section>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

}  // namespace

int run_figures(const FiguresOptions& o, const std::string& exe_path, std::ostream& out, std::ostream& err) {
  ImageSize size{kDefaultImageSide, kDefaultImageSide};
  if (!o.size.empty()) size = parse_size("--size", o.size);
  if (!(o.k > 0)) throw UsageError("--k expects a positive number");
  std::vector<std::string> inputs = o.inputs.empty() ? bundled_models(exe_path) : o.inputs;

  // The output folder is created (as mkdir -p) and checked before any work.
  fs::path dir(o.output_dir);
  if (!dir.has_filename()) dir = dir.parent_path();  // "out/" names the folder "out"
  std::vector<NamedPath> input_paths;
  for (const std::string& input : inputs) input_paths.push_back({input, "INPUT"});
  prepare_command_outputs(input_paths, {}, {{dir.string(), "-o"}});

  // Every model is read before any figure is written, so a bad input leaves the folder as it was
  // rather than holding some models' figures and no index.html.
  std::vector<PointCloud> clouds;
  for (const auto& input : inputs) {
    clouds.push_back(read_point_cloud(input));
    if (clouds.back().empty()) throw_bad_input(in_file(input), "the model has no points to draw");
  }

  std::set<std::string> taken;
  std::vector<ModelResult> models;
  nlohmann::json stats_models = nlohmann::json::array();
  for (std::size_t m = 0; m < inputs.size(); ++m) {
    const std::string& input = inputs[m];
    const PointCloud& cloud = clouds[m];
    ModelResult model;
    model.input = input;
    model.name = model_name(input, &taken);
    model.points = cloud.size();
    Bounds box = bounding_box(cloud.positions);
    Vec3d from = default_view_from(box);
    Camera full = frame_bounds(box.min, box.max, size.width, size.height, kDefaultFovDeg, from);
    model.pixel_scale = o.pixel_scale > 0 ? o.pixel_scale : pixel_scale_for(cloud, box, full);
    // The visibility camera: the same view at 1/scale the resolution. The image camera is it with
    // the intrinsics scaled up, so each visibility pixel maps exactly onto a scale x scale block.
    int visibility_width = std::max(1, static_cast<int>(std::lround(static_cast<double>(size.width) / model.pixel_scale)));
    int visibility_height = std::max(1, static_cast<int>(std::lround(static_cast<double>(size.height) / model.pixel_scale)));
    model.visibility_width = visibility_width;
    model.visibility_height = visibility_height;
    Camera camera = frame_bounds(box.min, box.max, visibility_width, visibility_height, kDefaultFovDeg, from);
    double sx = static_cast<double>(size.width) / visibility_width, sy = static_cast<double>(size.height) / visibility_height;
    Camera image_camera = make_pinhole_camera(size.width, size.height, camera.fx * sx, camera.fy * sy,
                                              camera.cx * sx, camera.cy * sy, camera.world_to_camera);

    nlohmann::json figures_json = nlohmann::json::array();
    std::vector<std::string> warnings;
    for (const FigureSpec& spec : kFigures) {
      VisibilitySettings settings;
      settings.mode = VisibilityMode::pixel;
      settings.stages = spec.stages;
      settings.window.k = o.k;
      settings.gaps = spec.gaps;
      VisibilityResult result = compute_visibility(camera, view(cloud), settings);
      for (const auto& w : result.warnings)
        if (std::find(warnings.begin(), warnings.end(), w) == warnings.end()) warnings.push_back(w);

      // Every figure is shaded so that surfaces read as surfaces; what changes from figure to
      // figure is which points are drawn.
      RenderSettings render;
      render.depth_test = spec.stages.depth;
      render.shading = true;
      // A splat is centred where its point projects, anywhere inside its visibility pixel's block,
      // so a block-sized splat would leave slivers between neighbours; one pixel more closes them.
      int block = static_cast<int>(std::ceil(std::max(sx, sy)));
      render.splat_size = block > 1 ? block + 1 : 1;
      render.splat_shape = SplatShape::square;
      model.splat_size = render.splat_size;
      FigureResult figure{&spec, model.name + "_fig" + std::to_string(spec.number) + ".png", result.stats};
      write_png((dir / figure.file).string(), render_visibility(image_camera, view(cloud), result, spec.gaps, render));
      figures_json.push_back({{"figure", spec.number},
                              {"file", figure.file},
                              {"caption", spec.caption},
                              {"stages", stages_to_json(spec.stages)},
                              {"gaps", gap_mode_name(spec.gaps)},
                              {"depth_test", render.depth_test},
                              {"stats", stats_to_json(result.stats)}});
      model.figures.push_back(figure);
    }
    if (!o.quiet) print_warnings(warnings, err);
    stats_models.push_back({{"name", model.name},
                            {"input", input},
                            {"points", cloud.size()},
                            {"pixel_scale", model.pixel_scale},
                            {"splat_size", model.splat_size},
                            {"visibility_camera", camera_to_json_value(camera)},
                            {"image_camera", camera_to_json_value(image_camera)},
                            {"figures", figures_json},
                            {"warnings", warnings}});
    if (!o.quiet)
      out << input << ": " << cloud.size() << " points -> " << model.figures.size() << " figures in "
          << o.output_dir << "\n";
    models.push_back(std::move(model));
  }

  nlohmann::json stats = {{"command", "figures"},
                          {"image", {{"width", size.width}, {"height", size.height}}},
                          {"k", o.k},
                          {"models", stats_models}};
  write_json_file((dir / "stats.json").string(), stats);
  // Last, so a page that exists refers to images that exist.
  write_file_atomic((dir / "index.html").string(), index_html(models, size, o.k));
  if (!o.quiet) out << "wrote " << (dir / "index.html").string() << "\n";
  return kExitSuccess;
}

}  // namespace pointvis::cli
