// run_eval: the report's counts agree with each other and with scoring the library's operators by
// hand (compute_visibility against the ray-cast truth), and bad settings are refused before work.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "pointvis/io.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

EvalSettings small_run() {
  EvalSettings s;
  s.mesh = test::data_path("spot.ply");
  s.points = 3000;
  s.sphere_views = 2;
  s.close_ups = 1;
  s.width = s.height = 80;
  return s;
}

TEST(RunEval, ScoresAreThoseOfTheOperatorsRunByHand) {
  const EvalSettings s = small_run();
  std::size_t called = 0;
  const EvalReport r = run_eval(s, [&](const EvalReport& report, std::size_t v) {
    EXPECT_EQ(v, called++);
    EXPECT_EQ(report.views.size(), 3u);
  });
  EXPECT_EQ(called, 3u);
  ASSERT_EQ(r.views.size(), 3u);
  ASSERT_EQ(r.operators.size(), 4u);  // paper, ours, paper-cull-depth, in-view
  EXPECT_EQ(r.operators[0].name, "paper");
  EXPECT_EQ(r.views[2].kind, "close-up");
  EXPECT_EQ(r.input.points, 3000u);

  // By hand: the same points, cameras and operators.
  const Mesh mesh = read_mesh(s.mesh);
  SampleSettings sample;
  sample.count = s.points;
  const PointCloud cloud = sample_mesh(mesh, sample);
  const RayCaster caster(mesh);
  const std::vector<NamedOperator> ops = standard_operators(s.paper_k);
  for (std::size_t v = 0; v < r.views.size(); ++v) {
    const std::vector<std::uint8_t> truth = caster.visible(r.views[v].camera, cloud.positions);
    for (std::size_t o = 0; o < ops.size(); ++o) {
      const VisibilityScores want =
          score_visibility(compute_visibility(r.views[v].camera, view(cloud), ops[o].settings).visible, truth);
      const VisibilityScores& got = r.views[v].operators[o].scores;
      EXPECT_EQ(got.true_positives, want.true_positives) << "view " << v << " " << ops[o].name;
      EXPECT_EQ(got.false_positives, want.false_positives) << "view " << v << " " << ops[o].name;
      EXPECT_EQ(got.false_negatives, want.false_negatives) << "view " << v << " " << ops[o].name;
      EXPECT_EQ(got.true_positives + got.false_negatives, r.views[v].truly_visible);
    }
  }
  const OperatorMeans m = operator_means(r, 1);
  EXPECT_GT(m.f1, 0.9);
  EXPECT_TRUE(m.timed);
  EXPECT_LT(r.ms_normal_estimate, 0);  // the points have normals
}

TEST(RunEval, WritesTheReportFolderWithThePageLast) {
  test::TempDir dir;
  EvalSettings s = small_run();
  s.output_dir = dir.file("run");
  s.write_labels = true;
  const EvalReport r = run_eval(s);
  for (const char* name : {"points.ply", "cameras.json", "eval.json", "eval.md", "index.html", "labels_0.ply",
                           "camera_2.json", "view00_paper.png", "view02_ours.png"})
    EXPECT_TRUE(std::filesystem::exists(dir.file("run/") + name)) << name;
  EXPECT_EQ(read_cameras_json(dir.file("run/cameras.json")).size(), 3u);
  EXPECT_EQ(r.views[0].operators[0].image, "view00_paper.png");
}

TEST(RunEval, BadSettingsAreRefusedBeforeAnyWork) {
  EvalSettings s = small_run();
  s.labels = "x.ply";
  test::expect_error(ErrorKind::bad_argument, [&] { run_eval(s); });
  s = small_run();
  s.sphere_views = kMaxEvalViews + 1;
  test::expect_error(ErrorKind::bad_argument, [&] { run_eval(s); });
  s = small_run();
  s.points = kMaxEvalPoints + 1;
  test::expect_error(ErrorKind::bad_argument, [&] { run_eval(s); });
  s = small_run();
  s.external = {{"paper", "m_{view}.txt"}};
  const Error e = test::expect_error(ErrorKind::bad_argument, [&] { run_eval(s); });
  EXPECT_NE(std::string(e.what()).find("taken"), std::string::npos) << e.what();
  s = small_run();
  s.write_labels = true;
  test::expect_error(ErrorKind::bad_argument, [&] { run_eval(s); });
  s = small_run();
  s.mesh = "/nonexistent/mesh.ply";
  test::expect_error(ErrorKind::bad_input, [&] { run_eval(s); });
}

}  // namespace
}  // namespace pointvis
