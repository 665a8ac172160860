// The names of the library's settings, and its counts as JSON, in every front end and report
// (report.h).
#include <utility>

#include <nlohmann/json.hpp>

#include "core/name_table.h"
#include "pointvis/report.h"

namespace pointvis {

std::string visibility_mode_name(VisibilityMode mode) { return mode == VisibilityMode::pixel ? "pixel" : "surface"; }

std::string gap_mode_name(GapMode mode) {
  static constexpr std::pair<const char*, GapMode> kNames[] = {
      {"hide", GapMode::hide}, {"fill", GapMode::fill}, {"mark", GapMode::mark}};
  return name_of(mode, kNames);
}

std::vector<std::string> stage_names(const Stages& stages) {
  std::vector<std::string> names;
  if (stages.back_points) names.push_back("back_points");
  if (stages.depth) names.push_back("depth");
  if (stages.window) names.push_back("window");
  return names;
}

std::string visibility_stats_json(const VisibilityStats& s) {
  const nlohmann::json j = {
      {"points_in", s.points_in},         {"outside_view", s.outside_view},   {"back_points", s.back_points},
      {"depth_hidden", s.depth_hidden},   {"window_hidden", s.window_hidden}, {"filled", s.filled},
      {"surface_added", s.surface_added}, {"visible", s.visible},             {"ms_back_points", s.ms_back_points},
      {"ms_depth", s.ms_depth},           {"ms_window", s.ms_window},         {"ms_fill", s.ms_fill},
      {"ms_surface", s.ms_surface},       {"ms_total", s.ms_total},
      // Unusable points keep their slot and are counted (issue 10, item 6).
      {"invalid_points", s.invalid_points}, {"points_without_normal", s.points_without_normal}};
  return j.dump();
}

}  // namespace pointvis
