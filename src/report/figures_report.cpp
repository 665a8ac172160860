// The report of `pointvis figures` (report.h): index.html and stats.json of the figure sequence.
#include <sstream>

#include <nlohmann/json.hpp>

#include "pointvis/report.h"

namespace pointvis {
namespace {

using nlohmann::json;

std::string ms_text(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", ms);
  return buf;
}


}  // namespace

std::string figures_html(const PaperFiguresReport& report) {
  const FiguresSettings& size = report.settings;
  const double k = report.settings.k;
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
    << size.height << ", window filter k = " << k << ". Made by " << html_escape(report.settings.generator)
    << "; the numbers are in <a href=\"stats.json\">stats.json</a>.</p>\n";
  for (const auto& m : report.models) {
    h << "<section>\n<h2>" << html_escape(m.name) << " (" << m.points << " points)</h2>\n"
      << "<p>Visibility computed at " << m.visibility_camera.width << "&times;" << m.visibility_camera.height
      << " pixels (about one point per pixel, as the paper's rules assume); each point drawn "
      << m.splat_size << " image pixel" << (m.splat_size > 1 ? "s" : "") << " across.</p>\n<div class=\"row\">\n";
    for (const auto& f : m.figures) {
      h << "<figure><img src=\"" << html_escape(f.file) << "\" alt=\"" << html_escape(m.name) << ", Figure "
        << f.number << ": " << html_escape(f.title) << "\" width=\"" << size.width << "\" height=\"" << size.height
        << "\">\n<figcaption><b>Figure " << f.number << "</b>: " << html_escape(f.caption) << "<br>"
        << f.stats.visible << " points drawn";
      if (f.stats.filled) h << " + " << f.stats.filled << " inserted";
      if (f.gaps == GapMode::mark) h << ", " << f.stats.window_hidden << " marked";
      h << ".</figcaption></figure>\n";
    }
    h << "</div>\n";
    // The full pipeline (Figure 8's run) says what each stage removed and what it cost.
    const VisibilityStats& s = m.figures.back().stats;
    h << "<table>\n<tr><th>stage</th><th>points removed</th><th>ms</th></tr>\n"
      << "<tr><td>outside the view</td><td>" << s.outside_view << "</td><td></td></tr>\n"
      << "<tr><td>1. back points (2.4)</td><td>" << s.back_points << "</td><td>" << ms_text(s.ms_back_points)
      << "</td></tr>\n"
      << "<tr><td>2. view-point visibility (2.5)</td><td>" << s.depth_hidden << "</td><td>" << ms_text(s.ms_depth)
      << "</td></tr>\n"
      << "<tr><td>3. window-dependent depth (2.6)</td><td>" << s.window_hidden << "</td><td>" << ms_text(s.ms_window)
      << "</td></tr>\n"
      << "<tr><td>gap filling: points inserted</td><td>" << s.filled << " added</td><td>" << ms_text(s.ms_fill)
      << "</td></tr>\n"
      << "<tr><th>visible of " << s.points_in << "</th><th>" << s.visible << "</th><th>" << ms_text(s.ms_total)
      << " total</th></tr>\n</table>\n</section>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

std::string figures_json(const PaperFiguresReport& report) {
  json models = json::array();
  for (const PaperFiguresModel& m : report.models) {
    json figures = json::array();
    for (const PaperFigure& f : m.figures)
      figures.push_back({{"figure", f.number},
                         {"file", f.file},
                         {"caption", f.caption},
                         {"stages", stage_names(f.stages)},
                         {"gaps", gap_mode_name(f.gaps)},
                         {"depth_test", f.depth_test},
                         {"stats", json::parse(visibility_stats_json(f.stats))}});
    models.push_back({{"name", m.name},
                      {"input", m.input},
                      {"points", m.points},
                      {"pixel_scale", m.pixel_scale},
                      {"splat_size", m.splat_size},
                      {"visibility_camera", json::parse(camera_to_json(m.visibility_camera))},
                      {"image_camera", json::parse(camera_to_json(m.image_camera))},
                      {"figures", figures},
                      {"warnings", m.warnings}});
  }
  json j = {{"command", "figures"},
            {"image", {{"width", report.settings.width}, {"height", report.settings.height}}},
            {"k", report.settings.k},
            {"complete", report.complete},
            {"models", models}};
  if (!report.complete) j["error"] = report.error;
  return j.dump(2) + "\n";
}

}  // namespace pointvis
