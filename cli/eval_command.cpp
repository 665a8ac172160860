// `pointvis eval`: visibility operators scored against ground truth (issue 3). Samples a mesh (or
// takes its vertices), ray-casts the truth per view (include/pointvis/eval.h), runs the library's
// operators and any external masks on exactly the same points and cameras, and writes eval.json,
// eval.md, index.html with error images and an F1-vs-density plot, points.ply and cameras.json.
//
// main.cpp hooks it in through register_eval_command (cli.h): it adds the subcommand and hands back
// the function to run once CLI11 has parsed the line.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "pointvis/eval.h"
#include "pointvis/normals.h"
#include "pointvis/scan_simulation.h"

namespace pointvis::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Fraction of the points kept on the sparse side by --nonuniform: one half 10x denser (issue 3).
constexpr double kNonuniformKeepFraction = 0.1;
constexpr int kDefaultSphereViews = 6;
constexpr int kDefaultCloseUps = 2;
constexpr std::size_t kDefaultSampleCount = 100000;

struct EvalOptions {
  std::string mesh, labels, scan, output_dir, size;
  std::size_t points = kDefaultSampleCount;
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
  bool nonuniform = false;
  bool no_normals = false;
  double tolerance = GroundTruthSettings{}.relative_tolerance;
  unsigned threads = 0;
  bool no_images = false;
  bool alternatives = false;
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

struct ExternalOperator {
  std::string name, pattern;
};

struct ViewSpec {
  Camera camera;
  std::string kind;  ///< "camera", "sphere", "close-up"
  std::string source;
};

struct OperatorResult {
  VisibilityScores scores;
  PixelScores pixels;
  double ms = -1;  ///< the operator's own time; -1 for external masks
  std::string image;
};

struct ViewResult {
  ViewSpec spec;
  std::size_t in_view = 0, truly_visible = 0;
  double density = 0, recall_ceiling = 1, ms_ground_truth = 0;
  int image_splat = 1;  ///< error-image point size, pixels
  std::vector<OperatorResult> operators;  ///< in the order of the operator list
};

struct OperatorInfo {
  std::string name;
  std::string kind;  ///< "pixel", "surface", "external"
  json settings;
};

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

std::string fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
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

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
         c == '.';
}

std::vector<ExternalOperator> parse_operator_masks(const std::vector<std::string>& specs,
                                                   const std::vector<NamedOperator>& builtin, std::size_t views) {
  std::vector<ExternalOperator> result;
  std::set<std::string> taken;
  for (const auto& op : builtin) taken.insert(op.name);
  for (const auto& spec : specs) {
    auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw UsageError("--operator-mask expects NAME=MASK.txt (MASK may hold {view}, the view index); got '" + spec + "'");
    ExternalOperator op{spec.substr(0, eq), spec.substr(eq + 1)};
    if (!std::all_of(op.name.begin(), op.name.end(), is_name_char))
      throw UsageError("--operator-mask: the name '" + op.name + "' may use only letters, digits, '-', '_' and '.'");
    if (!taken.insert(op.name).second)
      throw UsageError("--operator-mask: the name '" + op.name + "' is taken; give each operator its own name");
    if (views > 1 && op.pattern.find("{view}") == std::string::npos)
      throw UsageError("--operator-mask " + op.name + ": '" + op.pattern + "' names one file for " +
                       std::to_string(views) + " views; put {view} where the view index goes");
    result.push_back(op);
  }
  return result;
}

std::string mask_path_for(const std::string& pattern, std::size_t view) {
  std::string path = pattern;
  const std::string key = "{view}", value = std::to_string(view);
  for (auto pos = path.find(key); pos != std::string::npos; pos = path.find(key, pos + value.size()))
    path.replace(pos, key.size(), value);
  return path;
}

std::string two_digits(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02zu", i);
  return buf;
}

/// Creates the output folder (one level, like mkdir) so that a mistyped parent fails early.
fs::path prepare_output_folder(const std::string& path) {
  fs::path dir(path);
  if (!dir.has_filename()) dir = dir.parent_path();  // "out/" names the folder "out"
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    require_output_folder(dir.string());
    fs::create_directory(dir, ec);
    if (ec) throw_write_failed(path, "cannot create the folder: " + ec.message());
  }
  return dir;
}

/// The `visible` property of a labelled PLY as a mask; the property is removed from the cloud.
std::vector<std::uint8_t> take_labels(PointCloud& cloud, const std::string& path) {
  auto it = std::find_if(cloud.extra.begin(), cloud.extra.end(), [](const ScalarAttribute& a) { return a.name == "visible"; });
  if (it == cloud.extra.end())
    throw_bad_input(in_file(path), "no vertex property 'visible'; expected the ground truth as 'uchar visible' (1 = visible)");
  std::vector<std::uint8_t> truth(cloud.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double v = it->values[i];
    if (v != 0 && v != 1) {
      ErrorLocation where = in_file(path);
      where.element = static_cast<std::int64_t>(i);
      where.element_name = "vertex";
      throw_bad_input(where, "visible = " + std::to_string(v) + "; expected 0 or 1");
    }
    truth[i] = v == 1 ? 1 : 0;
  }
  cloud.extra.erase(it);
  return truth;
}

json scores_to_json(const VisibilityScores& s) {
  return {{"true_positives", s.true_positives}, {"false_positives", s.false_positives},
          {"false_negatives", s.false_negatives}, {"true_negatives", s.true_negatives},
          {"precision", s.precision}, {"recall", s.recall}, {"f1", s.f1}, {"accuracy", s.accuracy}};
}

json pixels_to_json(const PixelScores& s) {
  return {{"displayed_pixels", s.displayed_pixels}, {"displayed_visible", s.displayed_visible},
          {"covered_pixels", s.covered_pixels}, {"truly_visible", s.truly_visible},
          {"pixel_precision", s.pixel_precision}, {"pixel_recall", s.pixel_recall},
          {"recall_ceiling", s.recall_ceiling}, {"density", s.density}};
}

json visibility_settings_to_json(const VisibilitySettings& s) {
  return {{"mode", visibility_mode_name(s.mode)}, {"stages", stages_to_json(s.stages)}, {"k", s.window.k},
          {"window_radius", s.window.radius}, {"surface_tolerance", s.surface_tolerance}};
}

struct OperatorMeans {
  double precision = 0, recall = 0, f1 = 0, accuracy = 0, pixel_precision = 0, pixel_recall = 0, ms = 0;
  double min_f1 = 1;
  bool timed = false;
};

OperatorMeans mean_of(const std::vector<ViewResult>& views, std::size_t op) {
  OperatorMeans m;
  if (views.empty()) return m;
  for (const auto& v : views) {
    const OperatorResult& r = v.operators[op];
    m.precision += r.scores.precision;
    m.recall += r.scores.recall;
    m.f1 += r.scores.f1;
    m.accuracy += r.scores.accuracy;
    m.pixel_precision += r.pixels.pixel_precision;
    m.pixel_recall += r.pixels.pixel_recall;
    m.min_f1 = std::min(m.min_f1, r.scores.f1);
    if (r.ms >= 0) {
      m.ms += r.ms;
      m.timed = true;
    }
  }
  const double n = static_cast<double>(views.size());
  m.precision /= n;
  m.recall /= n;
  m.f1 /= n;
  m.accuracy /= n;
  m.pixel_precision /= n;
  m.pixel_recall /= n;
  m.ms /= n;
  return m;
}

json means_to_json(const OperatorMeans& m) {
  return {{"precision", m.precision}, {"recall", m.recall}, {"f1", m.f1}, {"min_f1", m.min_f1},
          {"accuracy", m.accuracy}, {"pixel_precision", m.pixel_precision}, {"pixel_recall", m.pixel_recall},
          {"ms", m.timed ? json(m.ms) : json(nullptr)}};
}

struct Report {
  std::string title;        ///< what was evaluated (the mesh or labels file)
  std::string description;  ///< one sentence: points, views, truth
  std::vector<OperatorInfo> operators;
  std::vector<ViewResult> views;
};

double mean_density(const Report& r) {
  double sum = 0;
  for (const auto& v : r.views) sum += v.density;
  return r.views.empty() ? 0 : sum / static_cast<double>(r.views.size());
}

double mean_ceiling(const Report& r) {
  double sum = 0;
  for (const auto& v : r.views) sum += v.recall_ceiling;
  return r.views.empty() ? 1 : sum / static_cast<double>(r.views.size());
}

std::string markdown(const Report& r) {
  std::ostringstream m;
  m << "# pointvis eval: " << r.title << "\n\n" << r.description << "\n\n";
  m << "Mean over " << r.views.size() << " view" << (r.views.size() == 1 ? "" : "s") << ":\n\n";
  m << "| operator | precision | recall | F1 | min F1 | accuracy | pixel precision | pixel recall | ms |\n"
    << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t o = 0; o < r.operators.size(); ++o) {
    OperatorMeans s = mean_of(r.views, o);
    m << "| " << r.operators[o].name << " | " << fixed(s.precision) << " | " << fixed(s.recall) << " | "
      << fixed(s.f1) << " | " << fixed(s.min_f1) << " | " << fixed(s.accuracy) << " | " << fixed(s.pixel_precision)
      << " | " << fixed(s.pixel_recall) << " | " << (s.timed ? fixed(s.ms, 1) : std::string("-")) << " |\n";
  }
  m << "\nOne point per pixel can recall at most " << fixed(mean_ceiling(r))
    << " of the truly visible points (mean recall ceiling); on screen there are " << fixed(mean_density(r), 2)
    << " truly visible points per covered pixel (mean density).\n\n";
  m << "Per view F1:\n\n| view | kind | truly visible | density |";
  for (const auto& op : r.operators) m << " " << op.name << " |";
  m << "\n|---|---|---:|---:|";
  for (std::size_t o = 0; o < r.operators.size(); ++o) m << "---:|";
  m << "\n";
  for (std::size_t v = 0; v < r.views.size(); ++v) {
    const ViewResult& view = r.views[v];
    m << "| " << v << " | " << view.spec.kind << " | " << view.truly_visible << " | " << fixed(view.density, 2) << " |";
    for (const auto& op : view.operators) m << " " << fixed(op.scores.f1) << " |";
    m << "\n";
  }
  m << "\nprecision = TP / (TP + FP), recall = TP / (TP + FN) over points; pixel precision = displayed pixels "
       "showing a truly visible point / displayed pixels; density = truly visible points / pixels holding one "
       "(include/pointvis/eval.h).\n";
  return m.str();
}

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

/// F1 against on-screen density, one marker per view and operator; log-scaled density axis.
std::string f1_density_svg(const Report& r) {
  const double width = 720, height = 420, left = 60, right = 170, top = 20, bottom = 50;
  const double plot_w = width - left - right, plot_h = height - top - bottom;
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1;
  for (const auto& v : r.views) {
    const double d = std::log10(std::max(v.density, 1e-3));
    x_lo = std::min(x_lo, d);
    x_hi = std::max(x_hi, d);
    for (const auto& op : v.operators) y_lo = std::min(y_lo, op.scores.f1);
  }
  if (r.views.empty()) x_lo = x_hi = 0;
  x_lo -= 0.1;
  x_hi += 0.1;
  y_lo = std::max(0.0, std::floor(y_lo * 20 - 1e-9) / 20);  // down to a multiple of 0.05
  if (y_lo >= 1) y_lo = 0.95;
  auto sx = [&](double d) { return left + (d - x_lo) / (x_hi - x_lo) * plot_w; };
  auto sy = [&](double f) { return top + (1 - (f - y_lo) / (1 - y_lo)) * plot_h; };

  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << plot_w << "\" height=\"" << plot_h
    << "\" fill=\"#fff\" stroke=\"#999\"/>\n";
  // y ticks every 0.05 (0.1 when the range is wide).
  const double y_step = 1 - y_lo > 0.3 ? 0.1 : 0.05;
  for (double f = 1; f >= y_lo - 1e-9; f -= y_step) {
    s << "<line x1=\"" << left << "\" x2=\"" << left + plot_w << "\" y1=\"" << sy(f) << "\" y2=\"" << sy(f)
      << "\" stroke=\"#eee\"/><text x=\"" << left - 6 << "\" y=\"" << sy(f) + 4 << "\" text-anchor=\"end\">"
      << fixed(f, 2) << "</text>\n";
  }
  // x ticks at 1, 2, 5 x 10^n inside the range; finer steps when it spans less than 0.6 decades.
  const std::vector<double> coarse{1, 2, 5}, fine{1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8};
  for (int e = static_cast<int>(std::floor(x_lo)); e <= static_cast<int>(std::ceil(x_hi)); ++e)
    for (double m : x_hi - x_lo < 0.6 ? fine : coarse) {
      const double d = std::log10(m) + e;
      if (d < x_lo || d > x_hi) continue;
      char label[32];
      std::snprintf(label, sizeof label, "%g", m * std::pow(10.0, e));
      s << "<line x1=\"" << sx(d) << "\" x2=\"" << sx(d) << "\" y1=\"" << top << "\" y2=\"" << top + plot_h
        << "\" stroke=\"#eee\"/><text x=\"" << sx(d) << "\" y=\"" << top + plot_h + 16 << "\" text-anchor=\"middle\">"
        << label << "</text>\n";
    }
  s << "<text x=\"" << left + plot_w / 2 << "\" y=\"" << height - 12
    << "\" text-anchor=\"middle\">on-screen density: truly visible points per covered pixel (log scale)</text>\n";
  s << "<text transform=\"translate(16," << top + plot_h / 2 << ") rotate(-90)\" text-anchor=\"middle\">point F1</text>\n";
  for (std::size_t o = 0; o < r.operators.size(); ++o) {
    const char* colour = kPalette[o % std::size(kPalette)];
    for (std::size_t v = 0; v < r.views.size(); ++v) {
      const ViewResult& view = r.views[v];
      s << "<circle cx=\"" << sx(std::log10(std::max(view.density, 1e-3))) << "\" cy=\""
        << sy(view.operators[o].scores.f1) << "\" r=\"4\" fill=\"" << colour << "\" fill-opacity=\"0.75\"><title>"
        << html_escape(r.operators[o].name) << ", view " << v << " (" << view.spec.kind << "): F1 "
        << fixed(view.operators[o].scores.f1) << ", density " << fixed(view.density, 2) << "</title></circle>\n";
    }
    const double ly = top + 14 + 18 * static_cast<double>(o);
    s << "<circle cx=\"" << left + plot_w + 16 << "\" cy=\"" << ly - 4 << "\" r=\"5\" fill=\"" << colour
      << "\"/><text x=\"" << left + plot_w + 26 << "\" y=\"" << ly << "\">" << html_escape(r.operators[o].name)
      << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::string index_html(const Report& r, const ErrorImageSettings& colours, bool images) {
  auto css = [](Rgb8 c) {
    return "rgb(" + std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b) + ")";
  };
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>pointvis eval: "
    << html_escape(r.title) << "</title>\n<style>\n"
    << "body{font-family:system-ui,sans-serif;margin:2em;color:#222;background:#fafafa}\n"
    << ".row{display:flex;flex-wrap:wrap;gap:1em}\n"
    << "figure{margin:0;flex:0 1 300px;background:#fff;padding:.5em;border:1px solid #ddd}\n"
    << "figure img{width:100%;height:auto;display:block;image-rendering:pixelated}\n"
    << "figcaption{font-size:.85em;margin-top:.4em}\n"
    << "table{border-collapse:collapse;margin:1em 0 2em}\n"
    << "td,th{border:1px solid #ccc;padding:.25em .7em;text-align:right}\n"
    << "th:first-child,td:first-child{text-align:left}\n"
    << ".key{display:inline-block;width:1em;height:1em;vertical-align:middle;margin:0 .3em 0 1em}\n"
    << "</style>\n</head>\n<body>\n<h1>pointvis eval: " << html_escape(r.title) << "</h1>\n<p>"
    << html_escape(r.description) << " Numbers for machines: <a href=\"eval.json\">eval.json</a>; the points and "
    << "cameras: <a href=\"points.ply\">points.ply</a>, <a href=\"cameras.json\">cameras.json</a>.</p>\n";
  h << "<h2>Mean over " << r.views.size() << " views</h2>\n<table>\n<tr><th>operator</th><th>precision</th>"
    << "<th>recall</th><th>F1</th><th>min F1</th><th>accuracy</th><th>pixel precision</th><th>pixel recall</th>"
    << "<th>ms</th></tr>\n";
  for (std::size_t o = 0; o < r.operators.size(); ++o) {
    OperatorMeans s = mean_of(r.views, o);
    h << "<tr><td>" << html_escape(r.operators[o].name) << "</td><td>" << fixed(s.precision) << "</td><td>"
      << fixed(s.recall) << "</td><td><b>" << fixed(s.f1) << "</b></td><td>" << fixed(s.min_f1) << "</td><td>"
      << fixed(s.accuracy) << "</td><td>" << fixed(s.pixel_precision) << "</td><td>" << fixed(s.pixel_recall)
      << "</td><td>" << (s.timed ? fixed(s.ms, 1) : std::string("-")) << "</td></tr>\n";
  }
  h << "</table>\n<p>Mean recall ceiling of one point per pixel: " << fixed(mean_ceiling(r))
    << "; mean on-screen density: " << fixed(mean_density(r), 2) << " truly visible points per covered pixel.</p>\n";
  h << "<h2>F1 against on-screen density</h2>\n" << f1_density_svg(r);
  if (images) {
    h << "<h2>Where each operator is wrong</h2>\n<p>Colours:<span class=\"key\" style=\"background:"
      << css(colours.true_positive) << "\"></span>visible and found (shaded)<span class=\"key\" style=\"background:"
      << css(colours.false_negative) << "\"></span>visible but missed<span class=\"key\" style=\"background:"
      << css(colours.false_positive)
      << "\"></span>hidden but called visible, drawn on top of everything. Click an image for full size.</p>\n";
    for (std::size_t v = 0; v < r.views.size(); ++v) {
      const ViewResult& view = r.views[v];
      h << "<h3>View " << v << " (" << view.spec.kind << ")</h3>\n<p>" << view.truly_visible
        << " truly visible points, density " << fixed(view.density, 2) << ", recall ceiling "
        << fixed(view.recall_ceiling) << "; points drawn " << view.image_splat << " pixel"
        << (view.image_splat > 1 ? "s" : "") << " across.</p>\n<div class=\"row\">\n";
      for (std::size_t o = 0; o < r.operators.size(); ++o) {
        const OperatorResult& op = view.operators[o];
        h << "<figure><a href=\"" << html_escape(op.image) << "\"><img src=\"" << html_escape(op.image) << "\" alt=\""
          << html_escape(r.operators[o].name) << ", view " << v << "\" width=\"" << view.spec.camera.width
          << "\" height=\"" << view.spec.camera.height << "\"></a><figcaption><b>" << html_escape(r.operators[o].name)
          << "</b>: F1 " << fixed(op.scores.f1) << ", precision " << fixed(op.scores.precision) << ", recall "
          << fixed(op.scores.recall) << " (FP " << op.scores.false_positives << ", FN " << op.scores.false_negatives
          << ")</figcaption></figure>\n";
      }
      h << "</div>\n";
    }
  }
  h << "</body>\n</html>\n";
  return h.str();
}

json report_json(const Report& r, const json& input) {
  json j = input;
  j["command"] = "eval";
  json ops = json::array();
  for (const auto& op : r.operators) ops.push_back({{"name", op.name}, {"kind", op.kind}, {"settings", op.settings}});
  j["operators"] = ops;
  json views = json::array();
  for (std::size_t v = 0; v < r.views.size(); ++v) {
    const ViewResult& view = r.views[v];
    json per_op = json::object();
    for (std::size_t o = 0; o < r.operators.size(); ++o) {
      const OperatorResult& res = view.operators[o];
      json e = scores_to_json(res.scores);
      e["pixel"] = pixels_to_json(res.pixels);
      e["ms"] = res.ms >= 0 ? json(res.ms) : json(nullptr);
      if (!res.image.empty()) e["image"] = res.image;
      per_op[r.operators[o].name] = e;
    }
    views.push_back({{"index", v},
                     {"kind", view.spec.kind},
                     {"source", view.spec.source},
                     {"camera", camera_to_json_value(view.spec.camera)},
                     {"in_view", view.in_view},
                     {"truly_visible", view.truly_visible},
                     {"density", view.density},
                     {"recall_ceiling", view.recall_ceiling},
                     {"ms_ground_truth", view.ms_ground_truth},
                     {"operators", per_op}});
  }
  j["views"] = views;
  json summary = json::object();
  for (std::size_t o = 0; o < r.operators.size(); ++o) summary[r.operators[o].name] = means_to_json(mean_of(r.views, o));
  j["summary"] = summary;
  j["mean_density"] = mean_density(r);
  j["mean_recall_ceiling"] = mean_ceiling(r);
  return j;
}

int run_eval(const EvalOptions& o, const GivenOptions& given, std::ostream& out, std::ostream& err) {
  const bool labels_mode = !o.labels.empty();
  const bool scan_mode = !o.scan.empty();
  if (scan_mode && (labels_mode || !o.mesh.empty() || !o.cameras.empty()))
    throw UsageError("--scan SPEC.json holds the scan, its views and their truth; give it without MESH, --labels or --camera");
  if (scan_mode)
    for (const auto& [name, option] :
         {std::pair{"--points", given.points}, {"--vertices", given.vertices}, {"--seed", given.seed},
          {"--views", given.views}, {"--close-ups", given.close_ups}, {"--noise", given.noise},
          {"--nonuniform", given.nonuniform}, {"--size", given.size}, {"--fov", given.fov}})
      if (given.given(option)) throw UsageError(std::string(name) + " applies to a sampled mesh; --scan SPEC.json fixes the points and views");
  if (!(std::isfinite(o.outliers) && o.outliers >= 0 && o.outliers <= 1)) throw UsageError("--outliers expects a fraction in [0, 1]");
  if (labels_mode && !o.mesh.empty())
    throw UsageError("give MESH (ground truth by ray casting) or --labels GT.ply (ground truth read), not both");
  if (!labels_mode && !scan_mode && o.mesh.empty())
    throw UsageError("nothing to evaluate: give MESH, or --labels GT.ply --camera CAM.json");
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
  }
  if (!(std::isfinite(o.noise) && o.noise >= 0)) throw UsageError("--noise expects a fraction of the diagonal >= 0");
  if (!(std::isfinite(o.k) && o.k > 0)) throw UsageError("--k expects a positive number");

  ImageSize size{kDefaultImageSide, kDefaultImageSide};
  if (!o.size.empty()) size = parse_size("--size", o.size);
  std::optional<fs::path> dir;
  if (!o.output_dir.empty()) dir = prepare_output_folder(o.output_dir);
  if (!dir && (o.write_labels))
    throw UsageError("--write-labels writes into the output folder; give -o DIR");

  // ---- the points, their truth source, and the description ---------------------------------
  std::optional<RayCaster> caster;
  PointCloud surface;  // exactly on the mesh: what the truth is cast at
  std::vector<std::uint8_t> read_truth;
  json input;
  std::ostringstream description;
  // --scan: the scan simulations and real frames of scan_simulation.h. The operators see the
  // measured positions; the truth is cast at each point's true hit, or read from each view's
  // measured depth (then some points are not scored: scan_labels).
  std::optional<ScanCase> scan;
  PointCloud scan_cloud;
  if (scan_mode) {
    scan = load_scan_case(o.scan);
    scan_cloud = std::move(scan->points.cloud);
    surface.positions = scan->points.surface.empty() ? scan_cloud.positions : std::move(scan->points.surface);
    if (scan->scene) caster.emplace(std::move(*scan->scene));
    input = {{"scan", o.scan},
             {"points", surface.size()},
             {"ground_truth", scan->labels.empty() ? "ray_cast" : "depth_images"},
             {"relative_tolerance", o.tolerance}};
    if (caster) input["diagonal"] = caster->diagonal();
    description << scan->description;
  } else if (labels_mode) {
    if (lower_extension(o.labels) != ".ply")
      throw UsageError("--labels must name a .ply file with a 'uchar visible' vertex property; got '" + o.labels + "'");
    surface = read_point_cloud(o.labels);
    read_truth = take_labels(surface, o.labels);
    input = {{"labels", o.labels}, {"points", surface.size()}, {"ground_truth", "labels"}};
    description << surface.size() << " points with ground-truth labels from " << o.labels << ".";
  } else {
    Mesh mesh = read_mesh(o.mesh);
    caster.emplace(mesh);
    if (o.vertices) {
      surface = mesh_vertices_to_points(mesh);
    } else {
      SampleSettings sample;
      sample.count = o.points;
      sample.seed = o.seed;
      sample.normals = SampleNormals::face;
      surface = sample_mesh(mesh, sample);
    }
    if (o.nonuniform) {
      std::vector<std::uint32_t> kept = nonuniform_subset(surface.positions, kNonuniformKeepFraction, o.seed);
      surface = select_points(surface, kept);
    }
    input = {{"mesh", o.mesh},
             {"points", surface.size()},
             {"ground_truth", "ray_cast"},
             {"sampling",
              {{"vertices", o.vertices}, {"count", o.vertices ? 0 : o.points}, {"seed", o.seed},
               {"noise", o.noise}, {"nonuniform", o.nonuniform}, {"normals", !o.no_normals}}},
             {"relative_tolerance", o.tolerance},
             {"tolerance", o.tolerance * caster->diagonal()},
             {"diagonal", caster->diagonal()}};
    description << surface.size() << (o.vertices ? " mesh vertices" : " points sampled (seed " + std::to_string(o.seed) + ")");
    if (o.nonuniform) description << ", one half of the model 10x denser than the other";
    if (o.noise > 0) description << ", position noise sigma " << o.noise * 100 << " % of the diagonal";
    description << (o.no_normals ? ", normals removed" : ", with normals") << "; ground truth by ray casting (tolerance "
                << o.tolerance << " of the diagonal).";
  }
  if (surface.empty()) throw_bad_input(in_file(labels_mode ? o.labels : o.mesh), "no points to evaluate");
  if (o.outliers > 0) {
    if (!caster) throw UsageError("--outliers needs a mesh to cast the outliers' truth against");
    const std::size_t added = add_outliers(surface, o.outliers, o.seed);
    if (scan_mode)  // the same outliers for the operators
      scan_cloud.positions.insert(scan_cloud.positions.end(), surface.positions.end() - static_cast<std::ptrdiff_t>(added),
                                  surface.positions.end());
    input["outliers"] = added;
    description << " " << added << " outliers added uniformly in the bounding box (their truth cast at their own position).";
  }

  PointCloud cloud = scan_mode ? std::move(scan_cloud) : surface;  // what the operators see
  if (o.noise > 0) add_position_noise(cloud.positions, o.noise * caster->diagonal(), o.seed);
  if (o.no_normals) cloud.normals.clear();

  // ---- views ------------------------------------------------------------------------------
  std::vector<ViewSpec> views;
  for (const auto& path : o.cameras)
    for (const Camera& c : read_cameras_json(path)) views.push_back({c, "camera", path});
  if (labels_mode && views.size() != 1)
    throw UsageError("--labels holds the truth of one view; the --camera files hold " + std::to_string(views.size()) +
                     " cameras");
  if (scan_mode)
    for (const Camera& c : scan->views) views.push_back({c, "held-out", o.scan});
  if (!labels_mode && !scan_mode) {
    const bool explicit_cameras = !o.cameras.empty();
    const int sphere = given.given(given.views) || !explicit_cameras ? o.views : 0;
    const int close = given.given(given.close_ups) || !explicit_cameras ? o.close_ups : 0;
    if (sphere < 0 || close < 0) throw UsageError("--views and --close-ups expect counts >= 0");
    const Bounds box = bounding_box(surface.positions);
    for (const Camera& c : sphere_views(box, sphere, size.width, size.height, o.fov)) views.push_back({c, "sphere", ""});
    for (const Camera& c : close_up_views(box, close, size.width, size.height, o.fov)) views.push_back({c, "close-up", ""});
  }
  if (views.empty()) throw UsageError("no views: give --views V, --close-ups C or --camera CAM.json");
  if (!labels_mode && !scan_mode) {
    description << " " << views.size() << " views";
    if (!o.cameras.empty()) description << " (cameras from files first)";
    description << " at " << size.width << "x" << size.height << " where generated, fov " << o.fov << " degrees.";
  }

  // ---- operators --------------------------------------------------------------------------
  std::vector<NamedOperator> builtin = standard_operators(o.k);
  if (o.alternatives)
    for (NamedOperator& op : alternative_operators(scan_mode && !scan->points.sensor.empty())) builtin.push_back(std::move(op));
  const std::vector<ExternalOperator> external = parse_operator_masks(o.operator_masks, builtin, views.size());
  Report report;
  report.title = scan_mode ? o.scan : labels_mode ? o.labels : o.mesh;
  report.description = description.str();
  for (const auto& op : builtin) {
    json settings = visibility_settings_to_json(op.settings);
    settings["estimates_missing_normals"] = op.estimates_missing_normals;
    report.operators.push_back({op.name, visibility_mode_name(op.settings.mode), settings});
  }
  for (const auto& op : external) report.operators.push_back({op.name, "external", {{"masks", op.pattern}}});

  if (dir) {
    write_ply((*dir / "points.ply").string(), cloud);
    json cams = json::array();
    for (const auto& v : views) cams.push_back(camera_to_json_value(v.camera));
    write_json_file((*dir / "cameras.json").string(), cams);
  }

  // As `pointvis visible` does for a cloud without normals: estimated once per cloud (per
  // orientation rule the operators use), timed apart; turned for each view in the operator's time.
  std::map<ViewOrientation, CloudNormals> estimated;
  std::map<ViewOrientation, std::vector<Vec3f>> batch_normals;  // batch_votes: one answer for all views
  double ms_normal_estimate = 0;
  const double cloud_spacing = estimate_point_spacing(cloud.positions);
  if (!cloud.has_normals()) {
    for (const NamedOperator& op : builtin) {
      if (!op.estimates_missing_normals || estimated.count(op.orientation)) continue;
      auto t = std::chrono::steady_clock::now();
      VisibilityNormalsSettings ns;
      ns.orientation = op.orientation;
      if (scan_mode) {
        ns.sensor_positions = scan->points.sensor_positions;
        ns.sensor_of_point = scan->points.sensor;
      }
      estimated[op.orientation] = estimate_cloud_normals(cloud.positions, ns);
      const double ms = ms_since(t);
      if (op.orientation == ViewOrientation::patch_votes) ms_normal_estimate = ms;
      if (op.orientation == ViewOrientation::batch_votes) {
        std::vector<Camera> view_cameras;
        for (const auto& v : views) view_cameras.push_back(v.camera);
        batch_normals[op.orientation] = orient_for_cameras(estimated[op.orientation], cloud.positions, view_cameras);
      }
    }
    if (!estimated.empty())
      report.description += " Normals estimated for the operators that estimate missing ones (" +
                            fixed(ms_normal_estimate, 0) + " ms, once per cloud; turned per view).";
  }

  GroundTruthSettings truth_settings;
  truth_settings.relative_tolerance = o.tolerance;
  truth_settings.threads = o.threads;
  ErrorImageSettings image_settings;
  // Error images draw each point as a square of the median nearest-neighbour distance seen from
  // the camera, so that close-ups read as surfaces rather than dust. Misses and false claims get
  // the same size: the picture's red and blue areas then stay in proportion to their counts.
  const double spacing = dir && !o.no_images && o.image_splat == 0 ? estimate_point_spacing(cloud.positions) : 0;
  const Vec3d cloud_center = [&] {
    const Bounds b = bounding_box(cloud.positions);
    return (to_double(b.min) + to_double(b.max)) * 0.5;
  }();
  auto splat_for = [&](const Camera& camera) {
    if (o.image_splat > 0) return o.image_splat;
    const double on_screen = spacing * camera.fy / std::max(1e-12, length(eye_position(camera) - cloud_center));
    return static_cast<int>(std::clamp(std::lround(on_screen), 1L, 16L));
  };
  std::vector<std::string> warnings;

  for (std::size_t v = 0; v < views.size(); ++v) {
    ViewResult result;
    result.spec = views[v];
    const Camera& camera = views[v].camera;
    auto t = std::chrono::steady_clock::now();
    const bool depth_truth = scan_mode && !scan->labels.empty();
    std::vector<std::uint8_t> truth = labels_mode ? read_truth
                                      : depth_truth ? scan->labels[v]
                                                    : caster->visible(camera, surface.positions, truth_settings);
    result.ms_ground_truth = labels_mode || depth_truth ? 0 : ms_since(t);
    // Depth-image truth leaves some points unscored: the scores count only the others.
    std::vector<std::uint32_t> scored;
    if (depth_truth) {
      for (std::uint32_t i = 0; i < truth.size(); ++i)
        if (truth[i] != kLabelUnscored) scored.push_back(i);
    }
    auto only_scored = [&](const auto& values) {
      std::remove_cvref_t<decltype(values)> kept;
      kept.reserve(scored.size());
      for (std::uint32_t i : scored) kept.push_back(values[i]);
      return kept;
    };
    const std::vector<Vec3f> scored_positions = depth_truth ? only_scored(cloud.positions) : std::vector<Vec3f>{};
    if (depth_truth) truth = only_scored(truth);
    {
      const ProjectionMatrix projection = projection_matrix(camera);
      for (const Vec3f& p : cloud.positions) {
        std::uint32_t pixel = 0;
        float depth = 0;
        result.in_view += project_to_pixel(projection, camera.width, camera.height, p, pixel, depth) ? 1 : 0;
      }
    }

    if (dir && !o.no_images) result.image_splat = splat_for(camera);
    auto score = [&](const std::string& name, const std::vector<std::uint8_t>& predicted, double ms,
                     const PointsView& points) {
      OperatorResult r;
      const std::vector<std::uint8_t> subset = depth_truth ? only_scored(predicted) : std::vector<std::uint8_t>{};
      const std::vector<std::uint8_t>& scored_predicted = depth_truth ? subset : predicted;
      r.scores = score_visibility(scored_predicted, truth);
      r.pixels = score_pixels(camera, depth_truth ? scored_positions : cloud.positions, scored_predicted, truth);
      r.ms = ms;
      if (dir && !o.no_images) {
        r.image = "view" + two_digits(v) + "_" + name + ".png";
        ErrorImageSettings settings = image_settings;
        settings.splat_size = result.image_splat;
        settings.error_splat_size = result.image_splat;
        const PointsView shown = depth_truth ? PointsView{scored_positions, {}, {}} : points;
        write_png((*dir / r.image).string(), error_image(camera, shown, scored_predicted, truth, settings));
      }
      result.operators.push_back(r);
    };
    for (const auto& op : builtin) {
      PointsView points = view(cloud);
      VisibilitySettings settings = op.settings;
      std::vector<Vec3f> turned;
      double ms_turn = 0;
      if (op.estimates_missing_normals && !cloud.has_normals()) {
        const CloudNormals& cn = estimated.at(op.orientation);
        if (op.follows_cloud) {
          settings.point_thickness = cn.thickness;
          settings.point_spacings = cn.spacing;
        }
        settings.point_spacing = cloud_spacing;
        const auto t_turn = std::chrono::steady_clock::now();
        if (op.orientation == ViewOrientation::batch_votes) {
          points.normals = batch_normals.at(op.orientation);
        } else {
          turned = orient_for_cameras(cn, cloud.positions, {&camera, 1}, settings);
          points.normals = turned;
        }
        ms_turn = ms_since(t_turn);
      }
      VisibilityResult vis = compute_visibility(camera, points, settings);
      for (const auto& w : vis.warnings)
        if (std::find(warnings.begin(), warnings.end(), w) == warnings.end()) warnings.push_back(w);
      score(op.name, vis.visible, vis.stats.ms_total + ms_turn, points);
    }
    for (const auto& op : external) {
      const std::string path = mask_path_for(op.pattern, v);
      std::vector<std::uint8_t> mask = read_mask_file(path);
      if (mask.size() != cloud.size())
        throw_bad_input(in_file(path), "the mask has " + std::to_string(mask.size()) + " lines; expected one per point, " +
                                           std::to_string(cloud.size()) + " (the points of points.ply, in order)");
      score(op.name, mask, -1, view(cloud));
    }
    if (!result.operators.empty()) {
      result.truly_visible = result.operators.front().pixels.truly_visible;
      result.density = result.operators.front().pixels.density;
      result.recall_ceiling = result.operators.front().pixels.recall_ceiling;
    }
    if (o.write_labels) {
      PlyWriteOptions ply;
      ply.visible = truth;
      write_ply((*dir / ("labels_" + std::to_string(v) + ".ply")).string(), cloud, ply);
      write_file_atomic((*dir / ("camera_" + std::to_string(v) + ".json")).string(), camera_to_json(camera) + "\n");
    }
    if (!o.quiet) {
      out << "view " << v + 1 << "/" << views.size() << " (" << result.spec.kind << "): " << result.truly_visible
          << " of " << cloud.size() << " points truly visible, density " << fixed(result.density, 2);
      for (std::size_t i = 0; i < report.operators.size(); ++i)
        out << ", " << report.operators[i].name << " F1 " << fixed(result.operators[i].scores.f1);
      out << "\n";
    }
    report.views.push_back(std::move(result));
  }
  if (!o.quiet) print_warnings(warnings, err);

  const std::string md = markdown(report);
  if (dir) {
    json j = report_json(report, input);
    j["warnings"] = warnings;
    j["ms_normal_estimate"] = estimated.empty() ? json(nullptr) : json(ms_normal_estimate);
    write_json_file((*dir / "eval.json").string(), j);
    write_file_atomic((*dir / "eval.md").string(), md);
    // Last, so a page that exists refers to images that exist.
    write_file_atomic((*dir / "index.html").string(), index_html(report, image_settings, !o.no_images));
  }
  if (!o.quiet) {
    out << "\n" << md;
    if (dir) out << "\nwrote " << (*dir / "index.html").string() << "\n";
  }
  return kExitSuccess;
}

}  // namespace

CLI::App* register_eval_command(CLI::App& app, CommandRunner* run) {
  auto o = std::make_shared<EvalOptions>();
  auto given = std::make_shared<GivenOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Score the visibility operators against ray-cast ground truth on a mesh (or against labels)");
  cmd->add_option("MESH", o->mesh, "Triangle mesh (.ply, .obj) to sample points on and ray-cast against");
  const char* points_group = "Points";
  given->points = cmd->add_option("-n,--points", o->points, "Sample N points uniformly over the surface area")
                      ->capture_default_str()
                      ->group(points_group);
  given->vertices = cmd->add_flag("--vertices", o->vertices, "Take the mesh's vertices (as the paper did)")->group(points_group);
  given->vertices->excludes(given->points);
  given->seed = cmd->add_option("--seed", o->seed, "Random seed of sampling, noise and --nonuniform")
                    ->capture_default_str()
                    ->group(points_group);
  given->noise = cmd->add_option("--noise", o->noise,
                                 "Gaussian position noise, sigma per coordinate as a fraction of the diagonal "
                                 "(truth stays that of the exact surface points)")
                     ->capture_default_str()
                     ->group(points_group);
  given->nonuniform = cmd->add_flag("--nonuniform", o->nonuniform,
                                    "Keep every point with x below the centre and 1 in 10 of the others")
                          ->group(points_group);
  cmd->add_flag("--no-normals", o->no_normals, "Remove the normals before running the operators")->group(points_group);
  cmd->add_option("--outliers", o->outliers, "Add this fraction of outliers, uniform in the bounding box")
      ->capture_default_str()
      ->group(points_group);
  cmd->add_option("--scan", o->scan,
                  "SPEC.json: a simulated LiDAR or fused RGB-D scan, or real RGB-D frames, with its views and truth "
                  "(include/pointvis/scan_simulation.h); instead of MESH")
      ->group(points_group);

  const char* views_group = "Views";
  given->views = cmd->add_option("--views", o->views, "Cameras on a Fibonacci sphere, framing the model (0 with --camera)")
                     ->capture_default_str()
                     ->group(views_group);
  given->close_ups = cmd->add_option("--close-ups", o->close_ups, "Close-up cameras, points sparse on screen (0 with --camera)")
                         ->capture_default_str()
                         ->group(views_group);
  cmd->add_option("--camera", o->cameras, "Camera JSON file(s), each one camera or a list; used before the generated views")
      ->group(views_group);
  given->size = cmd->add_option("--size", o->size, "Image size WxH of the generated views (default 1024x1024)")->group(views_group);
  given->fov = cmd->add_option("--fov", o->fov, "Vertical field of view of the generated views, degrees")
                   ->capture_default_str()
                   ->group(views_group);

  const char* truth_group = "Ground truth";
  cmd->add_option("--labels", o->labels, "Score against this PLY's 'visible' vertex property instead of ray casting (no MESH)")
      ->group(truth_group);
  given->tolerance = cmd->add_option("--tolerance", o->tolerance,
                                     "Ray-cast tolerance as a fraction of the mesh's bounding-box diagonal")
                         ->check(CLI::NonNegativeNumber)
                         ->capture_default_str()
                         ->group(truth_group);
  given->threads = cmd->add_option("--threads", o->threads, "Ray-casting threads (0: one per core)")
                       ->capture_default_str()
                       ->group(truth_group);

  const char* ops_group = "Operators";
  cmd->add_option("--k", o->k, "Window filter k of the paper's operators")
      ->check(CLI::PositiveNumber)
      ->capture_default_str()
      ->group(ops_group);
  cmd->add_option("--operator-mask", o->operator_masks,
                  "NAME=MASK.txt: an external operator's masks, one 0/1 line per point of points.ply; {view} in "
                  "MASK is replaced by the view index")
      ->group(ops_group);

  const char* output_group = "Output";
  cmd->add_option("-o,--output", o->output_dir, "Output folder (created if its parent exists); without it only the table is printed")
      ->group(output_group);
  cmd->add_flag("--no-images", o->no_images, "Skip the per-view error images")->group(output_group);
  cmd->add_flag("--alternatives", o->alternatives,
                "Also score the alternatives to ours that docs/accuracy.md measures (alternative_operators in eval.h)")
      ->group(ops_group);
  cmd->add_option("--image-splat", o->image_splat,
                  "Error-image point size in pixels (0: the point spacing seen from the camera, per view)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str()
      ->group(output_group);
  given->write_labels = cmd->add_flag("--write-labels", o->write_labels,
                                      "Also write labels_V.ply (points + 'visible' truth) and camera_V.json per view")
                            ->group(output_group);
  cmd->add_flag("-q,--quiet", o->quiet, "No progress, table or warnings")->group(output_group);

  *run = [o, given](std::ostream& out, std::ostream& err) { return run_eval(*o, *given, out, err); };
  return cmd;
}

}  // namespace pointvis::cli
