// The report writers of `pointvis eval`: every operator and view appears, the JSON parses back to
// the report's numbers, and text from the inputs is escaped in the page.
#include "pointvis/report.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace pointvis {
namespace {

EvalReport two_operator_report() {
  EvalReport r;
  r.title = "a<b>&\"c\".ply";
  r.description = "2 views.";
  r.input.mesh = r.title;
  r.input.points = 10;
  r.operators = {{"paper", "pixel", {}, false, {}}, {"mine", "external", {}, false, "m_{view}.txt"}};
  for (int v = 0; v < 2; ++v) {
    EvalView view;
    view.camera = make_pinhole_camera(8, 6, 10, 10, 4, 3, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 5, 0, 0, 0, 1});
    view.kind = "sphere";
    view.density = 1 + v;
    view.truly_visible = 4;
    for (double f1 : {0.5 + 0.25 * v, 1.0}) {
      EvalOperatorResult o;
      o.scores.f1 = f1;
      o.ms = f1 < 1 ? 2.0 : -1;
      view.operators.push_back(o);
    }
    r.views.push_back(view);
  }
  return r;
}

TEST(EvalReportWriters, MarkdownJsonSvgAndHtmlHoldEveryOperatorAndView) {
  const EvalReport r = two_operator_report();
  const OperatorMeans paper = operator_means(r, 0), mine = operator_means(r, 1);
  EXPECT_DOUBLE_EQ(paper.f1, 0.625);
  EXPECT_DOUBLE_EQ(paper.min_f1, 0.5);
  EXPECT_TRUE(paper.timed);
  EXPECT_FALSE(mine.timed);
  EXPECT_DOUBLE_EQ(mean_density(r), 1.5);

  const std::string md = eval_markdown(r);
  EXPECT_NE(md.find("| paper | "), std::string::npos) << md;
  EXPECT_NE(md.find("| mine | "), std::string::npos) << md;
  EXPECT_NE(md.find("0.6250"), std::string::npos) << md;

  const nlohmann::json j = nlohmann::json::parse(eval_json(r));
  EXPECT_EQ(j.at("command"), "eval");
  EXPECT_EQ(j.at("views").size(), 2u);
  EXPECT_DOUBLE_EQ(j.at("summary").at("paper").at("f1").get<double>(), 0.625);
  EXPECT_TRUE(j.at("summary").at("mine").at("ms").is_null());
  EXPECT_EQ(j.at("operators").at(1).at("settings").at("masks"), "m_{view}.txt");

  const std::string svg = f1_density_svg(r);
  std::size_t circles = 0;
  for (auto pos = svg.find("<circle"); pos != std::string::npos; pos = svg.find("<circle", pos + 1)) ++circles;
  EXPECT_EQ(circles, 2u * 2u + 2u);  // one per view and operator, one per legend entry

  const std::string html = eval_html(r);
  EXPECT_NE(html.find("a&lt;b&gt;&amp;&quot;c&quot;.ply"), std::string::npos);
  EXPECT_EQ(html.find("a<b>"), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
}

TEST(ReportNames, OneNamePerSetting) {
  EXPECT_EQ(html_escape("<&>\"'"), "&lt;&amp;&gt;&quot;'");
  EXPECT_EQ(visibility_mode_name(VisibilityMode::surface), "surface");
  EXPECT_EQ(gap_mode_name(GapMode::mark), "mark");
  EXPECT_EQ(stage_names({true, true, false}), (std::vector<std::string>{"back_points", "depth"}));
  VisibilityStats s;
  s.visible = 7;
  EXPECT_EQ(nlohmann::json::parse(visibility_stats_json(s)).at("visible"), 7);
}

}  // namespace
}  // namespace pointvis
