// Which points a camera sees: the paper's pipeline (sections 2.4-2.6) as separate stages over
// plain arrays, plus `compute_visibility`, which runs them in order.
//
// Per-point masks are std::uint8_t arrays, one entry per input point, 1 = set, 0 = clear.
// Per-pixel arrays are row-major, width * height, index y * width + x (pixel convention in camera.h).
// Depth is camera z (camera.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/point_cloud.h"

namespace pointvis {

inline constexpr std::uint32_t kNoPoint = 0xFFFFFFFFu;

// ---- Stage 1: back points (paper 2.4) -----------------------------------------------------------
/// A point is a back point when V . N < 0, V = eye - position (from the point towards the eye),
/// N its normal: the paper's rule with the paper's sign. Edge-on points (V . N == 0) are kept, and
/// so are points without a normal (a zero or NaN N, PointCloud: V . N is not < 0).
/// Clears `visible[i]` for every back point and returns how many of the set entries it cleared.
/// `normals` must have one entry per position; spans of unequal length are a programmer error.
std::size_t remove_back_points(const Camera& camera, std::span<const Vec3f> positions,
                               std::span<const Vec3f> normals, std::span<std::uint8_t> visible);

// ---- Stage 2: view-point visibility (paper 2.5) ---------------------------------------------------
/// The nearest point of every pixel: the first point of the paper's per-pixel depth-ordered
/// sequence. Built in one linear pass (a point depth buffer) instead of the paper's per-pixel
/// sorted lists. Ties in depth go to the lower point index, so the result is deterministic.
struct DepthBuffer {
  int width = 0;
  int height = 0;
  std::vector<float> depth;          ///< camera z of the nearest point; +infinity where empty
  std::vector<std::uint32_t> point;  ///< index of that point; kNoPoint where empty
};

/// Projects the points whose `candidates` entry is set (all points when `candidates` is empty).
/// Points behind the camera (z <= 0) or outside the image are ignored.
DepthBuffer build_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                               std::span<const std::uint8_t> candidates = {});

/// Clears `visible[i]` for every set point that is not the winner of a pixel in `buffer`
/// (including points outside the image). Returns how many it cleared.
std::size_t keep_depth_winners(const DepthBuffer& buffer, std::span<std::uint8_t> visible);

/// The paper's full per-pixel sequences, for analysis (depth complexity, k-th layer):
/// a counting sort of the points by pixel, then a sort by (depth, index) within each pixel.
struct PixelSequences {
  int width = 0;
  int height = 0;
  std::vector<std::uint32_t> begin;   ///< width*height+1 offsets; pixel p owns [begin[p], begin[p+1])
  std::vector<std::uint32_t> points;  ///< point indices grouped by pixel, nearest first
  std::vector<float> depths;          ///< their depths, same order
};
PixelSequences build_pixel_sequences(const Camera& camera, std::span<const Vec3f> positions,
                                     std::span<const std::uint8_t> candidates = {});
/// Points per pixel.
std::vector<std::uint32_t> depth_complexity(const PixelSequences& sequences);

// ---- Stage 3: window-dependent depth (paper 2.6) --------------------------------------------------
/// The paper's rule, as we read it. For each pixel p holding a point of depth d, over the
/// (2r+1) x (2r+1) window centred on p (r = `radius`, 1 for the paper's 3x3; clipped at the image
/// border): max, min = largest and smallest depth in the window; meandep = (max + min) / 2;
/// threshold = k * (max - min). The paper prints "meandep < depth < threshold", which compares a
/// depth with a depth range. Dividing through, d < k (max - min) means max - min > d / k: the window
/// spans a depth jump of more than 1/k of the point's own depth. So p is hidden when
///   d > meandep  (p lies on the far side of the jump)  and  (max - min) > d / k.
/// This is scale-free, as the paper's integer k suggests: k = 20 flags jumps of more than 5 %.
/// Windows slide (one per pixel); the paper's "divide into 3x3 sub-matrices" read as fixed tiles
/// would test a point against neighbours on one side only.
/// Empty pixels are left out of max and min by default. The paper initialises the matrix to 0;
/// `empty_pixels_as_zero` reproduces that, and then min = 0 next to any empty pixel, so every
/// point on a silhouette or beside a gap is flagged (see tests/visibility/window_filter_test.cpp).
struct WindowFilterSettings {
  double k = 20;
  int radius = 1;
  bool empty_pixels_as_zero = false;
};

/// Per-pixel mask: 1 where the pixel's point is hidden by the rule above. Throws
/// Error(bad_argument) for k <= 0, non-finite k, or radius outside [1, 64].
std::vector<std::uint8_t> window_hidden_pixels(const DepthBuffer& buffer,
                                               const WindowFilterSettings& settings = {});

// ---- Gap filling: inserted points (paper 2.6, Figure 5) ------------------------------------------
/// The paper's approximated normal from four neighbours of P, taken around P in order:
///   N = (u1 x u2 + u2 x u3 + u3 x u4 + u4 x u1) / 4,  ui = (Pi - P) / |Pi - P|.
/// The printed last term reads PP4 x PP2 / |PP1|; the cyclic sum needs u4 x u1, which we use.
/// The paper lists the neighbours as upper-left, upper-right, lower-left, lower-right; taken in
/// that order the four cross products cancel on a plane, so they must go round P: pass
/// upper-left, upper-right, lower-right, lower-left (in image coordinates). The result is not
/// normalised; it is zero when the neighbours are degenerate (coincident with P or collinear).
Vec3f four_neighbour_normal(Vec3f p, Vec3f upper_left, Vec3f upper_right, Vec3f lower_right,
                            Vec3f lower_left);

/// Points inserted where the window filter hid a point: one per hidden pixel whose window holds a
/// front point (a hidden pixel whose whole window is hidden too gets none).
struct InsertedPoints {
  std::vector<Vec3f> positions;       ///< on the front surface at the pixel centre
  std::vector<Vec3f> normals;         ///< four-neighbour normal, unit, facing the camera
  std::vector<Rgb8> colors;           ///< mean colour of the front neighbours (empty if no colours)
  std::vector<std::uint32_t> pixel;   ///< pixel index
  std::vector<std::uint32_t> replaces;///< the hidden point whose pixel it takes
  PointsView view() const { return {positions, normals, colors}; }
};

struct FillSettings {
  /// How far (in pixels) to look for the four quadrant neighbours; the paper's epsilon-neighbourhood
  /// "determined by the density of sampled points", measured on screen.
  int search_radius = 4;
};

/// For each hidden pixel: depth = mean depth of the window's front points (those nearer than the
/// window's meandep), colour = their mean colour, position = the pixel centre unprojected to that
/// depth, normal = four_neighbour_normal of the nearest front point in each image quadrant
/// (falling back to the mean of the front points' normals when a quadrant is empty, or to the
/// direction to the eye when the cloud has no normals).
InsertedPoints fill_gaps(const Camera& camera, const DepthBuffer& buffer,
                         std::span<const std::uint8_t> hidden_pixels, const PointsView& points,
                         const WindowFilterSettings& window = {}, const FillSettings& fill = {});

// ---- The pipeline -------------------------------------------------------------------------------
enum class GapMode {
  hide,  ///< window-hidden points are invisible; their pixels show background (paper Figure 7)
  fill,  ///< window-hidden points are invisible and replaced by inserted points (paper Figure 8)
  mark,  ///< as hide, and the renderer paints them pink (paper Figure 6)
};

enum class VisibilityMode {
  pixel,    ///< the paper's rule: at most one visible point per pixel
  surface,  ///< every point on the visible surface (see VisibilitySettings::surface_tolerance)
};

struct Stages {
  bool back_points = true;  ///< stage 1 (skipped, with a warning, for a cloud without normals)
  bool depth = true;        ///< stage 2
  bool window = true;       ///< stage 3 (needs stage 2)
};

struct VisibilitySettings {
  /// Surface mode by default: "which points does this camera see" means every point of the seen
  /// surface (what `pointvis visible` and pointvis.visible answer, from this default).
  /// VisibilityMode::pixel is the paper's rule, one point per pixel.
  VisibilityMode mode = VisibilityMode::surface;
  Stages stages;
  WindowFilterSettings window;
  FillSettings fill;
  GapMode gaps = GapMode::hide;
  /// Surface mode: a point is visible when it is in view, not a back point, and its depth is
  /// within a tolerance behind the front surface of its pixel. The front surface is the nearest
  /// of: the pixel's winner (or, where stage 3 hid the winner, the inserted point when the nearer
  /// pixels of its window lie on two opposite sides of it, a gap; the winner itself when they lie
  /// on one side only and the winner's surface goes on beyond it, a silhouette), and the
  /// screen-aligned disks of radius 2 x the median nearest-neighbour spacing splatted by every
  /// candidate point (with point_thickness, every point in view: back points too, since estimated
  /// normals' signs are a guess), which closes gaps of any width on screen (close-ups, sparse
  /// clouds). Pixel winners face the same test, those stage 3 hid too. In a cloud with normals, a
  /// point that fails it but is within the tolerance of its pixel's winner is visible where the
  /// nearer splats end within a few splat radii on at least two sides (a silhouette's splat
  /// reaching over the surface behind, not a gap). The tolerance, in world units, is this value
  /// when > 0, else derived from the data: max(5 x spacing, 3.75 pixel footprints at the point's
  /// depth) (3 x spacing with point_thickness), widened by 1 / cos of the angle between normal and
  /// ray (at most 4x; 6.7x with point_thickness) because a surface seen at a grazing angle spans
  /// more depth within one pixel, and no more than the front surface's own slope on screen
  /// allows: a grazing surface just behind a front seen face-on (a floor behind the object
  /// standing on it) is another surface, and gets no widening there.
  double surface_tolerance = 0;
  /// Surface mode, with the derived tolerance: per point, the local thickness of the surface
  /// (world units, e.g. NormalEstimate::thickness: noise, registration layers), or empty. The
  /// tolerance is then at least 4 x the point's thickness (not widened by the angle; more where
  /// the thickness is the cloud's typical: typical_thickness_band), so a thick, noisy surface
  /// keeps its whole layer while a thin, clean one stays tight, and its spacing term is 3 x
  /// spacing instead of 5 (the thickness holds the noise); and the back points are splatted too
  /// (above). Must hold one entry per point (finite, >= 0) when not empty; the
  /// caller keeps it alive during the call.
  std::span<const float> point_thickness;
  /// With point_thickness: the median of its positive entries (CloudNormals::thickness_median),
  /// which caps the thickness a silhouette's reach grows with and that typical_thickness_band
  /// scales (a point's own thickness spikes at silhouettes and thin parts, where the surface is
  /// no thicker than elsewhere); 0 = worked out on each call, exactly, so that the masks do not
  /// depend on the points' order. Give it when running many views of one cloud.
  double thickness_median = 0;
  /// Surface mode, with the derived tolerance and point_thickness: the tolerance is also at least
  /// this many times the smaller of the point's thickness and thickness_median. Where a point's
  /// noise is the cloud's typical noise the band then spans the whole noisy layer (the front of a
  /// pixel is the nearest of the many noisy points splatted over it, several deviations in front
  /// of the surface); where its thickness spikes (silhouettes, thin parts, creases: geometry,
  /// not noise) the band stays at the typical noise's. Where the points are denser on screen than
  /// the pixels, the band grows by the pixel footprint over the point's spacing, up to 2x: more
  /// noisy points compete for each pixel's front. 0 = the thickness floor alone
  /// (4 x point_thickness). orient_for_cameras votes with 0: there a wider band lets the far
  /// side's first points behind a silhouette vote their patch the wrong way.
  double typical_thickness_band = 8;
  /// Surface mode: per point, the local point spacing (world units, e.g. NormalEstimate::spacing),
  /// or empty. Where given (> 0), a point's splat disk and the tolerance's spacing term scale
  /// with it instead of with point_spacing: the disks then close the gaps of sparse regions (far
  /// LiDAR scan lines) without swelling in dense ones. Same rules as point_thickness. Streamed
  /// runs (stream.h) hold no cloud and ignore both.
  std::span<const float> point_spacings;
  /// Surface mode: the median nearest-neighbour spacing the splat radius and tolerance scale
  /// with; 0 = estimate_point_spacing(positions). Give it when running many views of one cloud
  /// (it is a property of the cloud, not of the view) or a reordered copy of it (the estimate
  /// samples points by index, so a reordered cloud would get a slightly different estimate).
  double point_spacing = 0;
  /// Worker threads for compute_visible_mask: 0 = all cores, 1 = run on the calling thread.
  int threads = 0;
  /// A tuning knob of compute_visible_mask, not something a user needs to set: how its window
  /// pass visits the pixel winners, by point or by pixel (a sweep of the rectangle the points
  /// landed in). The mask is the same either way, only the time differs; `automatic` picks by the
  /// pixels-per-point ratio. The benchmarks and the tests force the other two to time and check
  /// each.
  enum class WinnerPass { automatic, points, pixels } winner_pass = WinnerPass::automatic;
  /// The same kind of knob for surface mode on several threads: whether compute_visible_mask's
  /// first pass splats each thread's points into a front image of the thread's own, merged by min
  /// when the pass ends, or a second pass splats by bands of rows, each thread reading every
  /// point's image coordinates back. The mask is the same; `automatic` takes the thread images
  /// unless they would need more memory than the bands' per-point arrays and 32 MiB.
  enum class SplatPass { automatic, thread_fronts, bands } splat_pass = SplatPass::automatic;
};

struct VisibilityStats {
  std::size_t points_in = 0;
  /// Points with a NaN or infinite coordinate (PointCloud: unusable points keep their slot):
  /// culled before any stage, never visible, and not counted in outside_view.
  std::size_t invalid_points = 0;
  /// When stage 1 runs: points whose normal is zero or not finite ("no normal for this point"),
  /// which pass the back-point test (it is skipped for them). 0 for a cloud without normals.
  std::size_t points_without_normal = 0;
  std::size_t outside_view = 0;    ///< behind the camera or off the image
  std::size_t back_points = 0;     ///< removed by stage 1 (among points in view)
  std::size_t depth_hidden = 0;    ///< removed by stage 2
  std::size_t window_hidden = 0;   ///< removed by stage 3 (surface mode may add some back: surface_added)
  std::size_t filled = 0;          ///< inserted points (fill mode)
  std::size_t surface_added = 0;   ///< surface mode: visible points that did not win their pixel (or that stage 3 hid)
  std::size_t surface_removed = 0; ///< surface mode: pixel winners found behind the splatted front surface
  std::size_t visible = 0;
  double ms_back_points = 0, ms_depth = 0, ms_window = 0, ms_fill = 0, ms_surface = 0, ms_total = 0;
};

struct VisibilityResult {
  std::vector<std::uint8_t> visible;        ///< per point
  /// Per point: hidden by stage 3 (empty if it did not run), the paper's rule. In surface mode such
  /// a point is visible all the same when it lies on its pixel's front surface (surface_tolerance).
  std::vector<std::uint8_t> window_hidden;
  DepthBuffer depth;                        ///< stage 2's buffer (empty if it did not run)
  std::vector<std::uint8_t> hidden_pixels;  ///< stage 3's pixel mask (empty if it did not run)
  InsertedPoints inserted;                  ///< fill mode, and surface mode (which fills internally)
  VisibilityStats stats;
  std::vector<std::string> warnings;        ///< e.g. "cloud has no normals: back-point removal skipped"
};

/// A camera and points in one frame: the frame of the positions (PointsView::origin zero).
struct LocalFrame {
  Camera camera;
  PointsView points;
};
/// `world_camera` (world coordinates) expressed relative to `points.origin` (camera_relative_to,
/// in double), and `points` with its origin cleared: what every function taking a Camera and a
/// PointsView works on, so that each applies the origin once, at its entry. When the origin is zero
/// both come back unchanged.
LocalFrame in_local_frame(const Camera& world_camera, const PointsView& points);

/// The warnings compute_visibility reports for these inputs (a stage that cannot run as asked, such
/// as back-point removal on a cloud without normals), for callers of the fast path, which reports
/// none itself.
std::vector<std::string> visibility_warnings(const PointsView& points, const VisibilitySettings& settings);

/// Runs the enabled stages in the paper's order. Throws Error(bad_argument) for a bad camera or
/// settings and Error(bad_input) for attribute arrays of the wrong length. An empty cloud gives an
/// empty result.
VisibilityResult compute_visibility(const Camera& camera, const PointsView& points,
                                    const VisibilitySettings& settings = {});

// ---- Fast path: the visible mask alone, for many views and many points ---------------------------
class VisibilityScratch;
namespace detail {
struct ScratchBuffers;
ScratchBuffers& buffers(VisibilityScratch& scratch);
}  // namespace detail

/// Per-view working memory that compute_visible_mask reuses from call to call, so that a view
/// allocates nothing and never clears a whole image: about 13 bytes per pixel of the largest image
/// and 8 per point of the largest cloud it has seen (16 in surface mode, 24 with normals). Opaque,
/// with one invariant that compute_visible_mask keeps: between calls every per-pixel entry holds
/// its empty value (each call restores exactly the entries it wrote; a call that failed half-way
/// leaves it marked, and the next call clears it whole). One scratch per thread of the caller; a default-constructed one is
/// valid for any camera. Movable, not copyable.
class VisibilityScratch {
 public:
  VisibilityScratch() noexcept;
  ~VisibilityScratch();
  VisibilityScratch(VisibilityScratch&&) noexcept;
  VisibilityScratch& operator=(VisibilityScratch&&) noexcept;
  VisibilityScratch(const VisibilityScratch&) = delete;
  VisibilityScratch& operator=(const VisibilityScratch&) = delete;

  /// Bytes its buffers hold now.
  std::size_t bytes_held() const;
  /// Bytes compute_visible_mask makes a fresh scratch hold for one view of `width` x `height`
  /// pixels over `points` points in `mode` on `threads` threads (VisibilitySettings::threads: 0 =
  /// all cores), at the most (surface mode on several threads may hold less for a cloud without
  /// normals).
  static std::size_t bytes_needed(int width, int height, std::size_t points, VisibilityMode mode, int threads = 1);

 private:
  friend detail::ScratchBuffers& detail::buffers(VisibilityScratch& scratch);
  std::unique_ptr<detail::ScratchBuffers> buffers_;  ///< made by the first call
};

/// The `visible` mask of compute_visibility(camera, points, settings), equal entry for entry (the
/// tests compare them on every kind of scene), without the depth buffer, pixel masks or inserted
/// points that compute_visibility also returns. Fused passes over the points, split over
/// `settings.threads` threads: project + cull + back points + depth (a lock-free atomic min per
/// pixel) [+ the splat, each thread into a front image of its own, merged by min; or, where those
/// images would need too much memory, a pass of its own by bands of rows (splat_pass)], the
/// window test for each pixel winner, [the surface test]. The passes touch only the pixels the
/// points land on (or, when the window pass runs as an image pass, the rectangle they cover), so
/// a view costs O(points) rather than O(image); only the first call for an image size allocates
/// the per-pixel buffers. Faster when the points are in spatial order (spatial_order). `visible`
/// must hold one entry per point. Stage 1 runs inside the projection pass and its time is counted
/// in ms_depth, as is the splat's where that pass splats; the bands' in ms_surface.
/// Throws as compute_visibility does.
VisibilityStats compute_visible_mask(const Camera& camera, const PointsView& points,
                                     const VisibilitySettings& settings, std::span<std::uint8_t> visible,
                                     VisibilityScratch& scratch);

/// A permutation that puts points close in space close in memory: the order of their 3D Morton
/// (Z-order) codes on a 2^21 grid over the bounding box, ties by index; unusable points (NaN or
/// infinite coordinates) last. `order[j]` is the original
/// index of the j-th point in the new order. Reorder a cloud once and every later view projects
/// neighbouring points into neighbouring pixels, which keeps the per-pixel buffers in cache.
std::vector<std::uint32_t> spatial_order(std::span<const Vec3f> positions);

/// The cloud in the given order: out[j] = in[order[j]] for every attribute (extra properties too);
/// the origin is kept.
PointCloud reorder_points(const PointCloud& cloud, std::span<const std::uint32_t> order);

/// Median distance from a point to its nearest other point (exact, over the whole cloud; points at
/// distance 0, duplicates, are skipped), over `samples` points drawn with `seed` (all of them when
/// `samples` >= the cloud's size); deterministic. Points with non-finite coordinates are neither
/// drawn nor neighbours. Costs one streaming pass over the points (a few ms per million; more
/// only for clouds far from a surface, such as a volume) and memory for the sample only. 0 for
/// fewer than 2 usable points, or when every usable point lies at one spot. The pass runs on
/// `threads` threads (0 = all cores, 1 = the calling thread); the answer does not depend on it.
inline constexpr std::size_t kSpacingSamples = 2048;  ///< estimate_point_spacing's default sample
inline constexpr std::uint64_t kSpacingSeed = 1;      ///< and its default seed
double estimate_point_spacing(std::span<const Vec3f> positions, std::size_t samples = kSpacingSamples,
                              std::uint64_t seed = kSpacingSeed, int threads = 0);

}  // namespace pointvis
