// Many views of one cloud (pipeline.h, compute_visible_masks): normals, spacing and order once,
// then the views, several at once, each worker with its own scratch and masks.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <new>
#include <optional>

#if defined(__unix__)
#include <unistd.h>
#endif

#include "core/gather.h"
#include "core/huge_array.h"
#include "core/elapsed_ms.h"
#include "normals/normal_field.h"
#include "pointvis/error.h"
#include "pipeline/given_cloud.h"
#include "pipeline/neighbour_majority.h"
#include "pointvis/pipeline.h"
#include "core/parallel_for.h"
#include "visibility/surface_rule.h"
#include "visibility/window_extrema.h"

namespace pointvis {
namespace {

using Clock = std::chrono::steady_clock;

std::string mebibytes(std::uint64_t bytes) {
  char text[32];
  const double mib = static_cast<double>(bytes) / (1024.0 * 1024.0);
  std::snprintf(text, sizeof text, mib < 10 ? "%.1f MiB" : "%.0f MiB", mib);
  return text;
}

// What one concurrent view holds besides its scratch: its masks and view counts.
struct Worker {
  VisibilityScratch own_scratch;
  VisibilityScratch* scratch = &own_scratch;
  // Written whole by each view (the pass, the reordering), so never cleared; HugeArray for the
  // page faults a fresh 1 MB vector costs per million points (huge_array.h).
  detail::HugeArray<std::uint8_t> mask;        // in the order the views run in
  detail::HugeArray<std::uint8_t> mask_input;  // in input order (spatial order only)
  std::vector<std::uint32_t> count;        // in the order the views run in (count_views only)
  std::vector<Vec3f> normals;              // this view's turned estimate, input order (per-view turning)
  std::vector<Vec3f> run_normals;          // the same in the order the views run in (spatial order only)
  std::vector<std::uint8_t> seen_isolated; // this view's isolated points seen by its votes, input order
  std::vector<std::uint8_t> in_view;       // this view's points in its image, input order (neighbour majority)
  std::atomic<bool> busy{false};
};

// compute_visibility's working memory per view beyond the fast path's, roughly: the depth
// buffer, the pixel masks and the per-point result arrays.
std::uint64_t full_result_bytes(int width, int height, std::size_t points) {
  const auto pixels = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
  return pixels * 24 + static_cast<std::uint64_t>(points) * 8;
}

void check_inputs(const PointsView& points, std::span<const Camera> cameras, const VisibleMasksSettings& s) {
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    try {
      validate_camera(cameras[k]);
    } catch (const Error& e) {
      ErrorLocation where = e.where();
      where.element = static_cast<std::int64_t>(k);
      where.element_name = "camera";
      throw Error(e.kind(), where, e.message());
    }
  }
  if (!cameras.empty()) check_visibility_inputs(cameras[0], points, s.visibility);
  if (s.visibility.stages.window) {
    check_window_settings(s.visibility.window);
    if (s.visibility.mode == VisibilityMode::surface) check_fill_settings(s.visibility.fill);
  }
  if (s.full_results && s.order == PointOrder::spatial)
    throw_bad_argument("full_results hands back compute_visibility's result in input order; it needs "
                       "PointOrder::input or automatic, not spatial");
  if (s.max_concurrent_views < 0)
    throw_bad_argument("max_concurrent_views = " + std::to_string(s.max_concurrent_views) +
                       "; expected 0 (as many as fit) or a positive count");
}

void report(const VisibleMasksSettings& s, std::string_view step, std::size_t done, std::size_t total) {
  if (s.progress) s.progress(step, done, total);
}

}  // namespace

std::uint64_t default_memory_budget() {
  constexpr std::uint64_t kFallback = std::uint64_t{4} << 30;
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGE_SIZE)
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) / 2;
#endif
  return kFallback;
}

std::uint64_t visible_masks_bytes_per_view(int width, int height, std::size_t points, VisibilityMode mode,
                                           bool count_views, int threads) {
  return VisibilityScratch::bytes_needed(width, height, points, mode, threads) + 2 * static_cast<std::uint64_t>(points) +
         (count_views ? sizeof(std::uint32_t) * static_cast<std::uint64_t>(points) : 0);
}

std::size_t VisibleMasksResult::views_done() const {
  return static_cast<std::size_t>(std::count(status.begin(), status.end(), ViewStatus::done));
}

void VisibleMasksResult::rethrow_if_failed() const {
  if (first_failure) std::rethrow_exception(first_failure);
}

VisibleMasksResult compute_visible_masks(const PointsView& input, std::span<const Camera> cameras,
                                         const VisibleMasksSettings& settings, const VisibleViewCallback& on_view,
                                         std::span<VisibilityScratch> scratch) {
  const auto t0 = Clock::now();
  check_inputs(input, cameras, settings);
  VisibleMasksResult r;
  const std::size_t views = cameras.size(), n = input.size();
  r.status.assign(views, ViewStatus::not_run);
  r.stats.assign(views, VisibilityStats{});
  if (views == 0) return r;

  // 0. The cameras are in world coordinates; every pass works relative to the cloud's origin.
  std::vector<Camera> local_cameras(cameras.begin(), cameras.end());
  for (Camera& c : local_cameras) c = in_local_frame(c, input).camera;

  // 1. Normals: the cloud's own, or estimated once. Turned once for all views where the rule
  // does not depend on the view (batch_votes, toward_sensors), else for each view alone (step 5).
  const bool estimate = input.normals.empty() && settings.estimate_missing_normals && n > 0;
  const ViewOrientation rule = settings.normals.orientation;
  const bool turn_per_view = estimate && (rule == ViewOrientation::patch_votes || rule == ViewOrientation::toward_camera);
  CloudNormals estimated_here;
  std::shared_ptr<const CloudNormals> given_noisy;  // normals given, the cloud noisy (step 1b)
  const CloudNormals* estimate_used = &estimated_here;
  std::vector<Vec3f> shared_normals;  // estimated and turned once (not turn_per_view)
  VisibilitySettings vs = settings.visibility;
  // An estimate made before for this cloud (the viewer's live views), checked where it is used.
  const auto estimate_made_before = [&] {
    if (settings.normals_estimate->normals.size() != n)
      throw_bad_argument("compute_visible_masks: normals_estimate holds " +
                         std::to_string(settings.normals_estimate->normals.size()) + " normals for " +
                         std::to_string(n) + " points");
    return settings.normals_estimate;
  };
  if (estimate) {
    if (settings.normals_estimate != nullptr) {
      // The same estimate, not made again.
      estimate_used = estimate_made_before();
    } else {
      NormalProgress normals_progress;
      if (settings.progress)
        normals_progress = [&](std::size_t done, std::size_t total) { settings.progress("normals", done, total); };
      // The sensors are in world coordinates, as the cameras are; the estimate works relative to
      // the cloud's origin.
      VisibilityNormalsSettings normals_settings = settings.normals;
      std::vector<Vec3d> local_sensors;
      if (rule == ViewOrientation::toward_sensors && !(input.origin == Vec3d{})) {
        for (const Vec3d& p : settings.normals.sensor_positions) local_sensors.push_back(p - input.origin);
        normals_settings.sensor_positions = local_sensors;
      }
      estimated_here = estimate_cloud_normals(input.positions, normals_settings, normals_progress);
    }
  }
  // 1b. Normals given, in surface mode: what the cloud's sample calls for (given_cloud.cpp): a
  // noisy cloud measured as one without normals, or a spacing per point where unevenly sampled.
  // Both need the spacing on the points as given; a noisy cloud's is estimated again below, on
  // its moved points, as for a cloud without normals.
  std::vector<float> uneven_spacings;
  const bool given = !input.normals.empty() && n > 0 && vs.mode == VisibilityMode::surface;
  if (given && settings.normals_estimate != nullptr && settings.noise_follows_cloud) {
    estimate_used = estimate_made_before();
    r.noise_measured = true;
  } else if (given) {
    const bool follow_density = settings.spacing_follows_density && settings.visibility.point_spacing == 0 &&
                                vs.point_spacings.empty();
    const bool follow_noise = settings.noise_follows_cloud && vs.point_thickness.empty() &&
                              vs.point_spacings.empty() && vs.surface_tolerance == 0;
    if (follow_density || follow_noise) {
      const double given_spacing = vs.point_spacing > 0 ? vs.point_spacing
                                                        : estimate_point_spacing(input.positions, kSpacingSamples,
                                                                                 kSpacingSeed, vs.threads);
      NormalProgress noise_progress, spacings_progress;
      if (settings.progress) {
        noise_progress = [&](std::size_t done, std::size_t total) { settings.progress("noise", done, total); };
        spacings_progress = [&](std::size_t done, std::size_t total) { settings.progress("spacings", done, total); };
      }
      detail::GivenCloudMeasures measured =
          detail::measure_given_cloud(input.positions, input.normals, given_spacing, settings.normals,
                                      follow_density && given_spacing > 0, follow_noise, vs.threads, noise_progress,
                                      spacings_progress);
      r.tangent_offset = measured.tangent_offset;
      if (measured.noisy) {
        given_noisy = std::move(measured.noisy);
        estimate_used = given_noisy.get();
        r.noise_measured = true;
      } else {
        if (vs.point_spacing == 0) vs.point_spacing = given_spacing;
        uneven_spacings = std::move(measured.spacings);
        if (!uneven_spacings.empty()) vs.point_spacings = uneven_spacings;
      }
    }
  }
  const CloudNormals& cloud = *estimate_used;
  if (r.noise_measured) detail::take_cloud_measures(vs, cloud);
  if (estimate) {
    r.normals_estimated = true;
    r.normals_degenerate = cloud.degenerate;
    if (settings.normals_follow_cloud) detail::take_cloud_measures(vs, cloud);
  }
  // The positions the visibility passes see: a noisy cloud's moved onto its surface by the
  // estimate (CloudNormals::positions), else the input's. The masks are the input points'.
  const std::span<const Vec3f> positions = cloud.positions.empty() ? input.positions : std::span<const Vec3f>(cloud.positions);
  // The spacing is the cloud's, estimated once in input order (what one view estimates too). The
  // votes of patch_votes run in surface mode, so they need it whatever the mode.
  if (vs.mode == VisibilityMode::surface || turn_per_view) {
    if (vs.point_spacing == 0) {
      report(settings, "spacing", 0, n);
      vs.point_spacing = estimate_point_spacing(positions, kSpacingSamples, kSpacingSeed, vs.threads);
      report(settings, "spacing", n, n);
    }
    if (vs.mode == VisibilityMode::surface) r.point_spacing = vs.point_spacing;
  }
  // The settings the votes get, once for the batch or for each view (input order, the cloud's
  // thickness whatever the operator's tolerance does: the votes must see the noisy front layer whole).
  VisibilitySettings vote_settings = vs;
  detail::take_cloud_measures(vote_settings, cloud);
  if (estimate && !turn_per_view)
    shared_normals = orient_for_cameras(cloud, positions, local_cameras, vote_settings, &r.normals_turned);
  const std::span<const Vec3f> shared =
      estimate ? (turn_per_view ? std::span<const Vec3f>(cloud.normals) : std::span<const Vec3f>(shared_normals)) : input.normals;
  const PointsView points{positions, shared, input.colors};
  // Declining the estimate means skipping back-point removal: asked for, so not warned about.
  if (!points.has_normals() && !settings.estimate_missing_normals) vs.stages.back_points = false;
  r.warnings = visibility_warnings(points, vs);
  if (vs.mode != VisibilityMode::surface) vs.point_spacing = settings.visibility.point_spacing;

  // 3. The order: neighbours in space become neighbours in memory, once for all views.
  const bool spatial = settings.order == PointOrder::spatial ||
                       (settings.order == PointOrder::automatic && views >= 2 && !settings.full_results);
  std::vector<std::uint32_t> order;
  std::vector<Vec3f> sorted_positions, sorted_normals;
  std::vector<float> sorted_thickness, sorted_spacing;
  PointsView run_points{points.positions, points.normals, {}};
  VisibilitySettings run_vs = vs;
  if (spatial) {
    report(settings, "order", 0, n);
    order = spatial_order(points.positions);
    sorted_positions = detail::gathered(points.positions, order, vs.threads);
    if (points.has_normals() && !turn_per_view) sorted_normals = detail::gathered(points.normals, order, vs.threads);
    if (!vs.point_thickness.empty()) sorted_thickness = detail::gathered(vs.point_thickness, order, vs.threads);
    if (!vs.point_spacings.empty()) sorted_spacing = detail::gathered(vs.point_spacings, order, vs.threads);
    run_points = {sorted_positions, sorted_normals, {}};
    run_vs.point_thickness = sorted_thickness;
    run_vs.point_spacings = sorted_spacing;
    report(settings, "order", n, n);
  }

  // Isolated points (outliers: CloudNormals::isolated) are turned away from each view, so that
  // they hide nothing; whether a view sees one its votes decide (orient_for_cameras), and the
  // mask gets it after the pass. Their indices in input order and in the order the views run in.
  std::vector<std::uint32_t> isolated_input, isolated_run;
  if (turn_per_view)
    for (std::size_t i = 0; i < cloud.isolated.size(); ++i)
      if (cloud.isolated[i]) isolated_input.push_back(static_cast<std::uint32_t>(i));
  isolated_run = isolated_input;
  // Where each input point runs (the inverse of `order`): each view's mask comes back to input
  // order by gathering through it, which is faster than scattering through `order` (1.3 ms of a
  // 10^6-point pixel-mode view went to that scatter).
  std::vector<std::uint32_t> run_index;
  if (spatial) {
    run_index.resize(n);
    for (std::size_t j = 0; j < n; ++j) run_index[order[j]] = static_cast<std::uint32_t>(j);
    for (std::uint32_t& j : isolated_run) j = run_index[j];
  }

  // 4. How many views at once: threads, the caller's limits, then the memory budget.
  const int threads = resolved_threads(vs.threads);
  std::size_t concurrent = std::min<std::size_t>(static_cast<std::size_t>(threads), views);
  if (settings.max_concurrent_views > 0)
    concurrent = std::min(concurrent, static_cast<std::size_t>(settings.max_concurrent_views));
  if (!scratch.empty()) concurrent = std::min(concurrent, scratch.size());
  std::uint64_t per_view = 0;
  const Camera* largest = &cameras[0];
  for (const Camera& c : cameras) {
    std::uint64_t bytes = visible_masks_bytes_per_view(c.width, c.height, n, vs.mode, settings.count_views, threads);
    if (settings.full_results) bytes += full_result_bytes(c.width, c.height, n);
    if (bytes > per_view) {
      per_view = bytes;
      largest = &c;
    }
  }
  const std::uint64_t budget = settings.memory_budget > 0 ? settings.memory_budget : default_memory_budget();
  const std::size_t fit = static_cast<std::size_t>(std::max<std::uint64_t>(1, budget / std::max<std::uint64_t>(1, per_view)));
  if (concurrent > fit) {
    r.warnings.push_back("the memory budget of " + mebibytes(budget) + " holds the working memory of " +
                         std::to_string(fit) + " view" + (fit == 1 ? "" : "s") + " at once (" + mebibytes(per_view) +
                         " each for " + std::to_string(largest->width) + "x" + std::to_string(largest->height) +
                         " pixels and " + std::to_string(n) + " points); running " + std::to_string(fit) +
                         " at a time instead of " + std::to_string(concurrent));
    concurrent = fit;
  }
  r.concurrent_views = static_cast<int>(concurrent);
  r.threads_per_view = concurrent > 1 ? 1 : threads;
  vs.threads = run_vs.threads = vote_settings.threads = r.threads_per_view;

  std::vector<std::unique_ptr<Worker>> workers(concurrent);
  for (std::size_t w = 0; w < concurrent; ++w) {
    workers[w] = std::make_unique<Worker>();
    if (!scratch.empty()) workers[w]->scratch = &scratch[w];
  }
  r.ms_prepare = ms_since(t0);

  // 5. The views. A failure stops the views not yet started; the ones running finish.
  std::atomic<bool> stop{false};
  std::mutex record_mutex;
  std::size_t views_ended = 0;  // under record_mutex
  report(settings, "views", 0, views);
  auto run_view = [&](std::size_t k, Worker& w) {
    if (stop.load()) return;
    try {
      const Camera& camera = local_cameras[k];
      VisibilityStats stats;
      std::optional<VisibilityResult> full;
      std::span<const std::uint8_t> mask_input;
      // This view's normals: turned by its own votes, in input order (what a one-view call
      // computes too), then carried into the run order.
      PointsView view_points = points, view_run_points = run_points;
      std::size_t turned = 0;
      double ms_turn = 0;
      if (turn_per_view) {
        const auto t_turn = Clock::now();
        w.normals = orient_for_cameras(cloud, positions, {&camera, 1}, vote_settings, &turned, w.scratch,
                                       isolated_input.empty() ? nullptr : &w.seen_isolated);
        view_points.normals = w.normals;
        if (spatial) {
          w.run_normals.resize(n);
          for (std::size_t j = 0; j < n; ++j) w.run_normals[j] = w.normals[order[j]];
          view_run_points.normals = w.run_normals;
        } else {
          view_run_points.normals = w.normals;
        }
        ms_turn = ms_since(t_turn);
      }
      if (settings.full_results) {
        full = compute_visibility(camera, view_points, vs);
        stats = full->stats;
        mask_input = full->visible;
      } else {
        w.mask.resize_for_overwrite(n);
        stats = compute_visible_mask(camera, view_run_points, run_vs, w.mask, *w.scratch);
        if (spatial) {
          w.mask_input.resize_for_overwrite(n);
          // Through plain locals: the byte stores may alias the vectors' members, which were
          // otherwise read again for every point.
          std::uint8_t* __restrict to = w.mask_input.data();
          const std::uint8_t* __restrict from = w.mask.data();
          const std::uint32_t* __restrict where = run_index.data();
          for (std::size_t i = 0; i < n; ++i) to[i] = from[where[i]];
          mask_input = w.mask_input;
        } else {
          mask_input = w.mask;
        }
      }
      // A noisy cloud moved onto its surface: each point's answer is its neighbours' majority
      // (neighbour_majority.cpp), in the view's image only; before the isolated points below,
      // which have no neighbours near them.
      if (!cloud.neighbours.empty()) {
        w.in_view.resize(n);
        for (std::size_t i = 0; i < n; ++i) w.in_view[i] = pixel_of(camera, to_double(positions[i])) >= 0 ? 1 : 0;
        const std::vector<std::uint8_t> decided =
            detail::neighbour_majority(mask_input, w.in_view, cloud.neighbours, cloud.neighbours_per_point);
        std::size_t visible = 0;
        for (std::uint8_t v : decided) visible += v;
        if (full) {
          std::copy(decided.begin(), decided.end(), full->visible.begin());
        } else if (spatial) {
          for (std::size_t j = 0; j < n; ++j) w.mask[j] = decided[order[j]];
          std::copy(decided.begin(), decided.end(), w.mask_input.begin());
        } else {
          std::copy(decided.begin(), decided.end(), w.mask.begin());
        }
        stats.visible = visible;
      }
      // The isolated points this view's votes saw, hidden by the pass as back points.
      if (!isolated_input.empty() && !w.seen_isolated.empty()) {
        std::size_t added = 0;
        for (std::size_t m = 0; m < isolated_input.size(); ++m) {
          const std::uint32_t i = isolated_input[m];
          if (!w.seen_isolated[i]) continue;
          if (full) {
            added += full->visible[i] == 0 ? 1 : 0;
            full->visible[i] = 1;
          } else {
            added += w.mask[isolated_run[m]] == 0 ? 1 : 0;
            w.mask[isolated_run[m]] = 1;
            if (spatial) w.mask_input[i] = 1;
          }
        }
        stats.visible += added;
        stats.back_points -= std::min(stats.back_points, added);
        if (full) full->stats = stats;
      }
      // The view's time includes the turning of its normals. What on_view gets: the input's frame,
      // with the camera as given.
      stats.ms_total += ms_turn;
      PointsView callback_points = view_points;
      callback_points.origin = input.origin;
      if (on_view) on_view(VisibleView{k, cameras[k], mask_input, stats, full ? &*full : nullptr, callback_points});
      if (settings.count_views) {
        const std::span<const std::uint8_t> counted = settings.full_results ? mask_input : std::span<const std::uint8_t>(w.mask);
        w.count.resize(n, 0);
        for (std::size_t j = 0; j < n; ++j) w.count[j] += counted[j];
      }
      std::lock_guard lock(record_mutex);
      r.normals_turned += turned;
      r.stats[k] = stats;
      r.status[k] = ViewStatus::done;
      report(settings, "views", ++views_ended, views);
    } catch (...) {
      stop = true;
      const std::exception_ptr failure = std::current_exception();
      std::string message = "unknown failure";
      try {
        std::rethrow_exception(failure);
      } catch (const std::bad_alloc&) {
        message = "out of memory";
      } catch (const std::exception& e) {
        message = e.what();
      } catch (...) {
      }
      std::lock_guard lock(record_mutex);
      r.status[k] = ViewStatus::failed;
      r.failures.push_back({k, message});
      if (!r.first_failure) r.first_failure = failure;
      report(settings, "views", ++views_ended, views);
    }
  };
  if (concurrent == 1) {
    for (std::size_t k = 0; k < views; ++k) run_view(k, *workers[0]);
  } else {
    // At most `concurrent` bodies run at once, so a free worker is always there to take.
    parallel_ranges(views, static_cast<int>(concurrent), 1, [&](std::size_t begin, std::size_t end) {
      Worker* mine = nullptr;
      while (!mine)
        for (auto& w : workers)
          if (!w->busy.exchange(true)) {
            mine = w.get();
            break;
          }
      for (std::size_t k = begin; k < end; ++k) run_view(k, *mine);
      mine->busy = false;
    });
  }
  std::sort(r.failures.begin(), r.failures.end(), [](const ViewFailure& a, const ViewFailure& b) { return a.view < b.view; });

  // A camera that has not one usable point in front of it and inside its image is most often a
  // camera in other coordinates than the cloud's: say so rather than answer "0 visible" silently.
  std::vector<std::size_t> blind;
  for (std::size_t k = 0; k < views; ++k) {
    const VisibilityStats& st = r.stats[k];
    if (r.status[k] == ViewStatus::done && st.points_in > st.invalid_points &&
        st.outside_view + st.invalid_points == st.points_in)
      blind.push_back(k);
  }
  if (!blind.empty()) {
    std::string which;
    for (std::size_t i = 0; i < blind.size() && i < 5; ++i) which += (i ? ", " : "") + std::to_string(blind[i]);
    if (blind.size() > 5) which += ", ...";
    r.warnings.push_back(std::to_string(blind.size()) + " of " + std::to_string(views) + " camera" +
                         (views == 1 ? "" : "s") + " (" + which + (blind.size() == 1 ? ") has no point of the cloud in front of it" : ") have no point of the cloud in front of them") +
                         " and inside the image; check that the cameras are in the cloud's coordinates");
  }

  if (settings.count_views) {
    r.view_count.assign(n, 0);
    for (const auto& w : workers) {
      if (w->count.empty()) continue;
      for (std::size_t j = 0; j < n; ++j) r.view_count[spatial ? order[j] : j] += w->count[j];
    }
  }
  r.ms_total = ms_since(t0);
  return r;
}

}  // namespace pointvis
