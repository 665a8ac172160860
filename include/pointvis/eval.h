// Measuring visibility operators against ground truth (issue 3): ray-cast truth on the mesh the
// points were sampled from, scores of a predicted mask against it, a fixed set of views, and an
// image that shows where an operator is wrong.
//
// Masks are per-point std::uint8_t arrays as in visibility.h: nonzero = set, one entry per point.
// Pixel rule, depth and camera conventions: camera.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/normals.h"
#include "pointvis/point_cloud.h"
#include "pointvis/render.h"
#include "pointvis/visibility.h"

namespace pointvis {

// ---- Ground truth -------------------------------------------------------------------------------

struct GroundTruthSettings {
  /// Tolerance as a fraction of the mesh's bounding-box diagonal. A point is truly visible when it
  /// lands in the image (pixel_of, the operators' own rule) and nothing on the mesh crosses
  /// the segment from the camera to the point except within `relative_tolerance x diagonal` of the
  /// point itself. Sampled points lie on their triangle up to float rounding (about 6e-8 of the
  /// coordinates' magnitude); Embree's hit distance errs by a few float ulps of the ray length
  /// (about 3e-7 of the diagonal at framing distance), divided by the cosine of the incidence angle.
  /// 1e-4 is 300 times that head-on and still above it at a cosine of 1/100, and about 5 times below
  /// the median nearest-neighbour distance of a million points on the dragon (4.8e-4 of its
  /// diagonal): a surface a point spacing in front of a point is never taken for its own.
  /// Measured on 100k points of the dragon over the 8 views of `pointvis eval`: 1e-5 instead marks
  /// 0.3 % fewer points visible, 1e-3 1.2 % more; mean F1s move in the third decimal.
  double relative_tolerance = 1e-4;
  /// Worker threads for the rays; 0 = all cores (as `threads` everywhere in the library).
  int threads = 0;
};

/// An Embree 3 scene of one mesh, built once and cast against from any number of views.
/// Cameras may be perspective (rays from the eye) or orthographic (rays along the view direction
/// from the camera's plane); lens distortion moves pixels, not rays, so it only enters through the
/// in-image test. A mesh without triangles occludes nothing.
class RayCaster {
 public:
  /// Throws Error(bad_input) for a non-finite vertex or a triangle index out of range (naming the
  /// triangle), and for an Embree device or scene failure (with Embree's own message).
  explicit RayCaster(const Mesh& mesh);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// Per point: 1 = truly visible (rule in GroundTruthSettings). Points need not lie on the mesh; a
  /// point off the surface is visible when the segment to it is free. Throws Error(bad_argument) for
  /// a bad camera or settings, Error(bad_input) when Embree reports an error.
  std::vector<std::uint8_t> visible(const Camera& camera, std::span<const Vec3f> points,
                                    const GroundTruthSettings& settings = {}) const;

  /// Bounding-box diagonal of the mesh's vertices (0 for an empty mesh): the tolerance's unit.
  double diagonal() const;

  /// Per ray i (origin[i], unit direction[i]): the distance along it to the first surface hit, or
  /// +infinity when it meets nothing. What a range sensor measures (simulate_lidar_scan,
  /// render_depth in scan_simulation.h). `origins` holds one entry per ray, or a single entry
  /// shared by every ray (one sensor position). Throws Error(bad_argument) for other lengths or a
  /// non-finite origin or direction, Error(bad_input) when Embree reports an error.
  std::vector<float> first_hits(std::span<const Vec3f> origins, std::span<const Vec3f> directions,
                                int threads = 0) const;

 private:
  struct Scene;
  std::unique_ptr<Scene> scene_;
};

/// RayCaster(mesh).visible(camera, points, settings), for a single view.
std::vector<std::uint8_t> ray_cast_visibility(const Mesh& mesh, const Camera& camera,
                                              std::span<const Vec3f> points,
                                              const GroundTruthSettings& settings = {});

// ---- Scores -------------------------------------------------------------------------------------

/// Point-level confusion counts of a predicted visible flag against the truth.
/// Empty cases are defined so that a perfect answer always scores 1:
///   precision = tp / (tp + fp), 1 when nothing is predicted visible (no false claim made);
///   recall    = tp / (tp + fn), 1 when nothing is truly visible (nothing to find);
///   f1        = 2 precision recall / (precision + recall), 0 when both are 0;
///   accuracy  = (tp + tn) / all points, 1 for no points.
/// Accuracy counts every point, those outside the view too (true negatives for every operator),
/// so it rises with the share of the cloud out of view; F1 does not.
struct VisibilityScores {
  std::size_t true_positives = 0, false_positives = 0, false_negatives = 0, true_negatives = 0;
  double precision = 1, recall = 1, f1 = 1, accuracy = 1;
};

/// Throws Error(bad_argument) when the spans differ in length.
VisibilityScores score_visibility(std::span<const std::uint8_t> predicted,
                                  std::span<const std::uint8_t> truth);

/// Pixel-level scores, for operators that keep one point per pixel (the paper's rule, section 2.5).
/// A pixel *displays* the nearest (least camera z, then lowest index) predicted-visible point that
/// lands in it, as a 1-pixel depth-tested rendering would; for a one-point-per-pixel operator
/// that is its only point. A pixel is *covered* when at least one truly visible point lands in it.
///   pixel_precision = displayed pixels whose point is truly visible / displayed pixels (1 if none);
///   pixel_recall    = those pixels / covered pixels (1 if none covered);
///   recall_ceiling  = covered pixels / truly visible points in the image (1 if none): the most
///                     point recall any one-point-per-pixel operator can reach;
///   density         = truly visible points in the image / covered pixels (0 if none): the
///                     on-screen point density, 1 / recall_ceiling.
struct PixelScores {
  std::size_t displayed_pixels = 0;
  std::size_t displayed_visible = 0;  ///< displayed pixels whose displayed point is truly visible
  std::size_t covered_pixels = 0;
  std::size_t truly_visible = 0;      ///< truly visible points that land in the image
  double pixel_precision = 1, pixel_recall = 1, recall_ceiling = 1, density = 0;
};

/// `positions` are the points the operator saw. Throws Error(bad_argument) for a bad camera or
/// spans of different lengths.
PixelScores score_pixels(const Camera& camera, std::span<const Vec3f> positions,
                         std::span<const std::uint8_t> predicted, std::span<const std::uint8_t> truth);

// ---- Views --------------------------------------------------------------------------------------

/// `count` look-at cameras around the box, each framing its bounding sphere (frame_bounds: the
/// sphere fits the field of view) and looking at its centre, up = +y (the models are y-up).
/// Directions: a Fibonacci sphere with +y as the pole,
///   y_i = 1 - (2i + 1) / count,  phi_i = i * pi * (3 - sqrt(5)),
///   d_i = (sqrt(1 - y_i^2) cos phi_i, y_i, sqrt(1 - y_i^2) sin phi_i),  i = 0 .. count-1,
/// evenly spread, deterministic, never exactly at a pole (|y_i| <= 1 - 1/count). Throws
/// Error(bad_argument) for count < 0, bad sizes or fov, or an empty box.
std::vector<Camera> sphere_views(const Bounds& box, int count, int width, int height, double fov_y_deg = 40);

/// `count` close-ups, where the points are sparse on screen: the directions of sphere_views
/// turned by half a golden angle (phi_i = (i + 1/2) * pi * (3 - sqrt(5))), the eye at
/// `distance_fraction` of the framing distance from the centre but never inside the box (at least
/// 1.05 times the distance from the centre to the box's surface along d_i), looking at the centre.
/// Parts of the model then lie outside the image or behind the camera.
std::vector<Camera> close_up_views(const Bounds& box, int count, int width, int height, double fov_y_deg = 40,
                                   double distance_fraction = 1.0 / 3.0);

// ---- Error image --------------------------------------------------------------------------------

struct ErrorImageSettings {
  Rgb8 true_positive{130, 160, 130};   ///< grey-green, shaded (diffuse only)
  Rgb8 false_negative{30, 90, 235};    ///< blue: visible but missed
  Rgb8 false_positive{235, 30, 30};    ///< red: claimed visible, truly hidden (seen through a gap)
  Rgb8 background{255, 255, 255};
  int splat_size = 1;        ///< pixels across, true positives
  /// Pixels across, false negatives and false positives. Larger than splat_size makes single
  /// errors easier to spot, at the price of areas no longer in proportion to counts.
  int error_splat_size = 1;
};

/// Three layers, each drawn with draw_points:
/// 1. true positives, shaded from their normals (flat without normals), with the depth test;
/// 2. false negatives in flat blue (depth-tested among themselves) over the true positives, so that
///    every miss shows, also the one in a pixel that holds a found point (as one point per pixel
///    must miss): a miss is truly visible, so no visible surface lies in front of it, and deciding
///    such a pixel by depth would turn on differences far below the point spacing;
/// 3. false positives in flat red *without* a depth test, on top of everything: they are truly
///    hidden, so a depth test would hide exactly the errors the picture is for.
/// Throws as draw_points does, and Error(bad_argument) for masks of the wrong length.
Image error_image(const Camera& camera, const PointsView& points, std::span<const std::uint8_t> predicted,
                  std::span<const std::uint8_t> truth, const ErrorImageSettings& settings = {});

// ---- Operators ----------------------------------------------------------------------------------

/// A visibility operator of the library under a name.
struct NamedOperator {
  std::string name;
  VisibilitySettings settings;
  /// For a cloud without normals, run on normals estimated once per cloud and turned for each
  /// view as `orientation` says (normals.h, estimate_cloud_normals and orient_for_cameras), as
  /// `pointvis visible` does unless told --no-estimate-normals.
  bool estimates_missing_normals = false;
  ViewOrientation orientation = ViewOrientation::patch_votes;
  /// With estimated normals: the splats and the tolerance follow the cloud's local thickness and
  /// spacing (VisibleMasksSettings::normals_follow_cloud).
  bool follows_cloud = true;
};

/// The operators `pointvis eval` compares, in this order:
///   "paper"            the paper's rule, stages 1-3 (pixel mode), window k = `paper_k`; without
///                      normals stage 1 is skipped, as the paper has no other way;
///   "ours"             `pointvis visible --mode surface` with its defaults: surface mode with the
///                      library's settings, normals estimated when the cloud has none;
///   "paper-cull-depth" pixel mode, stages 1-2 only: one point per pixel after back-point removal,
///                      the reference issue 3 quotes (0.72 point precision on the vertex dragon);
///   "in-view"          the trivial baseline: every point that lands in the image is visible (no
///                      stage runs). An operator that does not beat it is not working.
std::vector<NamedOperator> standard_operators(double paper_k = WindowFilterSettings{}.k);

/// The alternatives to "ours" that docs/accuracy.md measures (EvalSettings::alternatives,
/// `pointvis eval --alternatives`), all surface mode on estimated normals:
///   "ours-global"        patch votes; splats and tolerance from the cloud's median spacing and
///                        the pixel footprint alone (no local thickness or spacing);
///   "ours-toward-camera" every normal turned toward the camera (no back-point removal);
///   "ours-batch-votes"   the rule before issue 11: consistent_outward, pieces turned by the votes
///                        of every view of the batch, global tolerance;
///   "ours-sensors"       (only with `with_sensors`) normals turned toward the sensor that measured
///                        each point, with thickness.
std::vector<NamedOperator> alternative_operators(bool with_sensors);

// ---- The evaluation (`pointvis eval`) -------------------------------------------------------------

inline constexpr int kMaxEvalViews = 1000;                  ///< sphere views, close-ups: each at most this
inline constexpr std::size_t kMaxEvalPoints = 100'000'000;  ///< sampled points at most (about 2.4 GB)

/// An operator given by its masks (another program's answers on the same points and cameras).
struct ExternalOperator {
  std::string name;     ///< letters, digits, '-', '_', '.'; unique among the operators
  std::string pattern;  ///< mask file per view (read_mask_file); "{view}" is replaced by the view index
};

/// What run_eval evaluates, on which views, and what it writes.
struct EvalSettings {
  /// Exactly one of: a triangle mesh (points sampled on it or its vertices, truth by ray casting),
  /// or a PLY whose 'visible' vertex property holds the truth for its one camera (`camera_files`).
  /// Or a scan case (load_scan_case, scan_simulation.h: simulated LiDAR, simulated fused RGB-D,
  /// real RGB-D frames): its points, views and truth (ray cast at each point's true hit, or each
  /// view's measured depth, which leaves some points unscored); the sampling, noise and view
  /// settings below then do not apply.
  std::string mesh;
  std::string labels;
  std::string scan;
  /// Mesh: `points` samples over the surface area (SampleSettings, face normals) with `seed`, or
  /// the mesh's vertices; in [1, kMaxEvalPoints].
  std::size_t points = 100000;
  bool vertices = false;
  std::uint64_t seed = 1;
  /// Mesh: Gaussian position noise, sigma per coordinate as a fraction of the bounding-box
  /// diagonal (the truth stays that of the exact points), >= 0; and a cloud one half of which is 10
  /// times denser than the other (nonuniform_subset in bench.h, keeping 1 in 10 points with x
  /// above the centre).
  double noise = 0;
  bool nonuniform = false;
  /// Mesh: the operators see the points without normals.
  bool remove_normals = false;
  /// Mesh or simulated scan: this fraction of outliers added (add_outliers in bench.h, with
  /// `seed`), their truth cast at their own position; in [0, 1].
  double outliers = 0;
  /// Also score alternative_operators() (after the standard ones).
  bool alternatives = false;
  /// The ray casting's tolerance (its `threads` is replaced by `threads` below).
  GroundTruthSettings truth;
  /// Worker threads of the ray casting and of the operators: 0 = all cores.
  int threads = 0;
  /// Views: every camera of these files first (each one camera or a list), then `sphere_views`
  /// sphere_views() and `close_ups` close_up_views() of `width` x `height` pixels and `fov_y_deg`
  /// around the points' bounding box (mesh only; each count in [0, kMaxEvalViews]).
  std::vector<std::string> camera_files;
  int sphere_views = 6;
  int close_ups = 2;
  int width = 1024, height = 1024;
  double fov_y_deg = 40;
  /// standard_operators(paper_k), then these.
  double paper_k = 20;
  std::vector<ExternalOperator> external;
  /// Folder for points.ply, cameras.json, eval.json, eval.md and index.html (written last, so a
  /// page that exists refers to images that exist); empty: nothing is written.
  std::string output_dir;
  /// With output_dir: error images per view and operator; their point size in pixels (0: the point
  /// spacing seen from the camera, per view, in [1, 16]); labels_V.ply and camera_V.json per view.
  bool images = true;
  int image_splat = 0;
  bool write_labels = false;
};

/// Where an operator of the report comes from.
struct EvalOperatorInfo {
  std::string name;
  std::string kind;  ///< "pixel", "surface" or "external"
  VisibilitySettings settings;           ///< library operators
  bool estimates_missing_normals = false;
  std::string masks;                     ///< external: the file pattern
};

struct EvalOperatorResult {
  VisibilityScores scores;
  PixelScores pixels;
  double ms = -1;     ///< the operator's own time for the view; -1 for external masks
  std::string image;  ///< error image file in the output folder; empty when none was written
};

struct EvalView {
  Camera camera;
  std::string kind;    ///< "camera", "sphere", "close-up"
  std::string source;  ///< the camera file, for kind "camera"
  std::size_t in_view = 0, truly_visible = 0;
  double density = 0, recall_ceiling = 1, ms_ground_truth = 0;
  int image_splat = 1;                        ///< error-image point size, pixels
  std::vector<EvalOperatorResult> operators;  ///< in the order of EvalReport::operators
};

/// What was evaluated, as eval.json's top-level keys say it.
struct EvalInput {
  std::string mesh, labels, scan;  ///< one of them
  std::size_t outliers = 0;     ///< outliers added
  std::size_t points = 0;
  bool vertices = false;
  std::size_t count = 0;        ///< sampled points (0 with vertices)
  std::uint64_t seed = 1;
  double noise = 0;
  bool nonuniform = false;
  bool normals = true;          ///< the operators saw normals
  double relative_tolerance = 0, tolerance = 0, diagonal = 0;  ///< mesh: the truth's tolerance
};

struct EvalReport {
  std::string title;        ///< what was evaluated (the mesh or labels file)
  std::string description;  ///< points, views, truth, in sentences
  EvalInput input;
  std::vector<EvalOperatorInfo> operators;
  std::vector<EvalView> views;
  std::vector<std::string> warnings;
  double ms_normal_estimate = -1;  ///< normals estimated once for the operators that do; -1: none
  ErrorImageSettings image_colours;
  bool images = false;             ///< error images were written
};

/// One operator's scores averaged over the views (min_f1: the least F1 of any view; ms over the
/// views it was timed in, `timed` false for external masks).
struct OperatorMeans {
  double precision = 0, recall = 0, f1 = 0, accuracy = 0, pixel_precision = 0, pixel_recall = 0, ms = 0;
  double min_f1 = 1;
  bool timed = false;
};
OperatorMeans operator_means(const EvalReport& report, std::size_t op);
double mean_density(const EvalReport& report);
double mean_recall_ceiling(const EvalReport& report);

/// Called once per view after it was scored, in view order.
using EvalViewCallback = std::function<void(const EvalReport& report, std::size_t view)>;

/// The evaluation: the points (sampled, noised, thinned as the settings say), the views, the truth
/// per view (ray cast, or the labels), every operator's masks through compute_visible_masks (the
/// library operators' normals estimated once for those that estimate them) and the external ones
/// read, their scores, error images, and (with output_dir) the files listed in EvalSettings.
/// Throws Error(bad_argument) for settings out of range or contradictory (both or neither of mesh
/// and labels, labels with other than one camera, a repeated or badly named external operator, a
/// pattern without {view} for several views, write_labels without output_dir), Error(bad_input)
/// for unreadable inputs or masks of the wrong length (naming the file), Error(write_failed).
EvalReport run_eval(const EvalSettings& settings, const EvalViewCallback& on_view = {});

// ---- Mask files ---------------------------------------------------------------------------------

/// A mask file: one line per point, "0" or "1" (what `pointvis visible --mask` writes); blank
/// trailing lines, "\r\n" and surrounding spaces are accepted. Throws Error(bad_input) naming the
/// file and line for anything else.
std::vector<std::uint8_t> read_mask_file(const std::string& path);
/// Writes a mask file atomically; Error(write_failed).
void write_mask_file(const std::string& path, std::span<const std::uint8_t> mask);
/// The text write_mask_file writes ("0\n" or "1\n" per point), for a writer of its own
/// (FileWriteQueue, files.h).
std::string mask_file_text(std::span<const std::uint8_t> mask);
/// A mask packed one bit per point: point i is bit (i % 8) of byte i / 8, least significant bit
/// first, ceil(N / 8) bytes (numpy.unpackbits(numpy.fromfile(f, numpy.uint8), bitorder='little')):
/// what `pointvis visible --mask-format bits` writes.
std::string pack_mask_bits(std::span<const std::uint8_t> mask);
/// The inverse: `points` entries of 0 or 1. Throws Error(bad_input) naming `source` unless
/// bytes.size() == ceil(points / 8).
std::vector<std::uint8_t> unpack_mask_bits(std::span<const std::byte> bytes, std::size_t points,
                                           const std::string& source);

}  // namespace pointvis
