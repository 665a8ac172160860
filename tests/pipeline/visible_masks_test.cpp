// compute_visible_masks: every view's mask equals compute_visibility's on the input points, in input
// order, whatever the order, concurrency and thread count; view counts are the sums of the masks;
// a failing view is recorded with the views it cost; the memory budget limits concurrency and says so.
#include "pointvis/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <mutex>
#include <random>
#include <set>
#include <stdexcept>

#include "pointvis/eval.h"
#include "test_support.h"

namespace pointvis {
namespace {

// A sphere in front of a plane (so some views see points through nothing, some hidden behind the
// sphere), seen from six directions, points shuffled so that input order is not spatial order.
struct Scene {
  PointCloud cloud;
  std::vector<Camera> cameras;
};

Scene make_scene() {
  Scene s;
  s.cloud = test::concat(test::random_sphere({0, 0, 0}, 1, 3000, 7), test::grid_plane(-2, 2, -2, 2, -1.5f, 60, 60));
  // Interleave the two parts, so the input order jumps between them.
  std::vector<std::uint32_t> order(s.cloud.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>((i * 7919) % order.size());
  s.cloud = reorder_points(s.cloud, order);
  for (const Vec3d eye : {Vec3d{0, 0, 4}, Vec3d{3, 1, 2}, Vec3d{-2, -2, 3}, Vec3d{0.5, 3, 1}, Vec3d{0, 0, 2.2},
                          Vec3d{-3, 0.5, 0.5}})
    s.cameras.push_back(test::look_at(eye, {0, 0, -0.5}, 96, 80));
  return s;
}

std::vector<std::vector<std::uint8_t>> reference_masks(const Scene& s, const VisibilitySettings& settings) {
  VisibilitySettings single = settings;
  if (single.mode == VisibilityMode::surface && single.point_spacing == 0)
    single.point_spacing = estimate_point_spacing(s.cloud.positions);
  std::vector<std::vector<std::uint8_t>> masks;
  for (const Camera& c : s.cameras) masks.push_back(compute_visibility(c, view(s.cloud), single).visible);
  return masks;
}

TEST(ComputeVisibleMasks, MasksEqualComputeVisibilityInInputOrderForEveryConcurrency) {
  const Scene s = make_scene();
  for (VisibilityMode mode : {VisibilityMode::pixel, VisibilityMode::surface}) {
    VisibleMasksSettings settings;
    settings.visibility.mode = mode;
    settings.count_views = true;
    const auto reference = reference_masks(s, settings.visibility);
    std::vector<std::uint32_t> expected_count(s.cloud.size(), 0);
    for (const auto& m : reference)
      for (std::size_t i = 0; i < m.size(); ++i) expected_count[i] += m[i];
    for (auto [threads, concurrent, order] : {std::tuple{1, 0, PointOrder::automatic}, std::tuple{4, 0, PointOrder::automatic},
                                              std::tuple{4, 1, PointOrder::spatial}, std::tuple{3, 2, PointOrder::input}}) {
      SCOPED_TRACE("mode " + std::to_string(static_cast<int>(mode)) + ", threads " + std::to_string(threads) +
                   ", concurrent " + std::to_string(concurrent) + ", order " + std::to_string(static_cast<int>(order)));
      settings.visibility.threads = threads;
      settings.max_concurrent_views = concurrent;
      settings.order = order;
      std::mutex m;
      std::vector<std::vector<std::uint8_t>> got(s.cameras.size());
      std::set<std::size_t> called;
      const VisibleMasksResult r = compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
        std::lock_guard lock(m);
        EXPECT_TRUE(called.insert(v.index).second) << "view " << v.index << " handed back twice";
        got[v.index].assign(v.visible.begin(), v.visible.end());
        EXPECT_EQ(v.full, nullptr);
      });
      ASSERT_TRUE(r.complete());
      EXPECT_EQ(r.views_done(), s.cameras.size());
      for (std::size_t k = 0; k < s.cameras.size(); ++k) {
        ASSERT_EQ(got[k].size(), s.cloud.size());
        std::size_t differ = 0, visible = 0;
        for (std::size_t i = 0; i < got[k].size(); ++i) {
          differ += got[k][i] != reference[k][i];
          visible += got[k][i];
        }
        EXPECT_EQ(differ, 0u) << "view " << k;
        EXPECT_EQ(r.stats[k].visible, visible) << "view " << k;
        EXPECT_GT(visible, 100u) << "view " << k;
      }
      EXPECT_EQ(r.view_count, expected_count);
      EXPECT_TRUE(r.warnings.empty());
      if (concurrent == 1 || threads == 1) {
        EXPECT_EQ(r.concurrent_views, 1);
      }
      if (concurrent == 0 && threads == 4) {
        EXPECT_EQ(r.concurrent_views, 4);
        EXPECT_EQ(r.threads_per_view, 1);
      }
    }
  }
}

TEST(ComputeVisibleMasks, FullResultsAreComputeVisibilitysAndTheScratchIsReused) {
  const Scene s = make_scene();
  VisibleMasksSettings settings;
  settings.visibility.mode = VisibilityMode::pixel;
  settings.visibility.gaps = GapMode::fill;
  settings.full_results = true;
  const auto reference = reference_masks(s, settings.visibility);
  std::size_t inserted = 0;
  const VisibleMasksResult r = compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
    ASSERT_NE(v.full, nullptr);
    EXPECT_EQ(v.full->visible, reference[v.index]);
    EXPECT_EQ(std::vector<std::uint8_t>(v.visible.begin(), v.visible.end()), reference[v.index]);
    inserted += v.full->inserted.positions.size();
  });
  EXPECT_TRUE(r.complete());
  EXPECT_GT(inserted, 0u);
  settings.order = PointOrder::spatial;
  test::expect_error(ErrorKind::bad_argument, [&] { compute_visible_masks(view(s.cloud), s.cameras, settings, {}); });

  // A caller's scratch, reused over calls, gives the same masks as a fresh one.
  VisibleMasksSettings fast;
  fast.visibility.mode = VisibilityMode::surface;
  fast.visibility.threads = 2;
  std::vector<VisibilityScratch> scratch(2);
  for (int round = 0; round < 2; ++round) {
    const auto want = reference_masks(s, fast.visibility);
    const VisibleMasksResult again = compute_visible_masks(
        view(s.cloud), s.cameras, fast,
        [&](const VisibleView& v) { EXPECT_EQ(std::vector<std::uint8_t>(v.visible.begin(), v.visible.end()), want[v.index]); },
        scratch);
    EXPECT_TRUE(again.complete());
    EXPECT_EQ(again.concurrent_views, 2);
  }
  EXPECT_GT(scratch[0].bytes_held(), 0u);
}

TEST(ComputeVisibleMasks, AFailingViewIsRecordedWithTheViewsItCost) {
  const Scene s = make_scene();
  VisibleMasksSettings settings;
  settings.visibility = test::pixel_mode();
  settings.max_concurrent_views = 1;  // views in order, so which ones did not run is known
  settings.count_views = true;
  std::vector<std::size_t> seen;
  const VisibleMasksResult r = compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
    seen.push_back(v.index);
    if (v.index == 2) throw_write_failed("view_0002.bits", "No space left on device");
  });
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2}));
  ASSERT_EQ(r.status.size(), s.cameras.size());
  EXPECT_EQ(r.status[0], ViewStatus::done);
  EXPECT_EQ(r.status[1], ViewStatus::done);
  EXPECT_EQ(r.status[2], ViewStatus::failed);
  for (std::size_t k = 3; k < s.cameras.size(); ++k) EXPECT_EQ(r.status[k], ViewStatus::not_run) << k;
  EXPECT_FALSE(r.complete());
  EXPECT_EQ(r.views_done(), 2u);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.failures[0].view, 2u);
  EXPECT_NE(r.failures[0].message.find("No space left"), std::string::npos) << r.failures[0].message;
  const Error e = test::expect_error(ErrorKind::write_failed, [&] { r.rethrow_if_failed(); });
  EXPECT_NE(std::string(e.what()).find("view_0002.bits"), std::string::npos);

  // Concurrently, every view is either done, failed or not run, and the failure is recorded.
  settings.max_concurrent_views = 0;
  settings.visibility.threads = 3;
  std::atomic<int> calls{0};
  const VisibleMasksResult c = compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
    ++calls;
    if (v.index == 0) throw std::runtime_error("boom");
  });
  EXPECT_FALSE(c.complete());
  ASSERT_EQ(c.failures.size(), 1u);
  EXPECT_EQ(c.failures[0].view, 0u);
  EXPECT_EQ(c.failures[0].message, "boom");
  EXPECT_EQ(static_cast<int>(c.views_done()) + 1, calls.load());
}

TEST(ComputeVisibleMasks, TheMemoryBudgetLimitsViewsAtOnceAndSaysSo) {
  const Scene s = make_scene();
  VisibleMasksSettings settings;
  settings.visibility = test::pixel_mode();
  settings.visibility.threads = 4;
  const std::uint64_t per_view =
      visible_masks_bytes_per_view(96, 80, s.cloud.size(), settings.visibility.mode, settings.count_views);
  EXPECT_EQ(per_view, VisibilityScratch::bytes_needed(96, 80, s.cloud.size(), settings.visibility.mode) + 2 * s.cloud.size());
  settings.memory_budget = 2 * per_view + per_view / 2;  // room for two views
  const VisibleMasksResult r = compute_visible_masks(view(s.cloud), s.cameras, settings, {});
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.concurrent_views, 2);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("memory budget"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("2 at a time instead of 4"), std::string::npos) << r.warnings[0];
  // Less than one view's worth still runs one view.
  settings.memory_budget = 1;
  const VisibleMasksResult one = compute_visible_masks(view(s.cloud), s.cameras, settings, {});
  EXPECT_TRUE(one.complete());
  EXPECT_EQ(one.concurrent_views, 1);
  EXPECT_GT(default_memory_budget(), 0u);
}

TEST(ComputeVisibleMasks, NormalsAreEstimatedOnceUnlessDeclinedAndDecliningIsNotWarnedAbout) {
  Scene s = make_scene();
  s.cloud.normals.clear();
  VisibleMasksSettings settings;
  settings.visibility.mode = VisibilityMode::pixel;
  std::size_t back_points = 0;
  VisibleMasksResult r = compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
    EXPECT_TRUE(v.points.has_normals());
    back_points += v.stats.back_points;
  });
  EXPECT_TRUE(r.normals_estimated);
  EXPECT_GT(back_points, 0u);
  EXPECT_TRUE(r.warnings.empty());

  settings.estimate_missing_normals = false;
  back_points = 0;
  r = compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
    EXPECT_FALSE(v.points.has_normals());
    back_points += v.stats.back_points;
  });
  EXPECT_FALSE(r.normals_estimated);
  EXPECT_EQ(back_points, 0u);
  EXPECT_TRUE(r.warnings.empty());  // the stage is skipped as asked

  // compute_visibility's own warning where the stage cannot run although asked for: the same text.
  const VisibilityResult single = compute_visibility(s.cameras[0], view(s.cloud), settings.visibility);
  EXPECT_EQ(visibility_warnings(view(s.cloud), settings.visibility), single.warnings);
  ASSERT_EQ(single.warnings.size(), 1u);
}

// Issue 11: with estimated normals a view's mask must not depend on the other views of the batch
// (the orientation votes of each view are its own), in surface and pixel mode, with the points
// reordered for the batch and in input order alone.
TEST(ComputeVisibleMasks, WithEstimatedNormalsEachViewsMaskIsItsOwnWhateverTheBatch) {
  Scene s = make_scene();
  s.cloud.normals.clear();
  for (const VisibilityMode mode : {VisibilityMode::surface, VisibilityMode::pixel}) {
    VisibleMasksSettings settings;
    settings.visibility.mode = mode;
    std::vector<std::vector<std::uint8_t>> batch(s.cameras.size());
    compute_visible_masks(view(s.cloud), s.cameras, settings, [&](const VisibleView& v) {
      batch[v.index].assign(v.visible.begin(), v.visible.end());
    }).rethrow_if_failed();
    for (std::size_t k = 0; k < s.cameras.size(); ++k) {
      std::vector<std::uint8_t> alone;
      compute_visible_masks(view(s.cloud), {&s.cameras[k], 1}, settings, [&](const VisibleView& v) {
        alone.assign(v.visible.begin(), v.visible.end());
      }).rethrow_if_failed();
      EXPECT_EQ(alone, batch[k]) << "view " << k << (mode == VisibilityMode::surface ? " surface" : " pixel");
    }
  }
}

// An estimate made before (the viewer keeps one for its live views) gives every view the mask a
// fresh estimate gives, with the points reordered and in input order; one for another cloud size
// is refused.
TEST(ComputeVisibleMasks, AnEstimateMadeBeforeGivesTheMasksOfAFreshOne) {
  Scene s = make_scene();
  s.cloud.normals.clear();
  VisibleMasksSettings settings;
  const CloudNormals estimate = estimate_cloud_normals(s.cloud.positions, settings.normals);
  auto masks_of = [&](std::span<const Camera> cameras, const CloudNormals* before) {
    VisibleMasksSettings with = settings;
    with.normals_estimate = before;
    std::vector<std::vector<std::uint8_t>> out(cameras.size());
    const VisibleMasksResult r = compute_visible_masks(view(s.cloud), cameras, with, [&](const VisibleView& v) {
      out[v.index].assign(v.visible.begin(), v.visible.end());
    });
    r.rethrow_if_failed();
    EXPECT_TRUE(r.normals_estimated);
    return out;
  };
  EXPECT_EQ(masks_of(s.cameras, &estimate), masks_of(s.cameras, nullptr));
  EXPECT_EQ(masks_of({&s.cameras[1], 1}, &estimate), masks_of({&s.cameras[1], 1}, nullptr));
  std::size_t visible = 0;
  const std::vector<std::vector<std::uint8_t>> one = masks_of({&s.cameras[1], 1}, &estimate);
  for (std::uint8_t v : one[0]) visible += v;
  EXPECT_GT(visible, 0u);

  PointCloud fewer = s.cloud;
  fewer.positions.pop_back();
  VisibleMasksSettings wrong = settings;
  wrong.normals_estimate = &estimate;
  EXPECT_THROW(compute_visible_masks(view(fewer), s.cameras, wrong, {}), Error);
}

TEST(ComputeVisibleMasks, BadCamerasAndSettingsThrowBeforeAnyView) {
  Scene s = make_scene();
  s.cameras[3].width = 0;
  int calls = 0;
  VisibleMasksSettings pixel;
  pixel.visibility = test::pixel_mode();
  const Error e = test::expect_error(ErrorKind::bad_argument, [&] {
    compute_visible_masks(view(s.cloud), s.cameras, pixel, [&](const VisibleView&) { ++calls; });
  });
  EXPECT_NE(std::string(e.what()).find("camera 3"), std::string::npos) << e.what();
  EXPECT_EQ(calls, 0);
  s.cameras[3] = s.cameras[0];
  VisibleMasksSettings bad = pixel;
  bad.visibility.window.k = 0;
  test::expect_error(ErrorKind::bad_argument, [&] { compute_visible_masks(view(s.cloud), s.cameras, bad, {}); });
  PointCloud wrong = s.cloud;
  wrong.normals.pop_back();
  test::expect_error(ErrorKind::bad_input, [&] { compute_visible_masks(view(wrong), s.cameras, pixel, {}); });
  // No cameras: nothing runs; an empty cloud: every view runs on no points.
  EXPECT_TRUE(compute_visible_masks(view(s.cloud), {}, pixel, {}).status.empty());
  const VisibleMasksResult empty = compute_visible_masks(PointsView{}, s.cameras, pixel, [&](const VisibleView& v) {
    EXPECT_TRUE(v.visible.empty());
  });
  EXPECT_TRUE(empty.complete());
}

// The steps a front end draws progress lines from: only those that run, in order, each rising from
// its start to its total, the views counted as they end (done or failed), never two calls at once.
struct StepRecord {
  std::string step;
  std::size_t done, total;
};

std::vector<StepRecord> record_steps(const PointsView& points, std::span<const Camera> cameras,
                                     VisibleMasksSettings settings, const VisibleViewCallback& on_view = {}) {
  std::vector<StepRecord> steps;
  std::atomic<int> inside{0};
  settings.progress = [&](std::string_view step, std::size_t done, std::size_t total) {
    EXPECT_EQ(inside.fetch_add(1), 0) << "two progress calls at once";
    steps.push_back({std::string(step), done, total});
    inside.fetch_sub(1);
  };
  compute_visible_masks(points, cameras, settings, on_view);
  return steps;
}

// The steps' names in order of first appearance, each checked to rise to its total.
std::vector<std::string> step_names(const std::vector<StepRecord>& steps) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const StepRecord& r = steps[i];
    if (names.empty() || names.back() != r.step) {
      EXPECT_TRUE(std::find(names.begin(), names.end(), r.step) == names.end()) << r.step << " reported twice";
      names.push_back(r.step);
    } else {
      EXPECT_GE(r.done, steps[i - 1].done) << r.step;
      EXPECT_EQ(r.total, steps[i - 1].total) << r.step;
    }
    EXPECT_LE(r.done, r.total) << r.step;
    const bool last = i + 1 == steps.size() || steps[i + 1].step != r.step;
    if (last) {
      EXPECT_EQ(r.done, r.total) << r.step << " ends short of its total";
    }
  }
  return names;
}

TEST(ComputeVisibleMasks, ProgressReportsEachStepThatRunsInOrderUpToItsTotal) {
  Scene s = make_scene();
  const std::size_t n = s.cloud.size(), views = s.cameras.size();
  VisibleMasksSettings settings;
  settings.visibility.threads = 3;

  // Normals estimated, surface mode, several views: every step.
  PointCloud bare = s.cloud;
  bare.normals.clear();
  settings.visibility.mode = VisibilityMode::surface;
  std::vector<StepRecord> steps = record_steps(view(bare), s.cameras, settings);
  EXPECT_EQ(step_names(steps), (std::vector<std::string>{"normals", "spacing", "order", "views"}));
  const auto count_of = [&](const std::string& name) {
    return std::count_if(steps.begin(), steps.end(), [&](const StepRecord& r) { return r.step == name; });
  };
  EXPECT_GT(count_of("normals"), 1) << "the estimate reports as it goes, not only at its end";
  for (const StepRecord& r : steps) {
    if (r.step == "spacing" || r.step == "order") {
      EXPECT_EQ(r.total, n) << r.step;
    }
    if (r.step == "views") {
      EXPECT_EQ(r.total, views);
    }
  }
  EXPECT_EQ(count_of("views"), static_cast<std::ptrdiff_t>(views) + 1) << "0 of them, then one more per view";

  // The cloud's own normals, pixel mode, one view: neither estimate, spacing nor order runs.
  settings.visibility.mode = VisibilityMode::pixel;
  steps = record_steps(view(s.cloud), {&s.cameras[0], 1}, settings);
  EXPECT_EQ(step_names(steps), (std::vector<std::string>{"views"}));

  // A cloud with normals in surface mode, noisy along them (a sphere): by about a spacing, the
  // estimate's sample finds the noise within what its neighbourhoods average out, and the "noise"
  // step ends there, at its total; by 4 spacings the estimate runs whole, and the spacing is
  // estimated again on the moved points. Evenly sampled: no spacing per point ("spacings").
  settings.visibility.mode = VisibilityMode::surface;
  settings.max_concurrent_views = 0;
  const PointCloud ball = test::random_sphere({0, 0, 0}, 1, 20000, 3);
  const double spacing = estimate_point_spacing(ball.positions);
  for (const double noise : {1.0, 4.0}) {
    SCOPED_TRACE(noise);
    PointCloud noisy = ball;
    std::mt19937_64 random(4);
    std::normal_distribution<double> offset(0, noise * spacing);
    for (std::size_t i = 0; i < noisy.size(); ++i)
      noisy.positions[i] = to_float(to_double(noisy.positions[i]) + offset(random) * to_double(noisy.normals[i]));
    // A point without a position: the estimate counts the others, to the end of its step.
    noisy.positions.push_back({std::numeric_limits<float>::quiet_NaN(), 0, 0});
    noisy.normals.push_back({0, 0, 1});
    const Camera camera = test::look_at({0.5, 0.8, 3.2}, {0, 0, 0}, 128, 128);
    steps = record_steps(view(noisy), {&camera, 1}, settings);
    const std::vector<std::string> slight{"noise", "views"}, measured{"noise", "spacing", "views"};
    EXPECT_EQ(step_names(steps), noise < 2 ? slight : measured);
    // Without its normals the estimate rises to its total too (step_names checks), the noisy
    // cloud's made twice (its sample, then its moved points).
    PointCloud unoriented = noisy;
    unoriented.normals.clear();
    steps = record_steps(view(unoriented), {&camera, 1}, settings);
    EXPECT_EQ(step_names(steps), (std::vector<std::string>{"normals", "spacing", "views"}));
  }

  // A failing view counts as ended; views never started are not counted.
  settings.max_concurrent_views = 1;
  steps = record_steps(view(s.cloud), s.cameras, settings, [](const VisibleView& v) {
    if (v.index == 1) throw std::runtime_error("disk full");
  });
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.back().step, "views");
  EXPECT_EQ(steps.back().done, 2u) << "views 0 and 1 ended, the others never started";
}

}  // namespace
}  // namespace pointvis
