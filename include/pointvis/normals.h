// Normals for clouds that have none (LiDAR and photogrammetry scans): principal component analysis
// over each point's nearest neighbours, then a sign chosen so the normals face a viewpoint.
//
// The paper (section 2.2) assumes every point carries a normal, which its back-point test (2.4,
// V . N < 0) needs. Its own normal formula (2.6, Figure 5, four_neighbour_normal in visibility.h)
// works on screen neighbours of a gap pixel; for raw 3D points without a view, the usual estimate
// is the direction of least spread of the neighbourhood, used here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/visibility.h"
#include "pointvis/vec.h"

namespace pointvis {

/// How the sign of each normal is chosen (PCA gives a line, not a direction).
enum class NormalOrientation {
  /// dot(n, viewpoint - p) >= 0: faces the scanner or camera at `NormalSettings::viewpoint`.
  /// The right choice for a scan taken from one known place (a terrestrial LiDAR station). With
  /// the eye of the camera the cloud will be seen from, every point passes that view's back-point
  /// test (paper 2.4), so that stage removes nothing and the depth and window stages decide.
  toward_viewpoint,
  /// Neighbours agree, and the whole faces outward: signs are propagated from point to point along
  /// a minimum spanning tree of the neighbour graph (each point joined to its 6 nearest, edges
  /// between nearly parallel normals first: Hoppe et al. 1992, section 3.3), then each connected
  /// piece is turned as a whole so that most of its normals face away from the bounding-box
  /// centre. Outward everywhere on a closed object, concavities included, where away_from_center
  /// fails (on the bundled dragon it gets about 30 % of the signs wrong). An open scan comes out
  /// consistent, on the side the vote picks; a room scanned from inside comes out facing away
  /// from the scanner (give toward_viewpoint instead). The tree is built by Kruskal's algorithm
  /// (a sort of the 6n edges and a union-find): about a third of the estimate's time, and about
  /// 50 bytes per point while it runs, on memory the fits have freed (`pointvis normals` on 10^6
  /// points peaks at 148 MB, 96 MB with `--orient none`). For visibility from known cameras,
  /// normals_for_visibility below does better than any one global sign.
  consistent_outward,
  /// dot(n, p - c) >= 0 with c the centre of the bounding box, point by point: outward for a
  /// convex object, wrong in every concavity; cheap. The box centre rather than the mean: scans
  /// are denser near the scanner, which would pull a mean toward it.
  away_from_center,
  /// The sign the eigen solver gives: arbitrary though deterministic. For callers that orient
  /// the normals themselves.
  none,
};

/// Settings of estimate_normals. Defaults suit a scan with roughly even spacing.
struct NormalSettings {
  /// Neighbourhood size: the k points nearest to p, p itself included (it is its own nearest).
  /// 16 averages out noise of a few percent of the point spacing (0.1 % of the size of the test
  /// shapes tilts 99 % of the normals by under 5 degrees) while the neighbourhood stays about
  /// sqrt(16 / pi) = 2.3 point spacings in radius, so it seldom reaches across an edge.
  /// Must be in [kMinNormalNeighbours, kMaxNormalNeighbours].
  int k = 16;
  /// 0: the k nearest, however far. > 0: only those of the k nearest within `radius` (world
  /// units, distance <= radius), so isolated points are not fitted to far-away surfaces; a point
  /// left with fewer than 3 is degenerate (see NormalEstimate). Must be finite and >= 0.
  double radius = 0;
  /// The default needs no viewpoint and is outward for objects; scans from one place should say
  /// where the scanner stood (toward_viewpoint).
  NormalOrientation orientation = NormalOrientation::consistent_outward;
  /// The scanner or camera position for toward_viewpoint (world units); ignored otherwise.
  /// Must be finite when used.
  Vec3d viewpoint;
  /// Worker threads, as VisibilitySettings::threads: 0 = all cores, 1 = the calling thread only.
  /// The result does not depend on it (each point's normal is computed from the same neighbours
  /// by the same arithmetic). Must be in [0, kMaxNormalThreads].
  int threads = 0;
  /// Neighbourhood scales tried where the k nearest are not flat: 1 = the k nearest only (the
  /// classic estimate). With s > 1, a point whose k nearest are not flat (their spread across the
  /// fitted plane above 0.3 of their spread along it, as when noise spans several point spacings) is fitted
  /// again to the k nearest of every 4th, 16th, ... point (each scale doubles the radius), up to
  /// s scales, and keeps the flattest fit. Clean samples stay at the first scale (but for creases).
  /// Flat neighbourhoods that look like a scan line (a strip, or a sheet spread along the sensor's
  /// rays by range noise: less even than a disk) try the coarser scales too, and take the first
  /// flat one whose normal disagrees with theirs (estimate_normals.cpp says by how much).
  /// Ignored (1) when `radius` > 0. Must be in [1, kMaxNormalScales].
  int scales = 6;
};

inline constexpr int kMinNormalNeighbours = 3;
inline constexpr int kMaxNormalNeighbours = 1000;
inline constexpr int kMaxNormalThreads = 1024;
inline constexpr int kMaxNormalScales = 8;

/// Progress of a long estimate: `done` of `total` points. Called from the worker threads, one
/// call at a time (the library serialises them), about every 4096 points.
using NormalProgress = std::function<void(std::size_t done, std::size_t total)>;

struct NormalEstimate {
  /// One normal per position: unit, except the zero vector for a position with a NaN or infinite
  /// coordinate (it has no neighbourhood, and is nobody's neighbour).
  std::vector<Vec3f> normals;
  /// Per point: the thickness of the surface around it, the root-mean-square distance of the
  /// fitted neighbourhood from its plane (world units): the noise where the surface is flat, more
  /// at creases and on curved parts seen at a coarse scale. 0 for degenerate points.
  std::vector<float> thickness;
  /// Per point: the local point spacing, from the density of the fitted neighbourhood (k points
  /// within the distance r of the farthest, over pi r^2): the median nearest-neighbour distance a
  /// random sample of that density has (estimate_point_spacing's measure, but local), world units.
  /// Follows density that varies over the cloud (a LiDAR scan's range falloff, sparse scan lines).
  /// 0 where fewer than 2 neighbours.
  std::vector<float> spacing;
  /// Points with a NaN or infinite coordinate (zero normal, thickness and spacing 0).
  std::size_t without_position = 0;
  /// Points whose neighbourhood does not define a plane: fewer than 3 neighbours (a cloud of
  /// 1 or 2 points, or `radius` leaving too few), or neighbours all on one line or one spot
  /// (spread across the line below 1e-4 of the spread along it). Their normal is the orientation
  /// direction (toward the viewpoint / away from the box centre / +z for `none`), made
  /// perpendicular to the line when they lie on one; +z when that direction is zero.
  /// consistent_outward may then flip it to agree with its neighbours.
  std::size_t degenerate = 0;
  /// consistent_outward only (empty otherwise): per point, the connected piece of the neighbour
  /// graph it was oriented with, numbered from 0. A piece's normals flip together or not at all.
  std::vector<std::uint32_t> piece;
};

/// For every point p: the k nearest neighbours (exact; limited by `radius`) from a hierarchy of
/// uniform grids over the points (about 16 bytes per point); their covariance about their mean,
/// in double; the normal is the eigenvector of its smallest eigenvalue (closed form), at the
/// flattest of `settings.scales` scales, oriented as `settings.orientation` says. Where the k
/// nearest are very flat (noise far below their radius, as on a clean sample of a mesh), the normal
/// is refitted with the nearer neighbours weighted more, so that it follows the point's own part of
/// a bending surface rather than the average over the k (estimate_normals.cpp). Multi-threaded
/// over points through the library's thread pool (all of it, the orientation's union-find
/// aside); deterministic whatever the thread count. No global state: concurrent calls are safe.
/// Empty input: empty result. `progress` (may be empty) hears about the estimate's progress.
/// Throws Error(bad_argument) for k outside [3, 1000], a negative, NaN or infinite radius, threads
/// outside [0, 1024], scales outside [1, 8], a non-finite viewpoint used by toward_viewpoint, or
/// 2^32 - 1 points or more.
NormalEstimate estimate_normals(std::span<const Vec3f> positions, const NormalSettings& settings = {},
                                const NormalProgress& progress = {});

/// The sign check consistent_outward cannot make on an open surface (a wall, a room, terrain):
/// its vote "away from the box centre" turns a wall seen from the front to face away when the
/// box centre lies in front of it, and then back-point removal hides the whole wall. For each
/// voting camera (below), the points it sees (surface mode without back-point removal, so that the splats keep
/// far-side points showing through gaps from voting) vote per piece: +1 when the normal faces
/// that camera, -1 when not. A piece with more
/// -1 than +1 votes is flipped as a whole. On a closed object the visible points face the camera
/// when the normals face outward, so a correctly oriented object is left alone. `piece` is
/// NormalEstimate::piece. A long camera list votes in part: every (size / max_views)-th camera
/// from the first (every camera when that is below 2; max_views 0 = all), about max_views of them,
/// enough votes per piece at a small part of a batch's time. Returns the number of points flipped.
/// Throws as compute_visible_mask for a
/// bad camera, and Error(bad_argument) for spans of unequal length.
std::size_t orient_pieces_toward_views(std::span<const Vec3f> positions, std::span<Vec3f> normals,
                                       std::span<const std::uint32_t> piece, std::span<const Camera> cameras,
                                       std::size_t max_views = 16);

/// Turns each normal to face the sensor that measured its point: normal i is negated where it
/// points away from sensors[sensor_of_point[i]] (positions and sensors in one frame). A zero or
/// non-finite normal is left as it is. Returns the number turned. Throws Error(bad_argument) for
/// spans of unequal length, a sensor index out of range or a sensor position not finite.
std::size_t orient_toward_sensors(std::span<const Vec3f> positions, std::span<Vec3f> normals,
                                  std::span<const Vec3d> sensors, std::span<const std::uint32_t> sensor_of_point);

// ---- Normals for visibility from known cameras ------------------------------------------------------

/// How normals_for_visibility turns estimated normals for the cameras that will look at the cloud.
/// Back-point removal (paper 2.4) needs each normal to face the side its surface is seen from;
/// what matters for a view is whether a surface faces *that* camera, which no global rule knows
/// for open surfaces, floors and objects standing on them. Measured in docs/accuracy.md.
enum class ViewOrientation {
  /// The default. The cloud is cut into patches of consistently oriented normals (the spanning
  /// forest of consistent_outward, with edges cut at creases of more than 60 degrees, edges that
  /// leave the tangent plane by more than 30 degrees (crossing a thin part), and pieces capped at
  /// `patch_points`); for each view, the points it sees without back-point removal vote per
  /// patch, and a patch with more votes facing away is turned; a patch with no evidence, neither
  /// its own votes nor its neighbours', is looked at again by a pass whose splats follow the
  /// normals' tangent planes (a floor seen at a grazing angle, which the first pass's
  /// camera-facing disks hide behind its own nearer points). A view's normals depend on that view
  /// alone.
  patch_votes,
  /// Every normal turned toward the camera: back-point removal removes nothing, and only the
  /// normals' angles (the tolerance's widening) are used.
  toward_camera,
  /// consistent_outward, then orient_pieces_toward_views with all the cameras given at once: the
  /// rule before issue 11. A view's normals depend on the other cameras.
  batch_votes,
  /// Each point's normal turned toward the sensor that measured it (`sensor_positions`,
  /// `sensor_of_point`): right for a scan when the file says where it was taken from.
  toward_sensors,
};

struct VisibilityNormalsSettings {
  /// k, scales, threads of the estimate; its orientation is ignored (the ViewOrientation decides).
  NormalSettings estimate;
  ViewOrientation orientation = ViewOrientation::patch_votes;
  /// patch_votes: the largest patch, in points; > 0. Small enough that one patch seldom spans a
  /// surface and the floor it stands on; large enough to gather votes.
  std::size_t patch_points = 2000;
  /// toward_sensors: the sensor positions, and per point the index of its sensor. The positions are
  /// in the frame of the points given to estimate_cloud_normals; compute_visible_masks takes them
  /// in world coordinates, as its cameras (PointsView::origin added to the points). From files:
  /// read_sensor_positions and sensor_of_each_point (camera_io.h).
  std::span<const Vec3d> sensor_positions;
  std::span<const std::uint32_t> sensor_of_point;
};

/// The part of normals_for_visibility that depends on the cloud alone, computed once per cloud.
struct CloudNormals {
  ViewOrientation orientation = ViewOrientation::patch_votes;
  /// Unit (zero for non-finite positions); consistent within each patch (patch_votes), toward
  /// each point's sensor (toward_sensors), consistently outward (batch_votes), arbitrary sign
  /// otherwise.
  std::vector<Vec3f> normals;
  std::vector<std::uint32_t> patch;  ///< patch_votes: per point; batch_votes: the piece
  std::uint32_t patches = 0;
  /// patch_votes: neighbouring patches (a < b) and how their normals relate across their border:
  /// the count of neighbour pairs whose normals agree minus those that disagree (edges at creases
  /// and across thin parts left out). A patch's view votes are its own plus its neighbours',
  /// signed by this relation, so that a patch the view barely sees (the far side just behind a
  /// silhouette) follows the patches beside it that the view sees well.
  struct PatchLink {
    std::uint32_t a, b;
    std::int32_t relation;
  };
  std::vector<PatchLink> links;
  std::vector<std::uint32_t> patch_sizes;  ///< patch_votes: points per patch
  /// Per point, for VisibilitySettings::point_thickness: the larger of NormalEstimate::thickness
  /// and the spread across the surface at up to 4 coarser scales (every 4th, 16th, ... point,
  /// each doubling the radius; curvature fitted away by a quadratic height field, robust to
  /// outliers, counted only where the neighbourhood is still flat there), which takes in layers of
  /// one surface farther apart than the finest neighbourhood reaches (a fused scan's frames out of
  /// register); each held to 3 x the cloud's median (so that creases and thin parts, whose spread
  /// is geometry rather than noise, keep a tight tolerance). The patches and `isolated` use the
  /// finest thickness alone.
  std::vector<float> thickness;
  /// The median of `thickness`'s positive entries, for VisibilitySettings::thickness_median.
  double thickness_median = 0;
  /// Per point: NormalEstimate::spacing held to 4 times its median (an outlier's nearest lie far
  /// away: surface_rule.h, kMaxSpacingOverCloud), for VisibilitySettings::point_spacings. With
  /// patch_votes, the smallest positive float (the smallest splat) for the isolated points below
  /// and for the points lying off their neighbours' surface (the median distance from the tangent
  /// planes of their 6 nearest above 3 times the spacing and thickness around them: an outlier a
  /// few spacings in front of the surface), so that their disks do not hide what lies behind.
  std::vector<float> spacing;
  /// patch_votes: per point, 1 where it is isolated, far from every neighbour compared with the
  /// spacing and thickness of the surface around it (an outlier); orient_for_cameras turns such a
  /// point away from its one camera, so that it does not occlude the surface, and its spacing
  /// above is the smallest positive float, so that its splat is the smallest; whether the camera
  /// sees it is decided apart (orient_for_cameras, seen_isolated). Empty otherwise.
  std::vector<std::uint8_t> isolated;
  /// Where the cloud's noise spans more than the estimate's neighbourhood averages out (the median
  /// thickness against the median spacing of the estimate on an even sample of the points, 1 in 16
  /// at most): per point, its position moved across the surface onto a quadratic fit to the
  /// neighbours within 2 noise deviations (48 at least; where that holds more than 64, the fit of
  /// its nearest point in an even subsample of that many), twice (along the surface it stays
  /// where it was); the normals (each fitted point's that of its fit's plane), patches, thickness
  /// and spacing above are estimated on these positions, and the visibility passes should run on
  /// them (compute_visible_masks does). Empty otherwise (a clean cloud): use the cloud's own
  /// positions.
  std::vector<Vec3f> positions;
  /// With `positions`: per point, its `neighbours_per_point` nearest among them (itself included),
  /// point i's at [i * neighbours_per_point, (i + 1) * neighbours_per_point). Along the surface a
  /// noisy point is off its true place by about the noise, so whether a view sees it is decided
  /// with these neighbours (compute_visible_masks: the majority of their answers). Empty otherwise.
  std::vector<std::uint32_t> neighbours;
  std::uint32_t neighbours_per_point = 0;
  std::size_t degenerate = 0, without_position = 0;
};

/// Estimates the normals and prepares their orientation. The answer depends on where the points
/// are, not on their order: it is worked out in an order of the points' own (by position) and comes
/// back in the order given, so a shuffled copy of a cloud gets the same estimate, point for point
/// (up to points at exactly the same position). Throws as estimate_normals, and
/// Error(bad_argument) for patch_points 0 or, with toward_sensors, sensor arrays that do not fit
/// the cloud (an index out of range, a non-finite position).
CloudNormals estimate_cloud_normals(std::span<const Vec3f> positions, const VisibilityNormalsSettings& settings = {},
                                    const NormalProgress& progress = {});

/// The normals visibility from `cameras` uses: `cloud` turned as its orientation says. One camera
/// for one view (patch_votes, toward_camera); batch_votes takes the whole batch; toward_sensors
/// ignores the cameras. patch_votes runs one visibility pass per camera (`settings`, in surface
/// mode on the positions alone, so neither back-point removal nor the angle widening uses the
/// signs in question; a patch none of whose points nor neighbours any view sees is turned away
/// from a single camera; its point_spacing and point_thickness should be the cloud's);
/// with several cameras their votes add up (of more than 16, every (size / 16)-th votes). `flipped` (may be null) gets how many normals differ
/// from `cloud.normals`. `scratch` (may be null) is the caller's per-thread working memory for the
/// passes (compute_visible_mask). `seen_isolated` (may be null) gets, with patch_votes and one
/// camera, per point 1 where an isolated point (CloudNormals::isolated) is seen in that camera's
/// voting pass (in front of the surface, or against the background): turned away, the point is
/// hidden in the view's own pass, and the caller may call it visible after that pass (as
/// compute_visible_masks does); all 0 otherwise. Throws as compute_visible_mask, and
/// Error(bad_argument) for a cloud of another size.
std::vector<Vec3f> orient_for_cameras(const CloudNormals& cloud, std::span<const Vec3f> positions,
                                      std::span<const Camera> cameras, const VisibilitySettings& settings = {},
                                      std::size_t* flipped = nullptr, VisibilityScratch* scratch = nullptr,
                                      std::vector<std::uint8_t>* seen_isolated = nullptr);

/// The same cloud in another order (reorder_points, spatial_order): out[j] = in[order[j]] for
/// every per-point array, on all cores. Throws Error(bad_argument) for an index out of range.
CloudNormals reorder_cloud_normals(const CloudNormals& cloud, std::span<const std::uint32_t> order);

/// Flips every normal with dot(n, viewpoint - p) < 0; returns how many it flipped. Zero normals and
/// points at the viewpoint are left as they are. Throws Error(bad_argument) for spans of unequal
/// length.
std::size_t orient_normals_toward(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d viewpoint);

/// Flips every normal with dot(n, p - center) < 0; returns how many it flipped. Throws as above.
std::size_t orient_normals_away_from(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d center);

}  // namespace pointvis
