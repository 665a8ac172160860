// The fast path must give compute_visibility's mask exactly, on every kind of scene, for every
// thread count, and leave its scratch ready for the next view.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "pointvis/bench.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "pointvis/normals.h"
#include "pointvis/visibility.h"
#include "scenes.h"
#include "visibility/scratch.h"
#include "visibility/surface_rule.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::look_at;

void expect_scratch_clean(VisibilityScratch& scratch) {
  const detail::ScratchBuffers& s = detail::buffers(scratch);
  EXPECT_TRUE(std::all_of(s.keys.begin(), s.keys.end(), [](std::uint64_t k) { return k == ~std::uint64_t{0}; }));
  EXPECT_TRUE(std::all_of(s.front.begin(), s.front.end(), [](float d) { return d == std::numeric_limits<float>::infinity(); }));
  EXPECT_TRUE(std::all_of(s.hidden.begin(), s.hidden.end(), [](std::uint8_t h) { return h == 0; }));
  for (const detail::HugeArray<float>& f : s.thread_fronts)
    EXPECT_TRUE(std::all_of(f.begin(), f.end(), [](float d) { return d == std::numeric_limits<float>::infinity(); }));
}

// Runs both paths with 1 and 2 threads, each way of the window and splat passes, compares masks
// entry by entry and every count.
void expect_same_as_reference(const Camera& c, const PointsView& points, VisibilitySettings s, const std::string& what) {
  SCOPED_TRACE(what);
  const VisibilityResult ref = compute_visibility(c, points, s);
  using WinnerPass = VisibilitySettings::WinnerPass;
  using SplatPass = VisibilitySettings::SplatPass;
  struct Run {
    int threads;
    WinnerPass pass;
    SplatPass splat;
  };
  for (const Run run : {Run{1, WinnerPass::points, SplatPass::automatic}, Run{2, WinnerPass::points, SplatPass::thread_fronts},
                        Run{1, WinnerPass::pixels, SplatPass::automatic}, Run{2, WinnerPass::pixels, SplatPass::bands},
                        Run{2, WinnerPass::automatic, SplatPass::automatic}, Run{3, WinnerPass::automatic, SplatPass::thread_fronts}}) {
    SCOPED_TRACE("threads = " + std::to_string(run.threads) + ", winner pass " + std::to_string(static_cast<int>(run.pass)) +
                 ", splat pass " + std::to_string(static_cast<int>(run.splat)));
    s.threads = run.threads;
    s.winner_pass = run.pass;
    s.splat_pass = run.splat;
    VisibilityScratch scratch;
    std::vector<std::uint8_t> mask(points.size(), 7);
    const VisibilityStats st = compute_visible_mask(c, points, s, mask, scratch);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < mask.size(); ++i) differ += mask[i] != ref.visible[i];
    EXPECT_EQ(differ, 0u);
    EXPECT_EQ(st.points_in, ref.stats.points_in);
    EXPECT_EQ(st.outside_view, ref.stats.outside_view);
    EXPECT_EQ(st.back_points, ref.stats.back_points);
    EXPECT_EQ(st.depth_hidden, ref.stats.depth_hidden);
    EXPECT_EQ(st.window_hidden, ref.stats.window_hidden);
    EXPECT_EQ(st.surface_added, ref.stats.surface_added);
    EXPECT_EQ(st.surface_removed, ref.stats.surface_removed);
    EXPECT_EQ(st.visible, ref.stats.visible);
    expect_scratch_clean(scratch);
  }
}

void expect_same_in_every_mode(const Camera& c, const PointsView& points, const std::string& what) {
  VisibilitySettings s;
  s.mode = VisibilityMode::pixel;
  expect_same_as_reference(c, points, s, what + ", pixel");
  s.window.empty_pixels_as_zero = true;
  expect_same_as_reference(c, points, s, what + ", pixel, zero-initialised window");
  s.window.empty_pixels_as_zero = false;
  s.mode = VisibilityMode::surface;
  expect_same_as_reference(c, points, s, what + ", surface");
  s.window.empty_pixels_as_zero = true;
  expect_same_as_reference(c, points, s, what + ", surface, zero-initialised window");
  s.window.empty_pixels_as_zero = false;
  s.window.radius = 2;
  s.window.k = 8;
  expect_same_as_reference(c, points, s, what + ", surface, 5x5 window, k = 8");
  s.mode = VisibilityMode::pixel;
  expect_same_as_reference(c, points, s, what + ", pixel, 5x5 window, k = 8");
  s = test::pixel_mode();
  s.stages.window = false;
  expect_same_as_reference(c, points, s, what + ", pixel, cull + depth");
  s.stages.depth = false;
  expect_same_as_reference(c, points, s, what + ", pixel, cull only");
  s = {};
  s.mode = VisibilityMode::surface;
  s.stages.window = false;
  s.stages.back_points = false;
  expect_same_as_reference(c, points, s, what + ", surface, depth only");
  s = {};
  s.mode = VisibilityMode::surface;
  s.surface_tolerance = 0.01;
  expect_same_as_reference(c, points, s, what + ", surface, fixed tolerance");
}

TEST(VisibleMask, MatchesComputeVisibilityOnTheDragon) {
  const PointCloud dragon = read_point_cloud(test::data_path("dragon_res2.ply"));
  const Bounds bb = bounding_box(dragon.positions);
  const Vec3d centre = 0.5 * (to_double(bb.min) + to_double(bb.max));
  // A framing view, a close-up where the points are sparse on screen, and one from below.
  expect_same_in_every_mode(look_at(centre + Vec3d{0.05, 0.05, 0.25}, centre, 320, 256), view(dragon), "framing");
  expect_same_in_every_mode(look_at(centre + Vec3d{0.0, 0.02, 0.08}, centre, 400, 300), view(dragon), "close-up");
  expect_same_in_every_mode(look_at(centre + Vec3d{0.1, -0.2, -0.1}, centre, 200, 200), view(dragon), "below");
}

TEST(VisibleMask, MatchesComputeVisibilityOnSpheresPlanesAndOddCameras) {
  // Two spheres, one partly behind the other, plus a wall behind both.
  PointCloud scene = test::concat(test::random_sphere({0, 0, 0}, 1, 30000, 3), test::random_sphere({0.8f, 0.3f, -2}, 1, 30000, 4));
  scene = test::concat(scene, test::grid_plane(-4, 4, -4, 4, -4, 200, 200));
  expect_same_in_every_mode(look_at({0.3, 0.2, 5}, {0, 0, -1}, 256, 192), view(scene), "spheres, perspective");

  LookAt la;
  la.eye = {0.3, 0.2, 5};
  la.target = {0, 0, -1};
  la.width = 160;
  la.height = 120;
  la.ortho_height = 6;
  const Camera ortho = make_look_at_camera(la);
  expect_same_in_every_mode(ortho, view(scene), "spheres, orthographic");

  Camera distorted = look_at({0.3, 0.2, 5}, {0, 0, -1}, 200, 150);
  distorted.distortion = {0.1, -0.02, 0.0, 0.001, -0.002};
  expect_same_in_every_mode(distorted, view(scene), "spheres, distorted lens");

  // Without normals: stage 1 is skipped by both.
  PointCloud bare = scene;
  bare.normals.clear();
  expect_same_in_every_mode(look_at({0.3, 0.2, 5}, {0, 0, -1}, 256, 192), view(bare), "spheres, no normals");

  // Exact duplicates: equal depths in one pixel go to the lower index in both paths.
  PointCloud twice = test::concat(scene, scene);
  expect_same_in_every_mode(look_at({0.3, 0.2, 5}, {0, 0, -1}, 128, 128), view(twice), "duplicated points");

  // The camera inside the cloud: points behind it and beside the image are culled.
  expect_same_in_every_mode(look_at({0, 0, 0.2}, {0, 0, -4}, 128, 96, 90), view(scene), "camera inside");
}

TEST(VisibleMask, MatchesComputeVisibilityWithEstimatedNormalsThicknessAndSpacing) {
  // Normals estimated but not yet turned for a view (each patch's sign a guess, so back points of
  // every kind), with the cloud's thickness and spacing: the settings the pipeline gives estimated
  // normals, under which surface mode also splats the back points (surface_rule.h,
  // splats_back_points) and walks past splat edges (mask_rules.h).
  PointCloud scene = test::concat(test::random_sphere({0, 0, 0}, 1, 20000, 3), test::random_sphere({0.8f, 0.3f, -2}, 1, 20000, 4));
  scene = test::concat(scene, test::grid_plane(-4, 4, -4, 4, -4, 150, 150));
  add_position_noise(scene.positions, 0.01, 5);
  const CloudNormals normals = estimate_cloud_normals(scene.positions);
  scene.normals = normals.normals;  // consistent within each patch, each patch's sign a guess
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  s.point_thickness = normals.thickness;
  s.point_spacings = normals.spacing;
  ASSERT_TRUE(splats_back_points(s, true));
  for (const Camera& c : {look_at({0.3, 0.2, 5}, {0, 0, -1}, 256, 192), look_at({2.5, 1.0, 1.5}, {0, 0, -1}, 200, 160)})
    expect_same_as_reference(c, view(scene), s, "estimated normals, thickness and spacing");
  s.surface_tolerance = 0.02;
  expect_same_as_reference(look_at({0.3, 0.2, 5}, {0, 0, -1}, 256, 192), view(scene), s, "estimated normals, fixed tolerance");
}

TEST(VisibleMask, SeesTheFrontOfASphereAndNothingBehindIt) {
  const PointCloud s = test::random_sphere({0, 0, 0}, 1, 100000, 9);
  const Camera c = look_at({0, 0, 4}, {0, 0, 0}, 256, 256);
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  VisibilityScratch scratch;
  std::vector<std::uint8_t> mask(s.size());
  compute_visible_mask(c, view(s), settings, mask, scratch);
  std::size_t front = 0, front_seen = 0, back_seen = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const float cosine = dot(normalize(Vec3f{0, 0, 4} - s.positions[i]), s.normals[i]);
    if (cosine > 0.3f) {
      ++front;
      front_seen += mask[i];
    }
    if (cosine < 0) back_seen += mask[i];
  }
  EXPECT_EQ(back_seen, 0u);
  EXPECT_GT(static_cast<double>(front_seen), 0.99 * static_cast<double>(front));
}

TEST(VisibleMask, ScratchHoldsWhatBytesNeededSays) {
  // Surface mode with normals: on one thread pass 1 splats into the one front image; on several,
  // into a front image per thread while those take no more than 32 MiB here (8 of 4 MiB at
  // 1024^2), past that by bands, which hold image coordinates and slopes per point instead.
  const PointCloud sphere = test::random_sphere({0, 0, 0}, 1, 20000, 6);
  const Camera c = look_at({0, 0, 4}, {0, 0, 0}, 1024, 1024);
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  for (const int threads : {1, 2, 9, 10}) {
    SCOPED_TRACE("threads = " + std::to_string(threads));
    s.threads = threads;
    VisibilityScratch scratch;
    std::vector<std::uint8_t> mask(sphere.size());
    compute_visible_mask(c, view(sphere), s, mask, scratch);
    const detail::ScratchBuffers& b = detail::buffers(scratch);
    std::size_t held = b.keys.bytes_held() + b.front.bytes_held() + b.hidden.bytes_held() + b.pixel.bytes_held() +
                       b.depth.bytes_held() + b.u.bytes_held() + b.v.bytes_held() + b.gu.bytes_held() + b.gv.bytes_held();
    for (const detail::HugeArray<float>& f : b.thread_fronts) held += f.bytes_held();
    EXPECT_EQ(held, VisibilityScratch::bytes_needed(1024, 1024, sphere.size(), s.mode, threads));
    EXPECT_EQ(b.thread_fronts.size(), threads == 10 ? 0u : static_cast<std::size_t>(threads - 1));
    EXPECT_EQ(b.gu.size(), threads == 10 ? sphere.size() : 0u);
    expect_scratch_clean(scratch);
  }
}

TEST(VisibleMask, OneScratchServesManyViewsAndImageSizes) {
  const PointCloud s = test::concat(test::random_sphere({0, 0, 0}, 1, 40000, 5), test::grid_plane(-3, 3, -3, 3, -3, 120, 120));
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  settings.threads = 2;
  VisibilityScratch shared;
  for (int k = 0; k < 6; ++k) {
    const double a = 0.5 * k;
    const int size = k % 2 ? 96 : 160;
    const Camera c = look_at({4 * std::sin(a), 0.5, 4 * std::cos(a)}, {0, 0, 0}, size, size);
    std::vector<std::uint8_t> reused(s.size()), fresh(s.size());
    VisibilityScratch own;
    compute_visible_mask(c, view(s), settings, reused, shared);
    compute_visible_mask(c, view(s), settings, fresh, own);
    EXPECT_EQ(reused, fresh) << "view " << k;
    expect_scratch_clean(shared);
  }
}

TEST(VisibleMask, SpatialOrderIsAPermutationAndKeepsTheAnswer) {
  const PointCloud s = test::concat(test::random_sphere({0, 0, 0}, 1, 50000, 11), test::random_sphere({1, 0, -2}, 1, 20000, 12));
  const std::vector<std::uint32_t> order = spatial_order(s.positions);
  ASSERT_EQ(order.size(), s.size());
  std::vector<std::uint8_t> seen(s.size(), 0);
  for (std::uint32_t i : order) {
    ASSERT_LT(i, s.size());
    EXPECT_EQ(seen[i], 0) << "index " << i << " twice";
    seen[i] = 1;
  }
  // Neighbours in the new order are close in space: the mean step is a small fraction of the
  // mean distance between random pairs.
  double step = 0, random_pair = 0;
  for (std::size_t j = 1; j < order.size(); ++j) {
    step += length(s.positions[order[j]] - s.positions[order[j - 1]]);
    random_pair += length(s.positions[j] - s.positions[j - 1]);
  }
  EXPECT_LT(step, 0.1 * random_pair);

  const PointCloud sorted = reorder_points(s, order);
  ASSERT_EQ(sorted.size(), s.size());
  for (std::size_t j = 0; j < order.size(); j += 997) {
    EXPECT_EQ(sorted.positions[j], s.positions[order[j]]);
    EXPECT_EQ(sorted.normals[j], s.normals[order[j]]);
  }
  // Same spacing given to both, so the answer must not depend on the order (no exact ties here).
  VisibilitySettings settings;
  settings.mode = VisibilityMode::surface;
  settings.point_spacing = estimate_point_spacing(s.positions);
  const Camera c = look_at({0.5, 0.5, 4}, {0, 0, -1}, 200, 200);
  VisibilityScratch scratch;
  std::vector<std::uint8_t> original(s.size()), reordered(s.size());
  compute_visible_mask(c, view(s), settings, original, scratch);
  compute_visible_mask(c, view(sorted), settings, reordered, scratch);
  std::size_t differ = 0;
  for (std::size_t j = 0; j < order.size(); ++j) differ += reordered[j] != original[order[j]];
  EXPECT_EQ(differ, 0u);
}

TEST(VisibleMask, BadArgumentsAreRefused) {
  const PointCloud s = test::random_sphere({0, 0, 0}, 1, 100, 1);
  const Camera c = look_at({0, 0, 4}, {0, 0, 0}, 32, 32);
  VisibilityScratch scratch;
  std::vector<std::uint8_t> mask(s.size() - 1);
  EXPECT_THROW(compute_visible_mask(c, view(s), test::pixel_mode(), mask, scratch), Error);
  mask.resize(s.size());
  VisibilitySettings bad = test::pixel_mode();
  bad.threads = -1;
  EXPECT_THROW(compute_visible_mask(c, view(s), bad, mask, scratch), Error);
  bad = test::pixel_mode();
  bad.point_spacing = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(compute_visible_mask(c, view(s), bad, mask, scratch), Error);
  bad = test::pixel_mode();
  bad.window.k = 0;
  EXPECT_THROW(compute_visible_mask(c, view(s), bad, mask, scratch), Error);
  std::vector<std::uint32_t> not_a_permutation = {0, 1, 500};
  PointCloud three;
  three.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(reorder_points(three, not_a_permutation), Error);
  // An empty cloud is a valid, empty answer.
  std::vector<std::uint8_t> none;
  const VisibilityStats st = compute_visible_mask(c, PointsView{}, test::pixel_mode(), none, scratch);
  EXPECT_EQ(st.visible, 0u);
}

}  // namespace
}  // namespace pointvis
