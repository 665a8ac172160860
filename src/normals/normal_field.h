// Internal: what estimate_normals computes besides the normals, for the orientation steps that
// need it (normals_for_visibility), and the sign propagation they share.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "pointvis/normals.h"
#include "pointvis/visibility.h"

namespace pointvis::detail {

/// Neighbours per point kept for the orientation graph: the nearest 6 (of the k used for the fit)
/// join a sampled surface into one piece without bridging far across gaps.
inline constexpr std::size_t kGraphDegree = 6;
inline constexpr std::uint32_t kNoNeighbour = std::numeric_limits<std::uint32_t>::max();

/// What estimate_normal_field keeps or measures beyond the estimate.
struct FieldRequest {
  /// The orientation graph (NormalField::graph).
  bool graph = false;
  /// The layer thickness (NormalField::layer_thickness).
  bool layers = false;
  /// Per point, its `neighbours` nearest (NormalField::neighbours); 0 = none.
  std::size_t neighbours = 0;
  /// Where given, the points of an even sample (every sample_step(n)-th point of the grid's
  /// order) are fitted first and handed over, the others' entries still zero: where it answers
  /// false, the field is that sample alone (no graph, no layers, no neighbours), else the other
  /// points are fitted too, to the same field as without it.
  std::function<bool(const NormalEstimate& sample)> go_on_after_sample;
};

/// The sample of FieldRequest::go_on_after_sample: every sample_step(n)-th of n points, at most
/// every 16th and at least 8192 points where the cloud has them.
inline std::size_t sample_step(std::size_t n) { return std::clamp<std::size_t>(n / 8192, 1, 16); }

struct NormalField {
  NormalEstimate estimate;
  /// With FieldRequest::graph: per point, its kGraphDegree nearest other points (kNoNeighbour
  /// where fewer).
  std::vector<std::uint32_t> graph;
  /// With FieldRequest::layers: estimate.thickness widened by layers (widen_by_layers, on the
  /// estimate's own grids).
  std::vector<float> layer_thickness;
  /// With FieldRequest::neighbours = m: point i's m nearest, itself included, ascending by
  /// (distance, index), at [i * m, (i + 1) * m), from the estimate's own queries; the point itself
  /// fills the rest of a list where the cloud has fewer finite points, and the list of a point with
  /// a NaN or infinite coordinate.
  std::vector<std::uint32_t> neighbours;
};

/// The cloud's own measures for the surface tolerance and splats, into `s`: its thickness, their
/// median and its spacings (VisibleMasksSettings::normals_follow_cloud, and the orientation votes,
/// which always take them). `cloud` must outlive `s`'s use.
inline void take_cloud_measures(VisibilitySettings& s, const CloudNormals& cloud) {
  s.point_thickness = cloud.thickness;
  s.thickness_median = cloud.thickness_median;
  s.point_spacings = cloud.spacing;
}

/// estimate_cloud_normals where its surface fit applies (noise wider than the estimate's
/// neighbourhoods average out: CloudNormals::positions holds the points moved onto the surface);
/// elsewhere an empty CloudNormals, after fitting no more than the estimate's sample
/// (FieldRequest::go_on_after_sample), which is what decides; `progress` then hears the estimate's
/// total as its last report. For clouds whose normals are given
/// (pipeline/given_cloud.cpp), where only a fitted estimate is kept.
CloudNormals estimate_noisy_cloud_normals(std::span<const Vec3f> positions, const VisibilityNormalsSettings& settings = {},
                                          const NormalProgress& progress = {});

/// estimate_normals, keeping or measuring what `want` asks for.
NormalField estimate_normal_field(std::span<const Vec3f> positions, const NormalSettings& settings,
                                  const NormalProgress& progress, const FieldRequest& want);

/// Which graph edges may carry a sign, and how large a piece may grow.
struct PropagationLimits {
  /// Edges between normals at more than acos(min_abs_cos) are cut (creases); 0 keeps every edge.
  float min_abs_cos = 0;
  /// With positions: edges whose direction leaves either end's tangent plane by more than
  /// asin(max_off_plane) are cut (they cross a thin part instead of running along the surface);
  /// 1 keeps every edge.
  float max_off_plane = 1;
  std::span<const Vec3f> positions;
  /// With positions: per point, the surface's thickness (NormalEstimate::thickness). An edge is
  /// only cut as off-plane when its offset along the normals also exceeds 3 x the two points'
  /// thicknesses together: on a noisy surface neighbours lie off each other's planes by the noise.
  std::span<const float> thickness;
  /// Pieces stop growing at this many points (patches of bounded size); 0 = unbounded.
  std::size_t max_piece = 0;
};

struct PieceSigns {
  std::vector<std::uint32_t> piece;  ///< per point, numbered from 0 in order of each piece's lowest index
  std::vector<std::uint8_t> flip;    ///< per point: 1 where its normal must flip to agree with its piece
  std::uint32_t count = 0;
};

/// Whether the edge i - j may carry a sign under `limits` (crease and thin-part cuts; the size
/// cap aside).
bool edge_allowed(const PropagationLimits& limits, std::span<const Vec3f> normals, std::uint32_t i, std::uint32_t j);

/// An edge of propagate_signs in 8 bytes, so that the edges of 10^6 points (about 3.5 million)
/// take 28 MB in each of the sort's arrays rather than 42 (a 32-bit key and both ends). From the
/// top: the complement of the weight's bits 0-29 (a weight |n_i . n_j| is a float in [0, 1], whose
/// bits 30 and 31 are 0, so the complement orders the edges by falling weight), one bit for
/// whether the two normals point apart (their sign relation, so the forest need not fetch them
/// again), then the edge's slot in the graph, i * kGraphDegree + k for the k-th neighbour of point
/// i, which names both ends. 33 bits of slot cover 1.4 x 10^9 points; a larger cloud takes the
/// bits it needs from the weight's lowest, so that only its nearly equal weights tie (and keep
/// their edge order).
struct EdgeLayout {
  int slot_bits = 33, weight_bits = 30;
  /// For a graph of `slots` entries (n * kGraphDegree; no memory holds 2^62).
  explicit EdgeLayout(std::size_t slots)
      : slot_bits(std::clamp(static_cast<int>(std::bit_width(slots)), 33, 62)), weight_bits(63 - slot_bits) {}
  std::uint64_t edge(float weight, bool apart, std::size_t slot) const {
    const std::uint32_t falling = ~std::bit_cast<std::uint32_t>(weight) & 0x3FFFFFFFu;
    return (std::uint64_t{falling >> (30 - weight_bits)} << (slot_bits + 1)) | (std::uint64_t{apart} << slot_bits) | slot;
  }
  /// The sort key: weight_bits bits, smaller for a heavier edge.
  std::uint64_t key(std::uint64_t e) const { return e >> (slot_bits + 1); }
  std::size_t slot(std::uint64_t e) const { return static_cast<std::size_t>(e & ((std::uint64_t{1} << slot_bits) - 1)); }
  std::uint8_t apart(std::uint64_t e) const { return static_cast<std::uint8_t>((e >> slot_bits) & 1); }
};

/// Kruskal's maximum spanning forest of the graph under weight |n_i . n_j| (edges by falling
/// weight, ties by edge index), each point's sign kept relative to its piece's root by a
/// union-find with parity. Points with a zero normal join nothing. The edges are weighed on
/// `threads` threads (0 = all cores); the forest is grown on one, so the answer is the same.
PieceSigns propagate_signs(std::span<const Vec3f> normals, std::span<const std::uint32_t> graph,
                           const PropagationLimits& limits, int threads = 1);

/// One camera's votes on the signs of pieces: the points `camera` sees (compute_visible_mask of
/// `points` under `settings`, into `seen`) add +1 to their piece's vote where their normal faces
/// the camera, -1 where it faces away (0 edge-on). The voting pass of orient_pieces_toward_views
/// and orient_for_cameras.
void add_view_votes(const Camera& camera, const PointsView& points, const VisibilitySettings& settings,
                    std::span<const Vec3f> normals, std::span<const std::uint32_t> piece, std::span<std::uint8_t> seen,
                    VisibilityScratch& scratch, std::span<std::int64_t> votes);

/// The checks of orient_toward_sensors's sensor arguments, for `points` points: one sensor index
/// per point, each naming a sensor, every sensor position finite. Error(bad_argument) starting
/// with `who` otherwise. normals_for_visibility runs them before its estimate, so that a bad
/// argument fails before the long part.
void check_sensor_arguments(const char* who, std::size_t points, std::span<const Vec3d> sensors,
                            std::span<const std::uint32_t> sensor_of_point);

}  // namespace pointvis::detail
