// Normals for clouds that have none (LiDAR and photogrammetry scans): principal component analysis
// over each point's nearest neighbours, then a sign chosen so the normals face a viewpoint.
//
// The paper (section 2.2) assumes every point carries a normal, which its back-point test (2.4,
// V . N < 0) needs. Its own normal formula (2.6, Figure 5, four_neighbour_normal in visibility.h)
// works on screen neighbours of a gap pixel; for raw 3D points without a view, the usual estimate
// is the direction of least spread of the neighbourhood, used here.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "pointvis/camera.h"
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
  /// from the scanner (give toward_viewpoint instead). Costs a second, single-threaded pass (on a
  /// shuffled million-point sphere about 1.2 times the estimate's time on one thread) and about
  /// 100 bytes per point while it runs.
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
  /// Worker threads: 0 = std::thread::hardware_concurrency(). The result does not depend on it
  /// (each point's normal is computed from the same neighbours by the same arithmetic).
  /// Must be in [0, kMaxNormalThreads].
  int threads = 0;
};

inline constexpr int kMinNormalNeighbours = 3;
inline constexpr int kMaxNormalNeighbours = 1000;
inline constexpr int kMaxNormalThreads = 1024;

struct NormalEstimate {
  /// One unit normal per usable position; (0, 0, 0), "no normal" (PointCloud), for a position with a
  /// NaN or infinite coordinate, which keeps its slot and is no other point's neighbour.
  std::vector<Vec3f> normals;
  /// Points with a NaN or infinite coordinate (their normal is (0, 0, 0)).
  std::size_t unusable = 0;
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

/// For every point p: the k nearest neighbours (limited by `radius`) through a KD-tree built over
/// `positions` (nanoflann, no copy of the points); their covariance about their mean; the normal
/// is the eigenvector of its smallest eigenvalue, oriented as `settings.orientation` says.
/// Multi-threaded over points (all but the propagation of consistent_outward); deterministic
/// whatever the thread count. No global state: concurrent calls are safe. Empty input: empty result.
/// Throws Error(bad_argument) for k outside [3, 1000], a negative, NaN or infinite radius, threads
/// outside [0, 1024], a non-finite viewpoint used by toward_viewpoint, or 2^32 - 1 points or more.
/// Points with a NaN or infinite coordinate are left out (NormalEstimate::unusable).
NormalEstimate estimate_normals(std::span<const Vec3f> positions, const NormalSettings& settings = {});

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

/// Flips every normal with dot(n, viewpoint - p) < 0; returns how many it flipped. Zero normals and
/// points at the viewpoint are left as they are. Spans of unequal length are a programmer error.
std::size_t orient_normals_toward(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d viewpoint);

/// Flips every normal with dot(n, p - center) < 0; returns how many it flipped.
std::size_t orient_normals_away_from(std::span<const Vec3f> positions, std::span<Vec3f> normals, Vec3d center);

}  // namespace pointvis
