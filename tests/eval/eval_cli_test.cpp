// `pointvis eval` end to end: the files it writes agree with each other, labels round-trip, an
// external mask equal to the truth scores 1, and bad options fail with the documented exit codes.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "pointvis/eval.h"
#include "pointvis/pointvis.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSpot = shell_quote(test::data_path("spot.ply"));
// Small and fast: 4000 points, 2 sphere views and 1 close-up at 96x96.
const std::string kSmallRun = kSpot + " --points 4000 --views 2 --close-ups 1 --size 96x96 --quiet";

json read_json(const std::string& path) { return json::parse(test::read_text(path)); }

TEST(EvalCli, MeshRunWritesConsistentFiles) {
  test::TempDir dir;
  std::string out;
  ASSERT_EQ(pointvis_cli("eval " + kSmallRun + " -o " + shell_quote(dir.file("run")), &out), 0) << out;
  for (const char* name : {"eval.json", "eval.md", "index.html", "points.ply", "cameras.json", "view00_paper.png",
                           "view02_ours.png", "view01_paper-cull-depth.png"})
    EXPECT_TRUE(fs::exists(dir.file("run/") + name)) << name;
  const json j = read_json(dir.file("run/eval.json"));
  EXPECT_EQ(j.at("points").get<std::size_t>(), 4000u);
  ASSERT_EQ(j.at("views").size(), 3u);
  EXPECT_EQ(j.at("views")[2].at("kind"), "close-up");
  EXPECT_EQ(read_cameras_json(dir.file("run/cameras.json")).size(), 3u);
  EXPECT_EQ(read_point_cloud(dir.file("run/points.ply")).size(), 4000u);
  for (const json& v : j.at("views")) {
    ASSERT_EQ(v.at("operators").size(), 4u);  // paper, ours, paper-cull-depth, in-view
    for (const auto& [name, s] : v.at("operators").items()) {
      const auto tp = s.at("true_positives").get<std::size_t>(), fn = s.at("false_negatives").get<std::size_t>();
      EXPECT_EQ(tp + s.at("false_positives").get<std::size_t>() + fn + s.at("true_negatives").get<std::size_t>(),
                4000u)
          << name;
      // Every operator is scored against the same truth.
      EXPECT_EQ(tp + fn, v.at("truly_visible").get<std::size_t>()) << name;
    }
  }
  EXPECT_NE(test::read_text(dir.file("run/index.html")).find("<svg"), std::string::npos);
  EXPECT_NE(test::read_text(dir.file("run/eval.md")).find("| paper |"), std::string::npos);
}

TEST(EvalCli, LabelsRoundTripAndATruthMaskScoresOne) {
  test::TempDir dir;
  std::string out;
  const std::string run = shell_quote(dir.file("run"));
  ASSERT_EQ(pointvis_cli("eval " + kSmallRun + " --no-images --write-labels -o " + run, &out), 0) << out;
  const json first = read_json(dir.file("run/eval.json"));

  // The truth of view 1 as labels: scoring against them reproduces that view's counts exactly.
  ASSERT_EQ(pointvis_cli("eval --labels " + shell_quote(dir.file("run/labels_1.ply")) + " --camera " +
                             shell_quote(dir.file("run/camera_1.json")) + " --quiet --no-images -o " +
                             shell_quote(dir.file("labels")),
                         &out),
            0)
      << out;
  const json second = read_json(dir.file("labels/eval.json"));
  ASSERT_EQ(second.at("views").size(), 1u);
  for (const char* op : {"paper", "ours", "paper-cull-depth"})
    for (const char* count : {"true_positives", "false_positives", "false_negatives", "true_negatives"})
      EXPECT_EQ(second["views"][0]["operators"][op][count], first["views"][1]["operators"][op][count]) << op << " " << count;

  // The truth as an external operator's masks, one per view through {view}: a perfect score.
  for (int v = 0; v < 3; ++v) {
    PlyData labels = read_ply(dir.file("run/labels_" + std::to_string(v) + ".ply"));
    std::vector<std::uint8_t> truth;
    for (const ScalarAttribute& a : labels.points.extra)
      if (a.name == "visible")
        for (double x : a.values) truth.push_back(x != 0 ? 1 : 0);
    ASSERT_EQ(truth.size(), 4000u);
    write_mask_file(dir.file("truth_" + std::to_string(v) + ".txt"), truth);
  }
  ASSERT_EQ(pointvis_cli("eval " + kSmallRun + " --no-images -o " + run + " --operator-mask " +
                             shell_quote("truth=" + dir.file("truth_{view}.txt")),
                         &out),
            0)
      << out;
  const json third = read_json(dir.file("run/eval.json"));
  for (const json& v : third.at("views")) {
    EXPECT_EQ(v["operators"]["truth"]["f1"].get<double>(), 1.0);
    EXPECT_EQ(v["operators"]["truth"]["false_positives"].get<std::size_t>(), 0u);
  }
  EXPECT_EQ(third["summary"]["truth"]["f1"].get<double>(), 1.0);
}

TEST(EvalCli, HarderCloudsOptionsReachTheOutput) {
  test::TempDir dir;
  std::string out;
  ASSERT_EQ(pointvis_cli("eval " + kSmallRun + " --no-images --noise 0.005 --nonuniform --no-normals -o " +
                             shell_quote(dir.file("run")),
                         &out),
            0)
      << out;
  const json j = read_json(dir.file("run/eval.json"));
  const PointCloud points = read_point_cloud(dir.file("run/points.ply"));
  EXPECT_FALSE(points.has_normals());
  // One half kept whole, a tenth of the other: a little over 55 % of 4000.
  EXPECT_LT(points.size(), 2600u);
  EXPECT_GT(points.size(), 2000u);
  EXPECT_EQ(j.at("points").get<std::size_t>(), points.size());
  EXPECT_EQ(j.at("sampling").at("noise").get<double>(), 0.005);
  EXPECT_TRUE(j.at("sampling").at("nonuniform").get<bool>());
  EXPECT_FALSE(j.at("sampling").at("normals").get<bool>());
}

TEST(EvalCli, BadOptionsAndInputsFailWithTheirExitCodes) {
  test::TempDir dir;
  std::string out;
  EXPECT_EQ(pointvis_cli("eval --quiet", &out), 2) << out;  // nothing to evaluate
  EXPECT_EQ(pointvis_cli("eval " + kSpot + " --labels x.ply --camera c.json", &out), 2) << out;
  EXPECT_EQ(pointvis_cli("eval --labels x.ply", &out), 2) << out;  // no camera
  EXPECT_EQ(pointvis_cli("eval --labels x.ply --camera c.json --points 10", &out), 2) << out;
  EXPECT_EQ(pointvis_cli("eval " + kSpot + " --vertices --points 10", &out), 2) << out;
  EXPECT_EQ(pointvis_cli("eval " + kSmallRun + " --operator-mask 'bad name=m.txt'", &out), 2) << out;
  EXPECT_EQ(pointvis_cli("eval " + kSmallRun + " --operator-mask paper=m_{view}.txt", &out), 2) << out;
  EXPECT_EQ(pointvis_cli("eval " + kSmallRun + " --operator-mask one=m.txt", &out), 2) << out;  // 3 views, no {view}
  test::write_text(dir.file("short_0.txt"), "1\n0\n");
  EXPECT_EQ(pointvis_cli("eval " + kSpot + " --points 4000 --views 1 --close-ups 0 --size 96x96 --operator-mask " +
                             shell_quote("short=" + dir.file("short_{view}.txt")),
                         &out),
            3)
      << out;
  EXPECT_NE(out.find("short_0.txt"), std::string::npos) << out;
  EXPECT_EQ(pointvis_cli("eval " + shell_quote(dir.file("missing.ply")) + " --quiet", &out), 3) << out;
  test::write_text(dir.file("a_file"), "x");  // a folder cannot be made where a file is
  EXPECT_EQ(pointvis_cli("eval " + kSmallRun + " -o " + shell_quote(dir.file("a_file/dir")), &out), 4) << out;
}

// Issue 9: --views N is N views (the default close-ups are not added to a count the user gave).
TEST(EvalCli, ViewsMeansWhatItSays) {
  test::TempDir dir;
  std::string out;
  ASSERT_EQ(pointvis_cli("eval " + kSpot + " --points 2000 --views 2 --size 64x64 --no-images --quiet -o " +
                             shell_quote(dir.file("two")),
                         &out),
            0)
      << out;
  const json two = read_json(dir.file("two/eval.json"));
  ASSERT_EQ(two.at("views").size(), 2u);
  for (const json& v : two.at("views")) EXPECT_EQ(v.at("kind"), "sphere");
  ASSERT_EQ(pointvis_cli("eval " + kSpot + " --points 2000 --close-ups 1 --size 64x64 --no-images --quiet -o " +
                             shell_quote(dir.file("one")),
                         &out),
            0)
      << out;
  const json one = read_json(dir.file("one/eval.json"));
  ASSERT_EQ(one.at("views").size(), 1u);
  EXPECT_EQ(one.at("views")[0].at("kind"), "close-up");
  // Every count has an upper bound: a huge view count is refused before any work (issue 10 item 9).
  EXPECT_EQ(pointvis_cli("eval " + kSpot + " --views 2147483647 --quiet", &out), 2) << out;
  EXPECT_EQ(pointvis_cli("eval " + kSpot + " --points 0 --quiet", &out), 2) << out;
  // --k 0 names what was typed, not a 300-digit bound (issue 10 item 12).
  EXPECT_EQ(pointvis_cli("eval " + kSpot + " --k 0 --quiet", &out), 2) << out;
  EXPECT_NE(out.find("expected a positive number; got '0'"), std::string::npos) << out;
  EXPECT_LT(out.size(), 300u) << out;
}

}  // namespace
}  // namespace pointvis
