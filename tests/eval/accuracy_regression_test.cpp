// A small subset of the accuracy benchmark (bench/accuracy, docs/accuracy.md) as a regression test:
// the library's operators against ground truth on small versions of its cases: Spot and the bunny
// sampled, with and without normals; Spot standing on a floor, seen from low views; a simulated
// LiDAR scan; 0.5 % noise; 1 % outliers; the real RGB-D frames. Thresholds sit a little below the
// values measured when the test was written (in the comments); a change that makes an operator
// less accurate fails here, one that makes it better should raise them. Each case also asks that
// ours beats the trivial baseline (every point in the view visible).
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "pointvis/bench.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/pipeline.h"
#include "pointvis/sample.h"
#include "pointvis/scan_simulation.h"
#include "test_support.h"

namespace pointvis {
namespace {

struct MeanScores {
  double f1 = 0, precision = 0, recall = 0, pixel_precision = 0, min_f1 = 1;
};

/// A case: what the operators see, where the truth is cast (or read), and the views.
struct Case {
  std::string name;
  PointCloud cloud;              ///< operator input; normals or none
  std::vector<Vec3f> surface;    ///< truth positions (mesh truth)
  std::optional<RayCaster> scene;
  std::vector<std::vector<std::uint8_t>> labels;  ///< depth truth per view (kLabel*), instead of a mesh
  std::vector<Camera> views;
};

/// Mean scores per operator over the case's views, each operator run through the library's
/// batch call as `pointvis visible --cameras` and `pointvis eval` run it (compute_visible_masks:
/// estimated normals once per cloud, turned for each view alone). Printed, so a run shows the
/// figures the thresholds below were set from.
std::map<std::string, MeanScores> evaluate(const Case& c) {
  std::map<std::string, MeanScores> means;
  std::vector<std::vector<std::uint8_t>> truths;
  for (std::size_t v = 0; v < c.views.size(); ++v)
    truths.push_back(c.labels.empty() ? c.scene->visible(c.views[v], c.surface) : c.labels[v]);
  for (const NamedOperator& op : standard_operators()) {
    VisibleMasksSettings batch;
    batch.visibility = op.settings;
    batch.estimate_missing_normals = op.estimates_missing_normals;
    batch.normals.orientation = op.orientation;
    batch.normals_follow_cloud = op.follows_cloud;
    std::vector<std::vector<std::uint8_t>> masks(c.views.size());
    const VisibleMasksResult result = compute_visible_masks(view(c.cloud), c.views, batch, [&](const VisibleView& v) {
      masks[v.index].assign(v.visible.begin(), v.visible.end());
    });
    result.rethrow_if_failed();
    for (std::size_t v = 0; v < c.views.size(); ++v) {
      const Camera& camera = c.views[v];
      const std::vector<std::uint8_t>& truth = truths[v];
      std::vector<std::uint8_t> predicted = masks[v];
      std::vector<std::uint8_t> scored_truth = truth;
      std::vector<Vec3f> positions = c.cloud.positions;
      if (!c.labels.empty()) {  // depth truth: only the scored points count
        std::vector<std::uint8_t> p2, t2;
        std::vector<Vec3f> x2;
        for (std::size_t i = 0; i < truth.size(); ++i)
          if (truth[i] != kLabelUnscored) {
            p2.push_back(predicted[i]);
            t2.push_back(truth[i]);
            x2.push_back(positions[i]);
          }
        predicted = std::move(p2);
        scored_truth = std::move(t2);
        positions = std::move(x2);
      }
      const VisibilityScores s = score_visibility(predicted, scored_truth);
      const PixelScores p = score_pixels(camera, positions, predicted, scored_truth);
      MeanScores& m = means[op.name];
      const double n = static_cast<double>(c.views.size());
      m.f1 += s.f1 / n;
      m.precision += s.precision / n;
      m.recall += s.recall / n;
      m.pixel_precision += p.pixel_precision / n;
      m.min_f1 = std::min(m.min_f1, s.f1);
    }
  }
  for (const auto& [name, m] : means)
    std::printf("%s %s: F1 %.4f (min %.4f) precision %.4f recall %.4f pixel precision %.4f\n", c.name.c_str(),
                name.c_str(), m.f1, m.min_f1, m.precision, m.recall, m.pixel_precision);
  return means;
}

/// 20000 points sampled on `model`, 4 sphere views and 1 close-up at 256x256.
Case sampled(const std::string& model, bool with_normals, double noise = 0, double outliers = 0) {
  Case c;
  c.name = model;
  const Mesh mesh = read_mesh(test::data_path(model));
  SampleSettings sample;
  sample.count = 20000;
  sample.seed = 1;
  PointCloud surface = sample_mesh(mesh, sample);
  c.scene.emplace(mesh);
  if (outliers > 0) add_outliers(surface, outliers, 1);
  c.surface = surface.positions;
  c.cloud = surface;
  if (noise > 0) add_position_noise(c.cloud.positions, noise * c.scene->diagonal(), 1);
  if (!with_normals) c.cloud.normals.clear();
  const Bounds box = bounding_box(c.surface);
  c.views = sphere_views(box, 4, 256, 256);
  for (const Camera& cam : close_up_views(box, 1, 256, 256)) c.views.push_back(cam);
  return c;
}

/// Spot (unit diagonal) standing on a floor square 1.6 wide: the scene of issue 11's failure.
Mesh spot_on_a_floor() {
  Mesh mesh = read_mesh(test::data_path("spot.ply"));
  const Bounds b = bounding_box(mesh.positions);
  const double scale = 1.0 / length(to_double(b.max) - to_double(b.min));
  const Vec3d center = 0.5 * (to_double(b.min) + to_double(b.max));
  for (Vec3f& p : mesh.positions)
    p = to_float(Vec3d{(p.x - center.x) * scale, (p.y - b.min.y) * scale, (p.z - center.z) * scale});
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  for (const Vec3f corner : {Vec3f{-0.8f, 0, -0.8f}, Vec3f{0.8f, 0, -0.8f}, Vec3f{0.8f, 0, 0.8f}, Vec3f{-0.8f, 0, 0.8f}})
    mesh.positions.push_back(corner);
  mesh.triangles.push_back({base, base + 2, base + 1});  // facing +y
  mesh.triangles.push_back({base, base + 3, base + 2});
  if (!mesh.normals.empty()) mesh.normals.clear();
  if (!mesh.colors.empty()) mesh.colors.clear();
  return mesh;
}

/// Low cameras around the floor scene: elevations 5 to 40 degrees, one close.
std::vector<Camera> low_views() {
  std::vector<Camera> views;
  for (const auto& [azimuth, elevation, distance] :
       {std::tuple{20.0, 5.0, 1.6}, {110.0, 12.0, 1.5}, {200.0, 25.0, 1.4}, {290.0, 40.0, 1.5}, {60.0, 15.0, 0.8}}) {
    const double a = azimuth * 3.14159265358979 / 180, e = elevation * 3.14159265358979 / 180;
    const Vec3d target{0, 0.25, 0};
    const Vec3d eye = target + distance * Vec3d{std::cos(e) * std::cos(a), std::sin(e), std::cos(e) * std::sin(a)};
    views.push_back(test::look_at(eye, target, 256, 256));
  }
  return views;
}

TEST(EvalAccuracyRegression, SpotWithNormals) {
  auto m = evaluate(sampled("spot.ply", true));
  // Measured 0.9898 (min 0.9880) on the evening of 2026-12-24 with the front's step (mask_rules.h,
  // front_depth_step); 0.9895 (min 0.9883) with the overhang walk of one radius, 0.9886 with two,
  // 0.9836 before the walk. 0.9900 (min 0.9884) with the angle widening held to the front's own
  // (2026-12-25, mask_rules.h, front_surface_cos).
  EXPECT_GT(m["ours"].f1, 0.987);
  EXPECT_GT(m["paper"].f1, 0.81);              // measured 0.8207 (recall 0.7131: one point per pixel)
  EXPECT_GT(m["paper"].pixel_precision, 0.97); // measured 0.9802
  EXPECT_GT(m["paper-cull-depth"].f1, 0.79);   // measured 0.8003
  // The window filter's job: displayed pixels that show the visible surface (0.9802 against 0.9099).
  EXPECT_GT(m["paper"].pixel_precision, m["paper-cull-depth"].pixel_precision);
  EXPECT_GT(m["ours"].f1, m["in-view"].f1);
}

TEST(EvalAccuracyRegression, BunnyWithNormals) {
  auto m = evaluate(sampled("bunny.ply", true));
  EXPECT_GT(m["ours"].f1, 0.968);              // measured 0.9725 with the widening held to the front's own; 0.9712 with the front's step (0.9720 before; 0.9704 with the two-radius walk)
  EXPECT_GT(m["paper"].f1, 0.815);             // measured 0.8247
  EXPECT_GT(m["paper"].pixel_precision, 0.95); // measured 0.9600
  EXPECT_GT(m["paper-cull-depth"].f1, 0.79);   // measured 0.8025
}

TEST(EvalAccuracyRegression, SpotWithoutNormals) {
  auto m = evaluate(sampled("spot.ply", false));
  EXPECT_GT(m["ours"].f1, 0.965);              // measured 0.9740 (2026-12-25, surface_rule.h's spacing term where the thickness is known; 0.9717, 0.9709, 0.9701, 0.9648 before), on estimated normals
  EXPECT_GT(m["paper"].f1, 0.715);             // measured 0.7279
  EXPECT_GT(m["paper-cull-depth"].f1, 0.58);   // measured 0.5899: without back-point removal
}

TEST(EvalAccuracyRegression, SpotOnAFloorWithoutNormals) {
  Case c;
  c.name = "spot-on-floor";
  const Mesh mesh = spot_on_a_floor();
  SampleSettings sample;
  sample.count = 30000;
  c.cloud = sample_mesh(mesh, sample);
  c.cloud.normals.clear();
  c.surface = c.cloud.positions;
  c.scene.emplace(mesh);
  c.views = low_views();
  auto m = evaluate(c);
  // Measured 0.9777 (min 0.9595) on the evening of 2026-12-24 (the front's step, the estimate's own
  // order); 0.9772 (min 0.9633) before, 0.9730 (min 0.9568) with the two-radius walk,
  // 0.9658 (min 0.9434) before it; in-view 0.6801. 0.9790 (min 0.9624) on 2026-12-25 (surface_rule.h's
  // spacing term where the thickness is known, the widening held to the front's own).
  EXPECT_GT(m["ours"].f1, 0.972);
  EXPECT_GT(m["ours"].min_f1, 0.95);
  EXPECT_GT(m["ours"].f1, m["in-view"].f1 + 0.1);
}

TEST(EvalAccuracyRegression, SimulatedLidarScanOfSpotOnAFloor) {
  Case c;
  c.name = "lidar-spot";
  c.scene.emplace(spot_on_a_floor());
  LidarScanSettings s;
  s.stations = {{-0.9, 0.6, 0.6}};
  s.azimuth_step_deg = 0.4;
  s.elevation_step_deg = 1.5;
  s.min_elevation_deg = -70;
  s.max_elevation_deg = 10;
  s.range_noise = 0.002;
  ScanPoints scan = simulate_lidar_scan(*c.scene, s);
  c.cloud = std::move(scan.cloud);
  c.surface = std::move(scan.surface);
  c.views = low_views();
  auto m = evaluate(c);
  // Measured 0.8229 (min 0.5170) on the evening of 2026-12-24 (the front's step, the estimate's own
  // order); 0.8241 (min 0.5237) before, 0.8258 (min 0.5207) with the two-radius walk,
  // 0.7888 (min 0.4907) before it: far from the target; in-view 0.7224. 0.8280 (min 0.5338)
  // on 2026-12-25 (the spacing term where the thickness is known, the widening held to the front's).
  EXPECT_GT(m["ours"].f1, 0.80);
  EXPECT_GT(m["ours"].f1, m["in-view"].f1);
}

TEST(EvalAccuracyRegression, BunnyWithHalfAPercentNoiseAndWithOutliers) {
  auto noisy = evaluate(sampled("bunny.ply", false, 0.005));
  // Measured 0.8956 (min 0.8675) on the evening of 2026-12-24 (the front's step, the estimate's own
  // order); 0.8893 (min 0.8637) before, 0.8918 (min 0.8721) with the two-radius walk,
  // 0.8727 (min 0.8313) before it; in-view 0.5219. With the typical thickness band of 8
  // (VisibilitySettings::typical_thickness_band) 0.8885 (min 0.8622); a band of 12 gave 0.8821;
  // the band grown where the points are denser than the pixels (kTypicalBandCrowding) 0.8860. On
  // 2026-12-25, with the spacing term where the thickness is known and the widening held to the
  // front's own (surface_rule.h, mask_rules.h): 0.8941 (min 0.8662).
  EXPECT_GT(noisy["ours"].f1, 0.883);
  EXPECT_GT(noisy["ours"].f1, noisy["in-view"].f1);
  auto outliers = evaluate(sampled("bunny.ply", false, 0, 0.01));
  // Measured on the evening of 2026-12-24: 0.9517 (min 0.9334). Before that day's front step and
  // the estimate's own order: 0.9449 (min 0.9332); 0.9432 with the two-radius walk. On 2026-12-23:
  // 0.9422 (min 0.9301) with isolated points flagged (normals_for_visibility.cpp)
  // and seen where their view's votes see them; 0.9371 flagged and always hidden; 0.9305 (min 0.9013)
  // before; 0.8997 (min 0.8354) before that; in-view 0.5254. On 2026-12-25 (the spacing term where
  // the thickness is known, the widening held to the front's own): 0.9515 (min 0.9325).
  EXPECT_GT(outliers["ours"].f1, 0.937);
  EXPECT_GT(outliers["ours"].f1, outliers["in-view"].f1);
}

TEST(EvalAccuracyRegression, RealRgbdFramesScoredAgainstTheirOwnDepth) {
  // Frames 0 and 4 fused (every 4th pixel), frame 2 scored against its measured depth.
  Case c;
  c.name = "real-rgbd";
  const std::string dir = test::data_path("open3d-rgbd");
  const Camera intrinsics = read_camera_json(dir + "/primesense.json");
  const std::vector<Camera> poses = read_trajectory_log(dir + "/trajectory.log", intrinsics);
  std::vector<DepthImage> images;
  for (int k : {0, 2, 4}) images.push_back(read_depth_png(dir + "/depth/0000" + std::to_string(k) + ".png", 0.001));
  const DepthImage fused[] = {images[0], images[2]};
  const Camera fused_poses[] = {poses[0], poses[4]};
  c.cloud = fuse_depth_images(fused, fused_poses, 4).cloud;
  c.views = {poses[2]};
  c.labels = {depth_image_labels(poses[2], images[1], c.cloud.positions, DepthNoiseModel{})};
  auto m = evaluate(c);
  // Measured on 2026-12-24: ours 0.989274 (precision 0.9837, recall 0.9949), in-view 0.988351;
  // 0.9894 with the two-radius walk, 0.988362 with one radius whatever the thickness (mask_rules.h,
  // kOverhangThinSpacings); before the splat-edge walk ours was 0.9728 (recall 0.9558), below
  // in-view. Ours beats the trivial baseline, but only just (issue 11 asks for a clear margin).
  // Later the same day: 0.989176 with the walk held to the cloud's median thickness, 0.989241
  // with the typical thickness band (VisibilitySettings::typical_thickness_band), which fell to
  // 0.9656 (recall 0.948) while the orientation votes used the band too. In the evening, with the
  // front's step and the estimate's own order: 0.989361 (precision 0.9832, recall 0.9956).
  std::printf("real-rgbd F1 to six places: ours %.6f, in-view %.6f\n", m["ours"].f1, m["in-view"].f1);
  EXPECT_GT(m["ours"].f1, 0.986);
  EXPECT_GT(m["ours"].f1, m["in-view"].f1);
  EXPECT_GT(m["ours"].precision, m["in-view"].precision);
}

}  // namespace
}  // namespace pointvis
