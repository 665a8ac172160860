// Reports: the pages, tables, plots and names the commands write, as text, written once for every
// front end. Every function returns the text; the caller writes it (write_file_atomic, files.h).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pointvis/eval.h"
#include "pointvis/render.h"
#include "pointvis/visibility.h"

namespace pointvis {

// ---- Names ---------------------------------------------------------------------------------------
/// "pixel" or "surface": the names of VisibilityMode in the CLI, Python and every report.
std::string visibility_mode_name(VisibilityMode mode);
/// "hide", "fill" or "mark".
std::string gap_mode_name(GapMode mode);
/// The enabled stages, in order: "back_points", "depth", "window" (Stages' field names).
std::vector<std::string> stage_names(const Stages& stages);

/// The counts and timings of a view as a JSON object (what every command's stats file holds).
std::string visibility_stats_json(const VisibilityStats& stats);

// ---- HTML ----------------------------------------------------------------------------------------
/// `text` with &, <, > and " replaced by their entities, safe inside elements and quoted attributes.
std::string html_escape(std::string_view text);

// ---- `pointvis eval` -------------------------------------------------------------------------------
/// eval.md: the mean table over the views (one row per operator), the recall ceiling and density,
/// and the per-view F1 table.
std::string eval_markdown(const EvalReport& report);
/// eval.json: what eval_markdown shows and every per-view count, the cameras, the settings.
std::string eval_json(const EvalReport& report);
/// F1 against on-screen density (log scale), one marker per view and operator, as an SVG element.
std::string f1_density_svg(const EvalReport& report);
/// index.html: the tables, the plot and (when report.images) the error images with their key.
std::string eval_html(const EvalReport& report);

// ---- `pointvis figures` -----------------------------------------------------------------------------
/// index.html of the figure sequence: a row of figures per model, with a table of what each stage
/// removed and cost.
std::string figures_html(const PaperFiguresReport& report);
/// stats.json of the figure sequence.
std::string figures_json(const PaperFiguresReport& report);

}  // namespace pointvis
