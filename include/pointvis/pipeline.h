// Many views of one cloud: the orchestration every front end (CLI, Python, the streaming and MPI
// drivers) shares, so that each policy (which normals, which order, how many views at once, what a
// failed view means) is written once.
//
// compute_visible_masks(points, cameras, settings, on_view) does, in this order:
// 1. normals (normals_for_visibility below): the cloud's own; else, unless the caller opts out,
//    estimated once and turned to face what the cameras see; where the estimate finds the cloud
//    noisier than its neighbourhood averages out, it moves the points across the surface onto a
//    fit (CloudNormals::positions), and every pass below runs on the moved positions;
// 2. the point spacing (surface mode), estimated once over the points in input order, which is
//    what a single compute_visibility call estimates too, so a batch and one-view runs agree;
// 3. the order: for two or more views the points are reordered once (spatial_order), so that every
//    view projects neighbouring points into neighbouring pixels; masks are handed back in input
//    order all the same;
// 4. the views, several at once when there are threads and memory for them (one scratch per
//    worker, reused from view to view), each through compute_visible_mask (or compute_visibility
//    when the caller wants the whole result);
// 5. per view, on a cloud the estimate moved, each point's answer replaced by the majority of its
//    neighbours' (CloudNormals::neighbours; points in the image only), in the full and the fast
//    path alike; then `on_view` with the mask in input order; per point, the number of views that
//    see it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/normals.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/visibility.h"

namespace pointvis {

// ---- Normals for visibility ----------------------------------------------------------------------

/// What normals_for_visibility decided.
struct VisibilityNormals {
  /// The normals the visibility stages use: the given ones, the estimate, or empty (then stage 1,
  /// back-point removal, is skipped). Points into `given` or into `estimated`, so it lives as long
  /// as both.
  std::span<const Vec3f> normals;
  /// The estimate, when one was made (the cloud had none and estimation was on); else empty.
  std::vector<Vec3f> estimated;
  /// Of the estimate: points whose neighbourhood defines no plane (NormalEstimate::degenerate).
  std::size_t degenerate = 0;
  /// Of the estimate: points turned to face the cameras (orient_for_cameras).
  std::size_t turned = 0;
  /// Of the estimate (else null): the whole estimate before any view turned it, for
  /// VisibleMasksSettings::normals_estimate, so that later views of the same cloud (the viewer's
  /// live requests) run the pipeline's per-view rules without estimating again.
  std::shared_ptr<const CloudNormals> cloud;
  /// Of the estimate (else empty): per point, the surface's local thickness and spacing
  /// (CloudNormals; these point into `cloud`), for VisibilitySettings::point_thickness and
  /// point_spacings, so that the surface tolerance follows the cloud's noise.
  std::span<const float> thickness, spacing;
  bool was_estimated() const { return !estimated.empty(); }

  VisibilityNormals() = default;
  // `normals` may point into `estimated`, `thickness` and `spacing` into `cloud`: a move keeps their
  // buffers, a copy would not.
  VisibilityNormals(VisibilityNormals&&) noexcept = default;
  VisibilityNormals& operator=(VisibilityNormals&&) noexcept = default;
  VisibilityNormals(const VisibilityNormals&) = delete;
  VisibilityNormals& operator=(const VisibilityNormals&) = delete;
};

/// The normals the visibility stages get for a cloud: `given` when it is not empty; else, with
/// `estimate`, estimate_cloud_normals(positions, settings) (normals.h: 16 nearest neighbours, cut
/// into patches at creases and thin parts) turned for `cameras` by orient_for_cameras (with one
/// camera: that view's answer alone; with several, their votes add up, as colorize wants for its
/// photos), with the cloud's thickness and spacing; else none. Throws as estimate_cloud_normals
/// and orient_for_cameras do.
VisibilityNormals normals_for_visibility(std::span<const Vec3f> positions, std::span<const Vec3f> given,
                                         bool estimate, std::span<const Camera> cameras,
                                         const VisibilityNormalsSettings& settings = {},
                                         const NormalProgress& progress = {});

// ---- Many views ------------------------------------------------------------------------------------

/// How compute_visible_masks orders the points for its views (the masks it hands back are always in
/// input order).
enum class PointOrder {
  automatic,  ///< spatial for two or more views, input for one
  spatial,    ///< spatial_order, always
  input,      ///< as given. Pixel mode breaks ties in depth by point index, so only this order
              ///< gives exactly the masks of compute_visibility on the points as given when two
              ///< points of one pixel lie at exactly the same depth.
};

/// Hears how far a step of compute_visible_masks has gone: `done` of `total` units, rising to
/// `total` as the step ends.
using StepProgress = std::function<void(std::string_view step, std::size_t done, std::size_t total)>;

struct VisibleMasksSettings {
  /// Per view. `threads` is the whole call's thread count (0 = all cores): several views run at
  /// once, one thread each, when there are at least two views and two threads; a single view (or
  /// max_concurrent_views = 1) gets every thread for its passes.
  VisibilitySettings visibility;
  PointOrder order = PointOrder::automatic;
  /// For a cloud without normals: estimate them (normals_for_visibility) so that back-point removal
  /// runs. false: stage 1 is skipped, as asked, and no warning says so.
  bool estimate_missing_normals = true;
  /// How missing normals are estimated and turned (normals.h). With patch_votes (the default) and
  /// toward_camera the estimate is made once and turned for each view by that view alone, so a
  /// view's mask does not depend on the other views of the batch; batch_votes turns them once by
  /// the votes of every view (the rule before issue 11); toward_sensors by the sensors given.
  VisibilityNormalsSettings normals;
  /// With estimated normals: the surface tolerance and splats follow the cloud's local thickness
  /// and spacing (VisibilitySettings::point_thickness, point_spacings). false: the cloud's median
  /// spacing and the pixel footprint alone (what docs/accuracy.md compares against).
  bool normals_follow_cloud = true;
  /// With normals given, in surface mode, and no spacing given (VisibilitySettings::point_spacing,
  /// point_spacings): where a sample of 512 points finds a tenth or more of the surface's area
  /// sampled at a quarter of the typical point's density or less, each point's splat and tolerance
  /// follow its own spacing, from its k nearest (normals.estimate.k), held to [the cloud's spacing,
  /// 4 x it]; an evenly sampled cloud keeps the cloud's spacing and pays only the sample (2 ms for
  /// 10^6 points). The viewer's live masks do the same. false: the cloud's spacing everywhere.
  bool spacing_follows_density = true;
  /// With normals given, in surface mode, with the derived tolerance and neither point_thickness
  /// nor point_spacings given:
  /// where the same sample finds the points lying more than 0.3 spacings (median) off the tangent
  /// planes of their neighbours' given normals, the cloud's normal estimate runs (estimate_cloud_normals
  /// with `normals`), and where it finds the noise wider than its neighbourhoods average out (it
  /// moves the points onto their surface, CloudNormals::positions) the cloud is measured as one
  /// without normals is: the tolerance follows its thickness and spacing per point, the passes see
  /// its moved points, and each point's answer is its neighbours' majority; back-point removal keeps
  /// the given normals (VisibleMasksResult::noise_measured). A clean cloud pays only the sample; a
  /// slightly noisy one the estimate too (about 0.7 s per 10^6 points), then is taken as given. The
  /// viewer's live masks do the same. false: the given cloud as it is.
  bool noise_follows_cloud = true;
  /// At most this many views at once; 0 = as many as threads and the memory budget allow. 1 runs
  /// the views one after the other, in order, with every callback on the calling thread.
  int max_concurrent_views = 0;
  /// Fill VisibleMasksResult::view_count.
  bool count_views = false;
  /// on_view gets compute_visibility's whole result (depth buffer, inserted points, window-hidden
  /// points), and the views run through compute_visibility instead of the fast path (same mask).
  /// Needs PointOrder::input or automatic with one view.
  bool full_results = false;
  /// Bytes the per-view working memory of all concurrent views together may take (the fast path's
  /// scratch, the masks, the view counts); fewer views run at once when it would be exceeded, and a
  /// warning says so. At least one view always runs. 0 = default_memory_budget().
  std::uint64_t memory_budget = 0;
  /// The steps, which take seconds each on a large cloud, for a front end's progress line:
  /// "normals" (the estimate, in points), or for a cloud with normals in surface mode "noise" (the
  /// estimate of a noisy one, in points; n of n where its sample finds it not noisy enough) and
  /// "spacings" (a spacing per point where it is sampled unevenly), then "spacing" and "order" (0
  /// of n points as the step starts, n of n as it ends), then "views" (0 of the cameras as the views start, then one more as each
  /// ends, done or failed, after its on_view). Only the steps that run are reported, in that order
  /// and one call at a time (from whichever thread did the work); it must not throw. Empty: nothing
  /// is reported.
  StepProgress progress;
  /// For a cloud without normals, or one with normals that noise_follows_cloud finds noisy: this
  /// cloud's estimate made before (estimate_cloud_normals with `normals` on these positions, e.g.
  /// VisibilityNormals::cloud), used instead of estimating again; every per-view rule runs on it
  /// as on a fresh one, so the masks are the same. With normals given it is taken as the noisy
  /// cloud's measures without sampling again. Null: estimated here where needed. Must outlive the call; an estimate for another number of points is refused
  /// (Error(bad_argument)).
  const CloudNormals* normals_estimate = nullptr;
};

/// Half the machine's physical memory (Linux: sysconf), or 4 GiB where that is unknown.
std::uint64_t default_memory_budget();

/// Working memory of one view on `width` x `height` pixels over `points` points, as
/// compute_visible_masks counts it against the budget: the fast path's scratch on `threads`
/// threads (VisibilityScratch::bytes_needed), two masks, and a view count when `count_views`.
/// compute_visible_masks counts each view at the batch's thread count, what a view running alone
/// holds, which is at least what one holds on one thread of several views at once.
std::uint64_t visible_masks_bytes_per_view(int width, int height, std::size_t points, VisibilityMode mode,
                                           bool count_views, int threads = 1);

/// What on_view receives for a view that ran. Everything is valid only during the call.
struct VisibleView {
  std::size_t index;                       ///< position of the camera in `cameras`
  const Camera& camera;                    ///< as given, in world coordinates
  std::span<const std::uint8_t> visible;   ///< per input point, 1 = visible
  const VisibilityStats& stats;
  /// VisibleMasksSettings::full_results only (else null): compute_visibility's result, indexed
  /// like the input points.
  const VisibilityResult* full;
  /// The input points with the normals the views used (the estimate, when one was made), and the
  /// input's origin: pass them with `camera` to any function taking both (in_local_frame). Where
  /// the estimate moved a noisy cloud's points onto its surface (CloudNormals::positions), these
  /// are the moved positions the views used, in the same order.
  const PointsView& points;
};

/// Called once per view that ran, with its mask. With more than one view at once it is called from
/// several threads at the same time (for different views, in no particular order); with
/// max_concurrent_views = 1, in view order on the calling thread. A callback that throws fails its
/// view (see below).
using VisibleViewCallback = std::function<void(const VisibleView&)>;

enum class ViewStatus : std::uint8_t {
  done,     ///< computed, and on_view returned
  failed,   ///< the view or its callback threw (VisibleMasksResult::failures says what)
  not_run,  ///< not started, because an earlier view failed
};

struct ViewFailure {
  std::size_t view = 0;
  std::string message;  ///< what() of the exception
};

struct VisibleMasksResult {
  std::vector<ViewStatus> status;          ///< per view
  std::vector<VisibilityStats> stats;      ///< per view; zeros for views not done
  std::vector<ViewFailure> failures;       ///< the failed views, in view order
  /// The first failure as thrown, for a caller that reports the record first and then fails as the
  /// view did (rethrow_if_failed). Null when every view is done.
  std::exception_ptr first_failure;
  /// count_views: per input point, how many of the views done see it; else empty.
  std::vector<std::uint32_t> view_count;
  /// compute_visibility's warnings for these inputs (visibility_warnings), and what this call
  /// decided that the caller should hear (fewer views at once to fit the memory budget).
  std::vector<std::string> warnings;
  /// The estimate's figures, when normals were estimated (else all 0 / false).
  bool normals_estimated = false;
  std::size_t normals_degenerate = 0, normals_turned = 0;
  /// Normals given and the cloud found noisy (VisibleMasksSettings::noise_follows_cloud): measured
  /// as one without normals; `tangent_offset` is the sample's median offset, in spacings (0 when
  /// not measured).
  bool noise_measured = false;
  double tangent_offset = 0;
  double point_spacing = 0;     ///< what surface mode used (0 in pixel mode)
  int concurrent_views = 1;     ///< views that ran at once
  int threads_per_view = 1;     ///< threads each view's passes used
  double ms_prepare = 0;        ///< normals, spacing and order
  double ms_total = 0;

  bool complete() const { return failures.empty() && first_failure == nullptr; }
  std::size_t views_done() const;
  /// Rethrows first_failure, if any.
  void rethrow_if_failed() const;
};

/// The visible mask of every camera over one cloud (steps at the top of this file). The cameras are
/// in world coordinates and `points.origin` says where the positions are (PointsView): each camera
/// is expressed relative to it once, before any pass (in_local_frame). Throws before
/// any view runs for a bad camera (naming its index) or bad settings (as compute_visibility does),
/// a cloud whose normals are neither empty nor one per point, full_results with a spatial order,
/// and as normals_for_visibility does; a view that fails afterwards (out of memory, a callback that
/// throws) is recorded instead: it is `failed`, the views not yet started are `not_run`, the views
/// already running finish. An empty camera list or cloud runs nothing and returns an empty record.
///
/// `scratch`: working memory reused from call to call (one per concurrent view; fewer limit how
/// many views run at once); empty: the call makes its own. Each is used by one view at a time.
VisibleMasksResult compute_visible_masks(const PointsView& points, std::span<const Camera> cameras,
                                         const VisibleMasksSettings& settings, const VisibleViewCallback& on_view,
                                         std::span<VisibilityScratch> scratch = {});

// ---- Pictures of many views -----------------------------------------------------------------------

/// Called once per view drawn; as VisibleViewCallback (concurrently unless max_concurrent_views = 1).
using RenderedViewCallback = std::function<void(std::size_t view, const Image& image, const VisibilityStats& stats)>;

/// compute_visible_masks with full results (`settings.full_results` is taken as true), each view then
/// drawn by render_visibility(camera, points with the normals used, result, settings.visibility.gaps,
/// render) and handed to `on_image`: so estimated normals shade the picture too. Throws and records
/// failures as compute_visible_masks does.
VisibleMasksResult render_views(const PointsView& points, std::span<const Camera> cameras,
                                const VisibleMasksSettings& settings, const RenderSettings& render,
                                const RenderedViewCallback& on_image);

}  // namespace pointvis
