// A small subset of the accuracy benchmark (bench/accuracy, docs/accuracy.md) as a regression test:
// the library's operators against ray-cast truth on Spot and the bunny at a small size. Thresholds
// sit a little below the values measured when the test was written (in the comments); a change that
// makes an operator less accurate fails here, one that makes it better should raise them.
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

struct MeanScores {
  double f1 = 0, precision = 0, recall = 0, pixel_precision = 0;
};

/// Mean scores over 4 sphere views and 1 close-up at 256x256 of 20000 points sampled on `model`.
std::map<std::string, MeanScores> evaluate(const std::string& model, bool with_normals) {
  const Mesh mesh = read_mesh(test::data_path(model));
  SampleSettings sample;
  sample.count = 20000;
  sample.seed = 1;
  PointCloud cloud = sample_mesh(mesh, sample);
  const std::vector<Vec3f> surface = cloud.positions;
  if (!with_normals) cloud.normals.clear();
  const Bounds box = bounding_box(cloud.positions);
  std::vector<Camera> views = sphere_views(box, 4, 256, 256);
  for (const Camera& c : close_up_views(box, 1, 256, 256)) views.push_back(c);
  const std::vector<Vec3f> estimated = with_normals ? std::vector<Vec3f>{} : estimate_normals(cloud.positions).normals;
  const RayCaster caster(mesh);
  std::map<std::string, MeanScores> means;
  for (const Camera& camera : views) {
    const auto truth = caster.visible(camera, surface);
    for (const NamedOperator& op : standard_operators()) {
      PointsView points = view(cloud);
      if (op.estimates_missing_normals && !with_normals) points.normals = estimated;
      const auto predicted = compute_visibility(camera, points, op.settings).visible;
      const VisibilityScores s = score_visibility(predicted, truth);
      const PixelScores p = score_pixels(camera, cloud.positions, predicted, truth);
      MeanScores& m = means[op.name];
      const double n = static_cast<double>(views.size());
      m.f1 += s.f1 / n;
      m.precision += s.precision / n;
      m.recall += s.recall / n;
      m.pixel_precision += p.pixel_precision / n;
    }
  }
  for (const auto& [name, m] : means)
    std::printf("%s %s: F1 %.4f precision %.4f recall %.4f pixel precision %.4f\n", model.c_str(), name.c_str(),
                m.f1, m.precision, m.recall, m.pixel_precision);
  return means;
}

TEST(EvalAccuracyRegression, SpotWithNormals) {
  auto m = evaluate("spot.ply", true);
  EXPECT_GT(m["ours"].f1, 0.975);              // measured 0.9808
  EXPECT_GT(m["paper"].f1, 0.81);              // measured 0.8207 (recall 0.7131: one point per pixel)
  EXPECT_GT(m["paper"].pixel_precision, 0.97); // measured 0.9802
  EXPECT_GT(m["paper-cull-depth"].f1, 0.79);   // measured 0.8003
  // The window filter's job: displayed pixels that show the visible surface (0.9802 against 0.9099).
  EXPECT_GT(m["paper"].pixel_precision, m["paper-cull-depth"].pixel_precision);
}

TEST(EvalAccuracyRegression, BunnyWithNormals) {
  auto m = evaluate("bunny.ply", true);
  EXPECT_GT(m["ours"].f1, 0.955);              // measured 0.9662
  EXPECT_GT(m["paper"].f1, 0.815);             // measured 0.8247
  EXPECT_GT(m["paper"].pixel_precision, 0.95); // measured 0.9600
  EXPECT_GT(m["paper-cull-depth"].f1, 0.79);   // measured 0.8025
}

TEST(EvalAccuracyRegression, SpotWithoutNormals) {
  auto m = evaluate("spot.ply", false);
  EXPECT_GT(m["ours"].f1, 0.955);              // measured 0.9640, on estimated normals
  EXPECT_GT(m["paper"].f1, 0.715);             // measured 0.7279
  EXPECT_GT(m["paper-cull-depth"].f1, 0.58);   // measured 0.5899: without back-point removal
}

}  // namespace
}  // namespace pointvis
