// The report of `pointvis eval` (report.h): eval.md, eval.json, index.html and its F1 plot, from an
// EvalReport (eval.h, run_eval).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "pointvis/eval.h"
#include "pointvis/report.h"

namespace pointvis {

OperatorMeans operator_means(const EvalReport& report, std::size_t op) {
  const std::vector<EvalView>& views = report.views;
  OperatorMeans m;
  if (views.empty()) return m;
  for (const auto& v : views) {
    const EvalOperatorResult& r = v.operators[op];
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

double mean_density(const EvalReport& r) {
  double sum = 0;
  for (const auto& v : r.views) sum += v.density;
  return r.views.empty() ? 0 : sum / static_cast<double>(r.views.size());
}

double mean_recall_ceiling(const EvalReport& r) {
  double sum = 0;
  for (const auto& v : r.views) sum += v.recall_ceiling;
  return r.views.empty() ? 1 : sum / static_cast<double>(r.views.size());
}

namespace {

using nlohmann::json;

std::string fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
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

json means_to_json(const OperatorMeans& m) {
  return {{"precision", m.precision}, {"recall", m.recall}, {"f1", m.f1}, {"min_f1", m.min_f1},
          {"accuracy", m.accuracy}, {"pixel_precision", m.pixel_precision}, {"pixel_recall", m.pixel_recall},
          {"ms", m.timed ? json(m.ms) : json(nullptr)}};
}

json visibility_settings_to_json(const VisibilitySettings& s) {
  return {{"mode", visibility_mode_name(s.mode)}, {"stages", stage_names(s.stages)}, {"k", s.window.k},
          {"window_radius", s.window.radius}, {"surface_tolerance", s.surface_tolerance}};
}

json operator_settings_json(const EvalOperatorInfo& op) {
  if (op.kind == "external") return {{"masks", op.masks}};
  json settings = visibility_settings_to_json(op.settings);
  settings["estimates_missing_normals"] = op.estimates_missing_normals;
  return settings;
}

json input_json(const EvalInput& in) {
  if (!in.labels.empty()) return {{"labels", in.labels}, {"points", in.points}, {"ground_truth", "labels"}};
  return {{"mesh", in.mesh},
          {"points", in.points},
          {"ground_truth", "ray_cast"},
          {"sampling",
           {{"vertices", in.vertices}, {"count", in.count}, {"seed", in.seed}, {"noise", in.noise},
            {"nonuniform", in.nonuniform}, {"normals", in.normals}}},
          {"relative_tolerance", in.relative_tolerance},
          {"tolerance", in.tolerance},
          {"diagonal", in.diagonal}};
}

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

}  // namespace

std::string eval_markdown(const EvalReport& r) {
  std::ostringstream m;
  m << "# pointvis eval: " << r.title << "\n\n" << r.description << "\n\n";
  m << "Mean over " << r.views.size() << " view" << (r.views.size() == 1 ? "" : "s") << ":\n\n";
  m << "| operator | precision | recall | F1 | min F1 | accuracy | pixel precision | pixel recall | ms |\n"
    << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t o = 0; o < r.operators.size(); ++o) {
    OperatorMeans s = operator_means(r, o);
    m << "| " << r.operators[o].name << " | " << fixed(s.precision) << " | " << fixed(s.recall) << " | "
      << fixed(s.f1) << " | " << fixed(s.min_f1) << " | " << fixed(s.accuracy) << " | " << fixed(s.pixel_precision)
      << " | " << fixed(s.pixel_recall) << " | " << (s.timed ? fixed(s.ms, 1) : std::string("-")) << " |\n";
  }
  m << "\nOne point per pixel can recall at most " << fixed(mean_recall_ceiling(r))
    << " of the truly visible points (mean recall ceiling); on screen there are " << fixed(mean_density(r), 2)
    << " truly visible points per covered pixel (mean density).\n\n";
  m << "Per view F1:\n\n| view | kind | truly visible | density |";
  for (const auto& op : r.operators) m << " " << op.name << " |";
  m << "\n|---|---|---:|---:|";
  for (std::size_t o = 0; o < r.operators.size(); ++o) m << "---:|";
  m << "\n";
  for (std::size_t v = 0; v < r.views.size(); ++v) {
    const EvalView& view = r.views[v];
    m << "| " << v << " | " << view.kind << " | " << view.truly_visible << " | " << fixed(view.density, 2) << " |";
    for (const auto& op : view.operators) m << " " << fixed(op.scores.f1) << " |";
    m << "\n";
  }
  m << "\nprecision = TP / (TP + FP), recall = TP / (TP + FN) over points; pixel precision = displayed pixels "
       "showing a truly visible point / displayed pixels; density = truly visible points / pixels holding one "
       "(include/pointvis/eval.h).\n";
  return m.str();
}

std::string f1_density_svg(const EvalReport& r) {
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
      const EvalView& view = r.views[v];
      s << "<circle cx=\"" << sx(std::log10(std::max(view.density, 1e-3))) << "\" cy=\""
        << sy(view.operators[o].scores.f1) << "\" r=\"4\" fill=\"" << colour << "\" fill-opacity=\"0.75\"><title>"
        << html_escape(r.operators[o].name) << ", view " << v << " (" << view.kind << "): F1 "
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

std::string eval_html(const EvalReport& r) {
  const ErrorImageSettings& colours = r.image_colours;
  const bool images = r.images;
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
    OperatorMeans s = operator_means(r, o);
    h << "<tr><td>" << html_escape(r.operators[o].name) << "</td><td>" << fixed(s.precision) << "</td><td>"
      << fixed(s.recall) << "</td><td><b>" << fixed(s.f1) << "</b></td><td>" << fixed(s.min_f1) << "</td><td>"
      << fixed(s.accuracy) << "</td><td>" << fixed(s.pixel_precision) << "</td><td>" << fixed(s.pixel_recall)
      << "</td><td>" << (s.timed ? fixed(s.ms, 1) : std::string("-")) << "</td></tr>\n";
  }
  h << "</table>\n<p>Mean recall ceiling of one point per pixel: " << fixed(mean_recall_ceiling(r))
    << "; mean on-screen density: " << fixed(mean_density(r), 2) << " truly visible points per covered pixel.</p>\n";
  h << "<h2>F1 against on-screen density</h2>\n" << f1_density_svg(r);
  if (images) {
    h << "<h2>Where each operator is wrong</h2>\n<p>Colours:<span class=\"key\" style=\"background:"
      << css(colours.true_positive) << "\"></span>visible and found (shaded)<span class=\"key\" style=\"background:"
      << css(colours.false_negative) << "\"></span>visible but missed<span class=\"key\" style=\"background:"
      << css(colours.false_positive)
      << "\"></span>hidden but called visible, drawn on top of everything. Click an image for full size.</p>\n";
    for (std::size_t v = 0; v < r.views.size(); ++v) {
      const EvalView& view = r.views[v];
      h << "<h3>View " << v << " (" << view.kind << ")</h3>\n<p>" << view.truly_visible
        << " truly visible points, density " << fixed(view.density, 2) << ", recall ceiling "
        << fixed(view.recall_ceiling) << "; points drawn " << view.image_splat << " pixel"
        << (view.image_splat > 1 ? "s" : "") << " across.</p>\n<div class=\"row\">\n";
      for (std::size_t o = 0; o < r.operators.size(); ++o) {
        const EvalOperatorResult& op = view.operators[o];
        h << "<figure><a href=\"" << html_escape(op.image) << "\"><img src=\"" << html_escape(op.image) << "\" alt=\""
          << html_escape(r.operators[o].name) << ", view " << v << "\" width=\"" << view.camera.width
          << "\" height=\"" << view.camera.height << "\"></a><figcaption><b>" << html_escape(r.operators[o].name)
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

std::string eval_json(const EvalReport& r) {
  json j = input_json(r.input);
  j["command"] = "eval";
  json ops = json::array();
  for (const auto& op : r.operators)
    ops.push_back({{"name", op.name}, {"kind", op.kind}, {"settings", operator_settings_json(op)}});
  j["operators"] = ops;
  json views = json::array();
  for (std::size_t v = 0; v < r.views.size(); ++v) {
    const EvalView& view = r.views[v];
    json per_op = json::object();
    for (std::size_t o = 0; o < r.operators.size(); ++o) {
      const EvalOperatorResult& res = view.operators[o];
      json e = scores_to_json(res.scores);
      e["pixel"] = pixels_to_json(res.pixels);
      e["ms"] = res.ms >= 0 ? json(res.ms) : json(nullptr);
      if (!res.image.empty()) e["image"] = res.image;
      per_op[r.operators[o].name] = e;
    }
    views.push_back({{"index", v},
                     {"kind", view.kind},
                     {"source", view.source},
                     {"camera", json::parse(camera_to_json(view.camera))},
                     {"in_view", view.in_view},
                     {"truly_visible", view.truly_visible},
                     {"density", view.density},
                     {"recall_ceiling", view.recall_ceiling},
                     {"ms_ground_truth", view.ms_ground_truth},
                     {"operators", per_op}});
  }
  j["views"] = views;
  json summary = json::object();
  for (std::size_t o = 0; o < r.operators.size(); ++o) summary[r.operators[o].name] = means_to_json(operator_means(r, o));
  j["summary"] = summary;
  j["mean_density"] = mean_density(r);
  j["mean_recall_ceiling"] = mean_recall_ceiling(r);
  j["warnings"] = r.warnings;
  j["ms_normal_estimate"] = r.ms_normal_estimate >= 0 ? json(r.ms_normal_estimate) : json(nullptr);
  return j.dump(2) + "\n";
}

}  // namespace pointvis
