// Normals for visibility from known cameras (normals.h, normals_for_visibility): estimated once per
// cloud, turned per view so that each surface faces the camera that sees it.
#include <algorithm>
#include <atomic>
#include <memory>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include "core/gather.h"
#include "core/median.h"
#include "normals/neighbour_grid.h"
#include "normals/normal_field.h"
#include "normals/surface_positions.h"
#include "pointvis/error.h"
#include "pointvis/normals.h"
#include "pointvis/pipeline.h"
#include "core/parallel_for.h"
#include "visibility/cell_order.h"
#include "visibility/surface_rule.h"

namespace pointvis {
namespace {

// Patches: edges between normals more than 60 degrees apart are creases (a floor meeting an
// object, the rim of a box), and an edge leaving either end's tangent plane by more than 30
// degrees crosses a thin part (from one side of a sheet to the other) rather than running along
// the surface. Both stop the sign from travelling. Chosen with `pointvis eval` on the training
// cases (docs/accuracy.md: 45 and 75 degrees, and no off-plane cut, scored lower).
constexpr float kCreaseCos = 0.5f;
constexpr float kMaxOffPlane = 0.5f;
constexpr std::size_t kMaxVotingViews = 16;
// A patch the tangent-plane pass (vote_on_tangent_planes) sees fewer points of than one
// neighbourhood of the estimate (NormalSettings::k's default) keeps no evidence: a sliver of the
// far side behind a silhouette, which the tolerance's widening lets through, is that small.
// Measured on the training cases (docs/accuracy.md, 2026-12-23 fifth pass): with no minimum the
// clean dragon without normals lost 0.0002 of F1 (back patches turned to face the camera), with
// 16 nothing.
constexpr std::int64_t kMinTangentPlaneVotes = 16;
// A camera-facing disk of radius kSurfaceSplatRadius spacings puts the surface around its point up
// to that radius x tan(angle of incidence) behind the disk, and the first pass's tolerance is at
// least kSurfaceToleranceSpacings spacings: a surface can only hide behind its own disks where
// tan > 5 / 2, |cos| below 1 / sqrt(1 + 2.5^2) = 0.371.
constexpr double kSelfHidingCos = 0.371;

// The voting pass's disks, of radius 2 spacings, leave holes in the surface they cover: for an
// even random sample of density rho, whose spacing (the median nearest-neighbour distance) is
// 0.47 / sqrt(rho), a share exp(-pi rho (0.94 / sqrt(rho))^2) = exp(-2.78) = 6 % of the area
// behind is covered by no disk, and the far side of an object shows through there. Its points
// seen so vote their patch to face the camera (on the cow without normals, a far-flank patch of
// 2,000 points all in view, 71 of them seen, every vote the wrong way), and the view's pass, its
// signs turned, then sees those points through the same holes (on the cow, 1,500-2,200 false
// positives per view, scattered over the flank). A patch the pass sees less than kMinSeenShare
// of is not seen, only seen through: its votes are dropped, and its neighbours' pull or the
// no-evidence rule below decides it. Its points at a grazing angle (|cos| < kSelfHidingCos,
// where the pass's disks may hide their own surface) count as seen where the pass sees them and
// are left out of the share's base, so that a floor seen at a grazing angle keeps its votes. A
// patch with fewer than kSeenSharePoints face-on points in view is judged with the patches it is
// linked to (CloudNormals::links), whose points it lies among: alone, one seen point of a few
// is a large share (a plane seen through a nearer one kept 1,237 of its 40,000 points seen
// through, its small patches' votes pulling the large ones; test
// NormalsForVisibility.ASheetSeenThroughTheGapsOfANearerOneDoesNotVote). Measured on the 36
// accuracy cases (docs/accuracy.md, "Votes seen through gaps on 2026-12-24"): +0.0355 in all
// (cow-no-normals 0.9582 -> 0.9642, bunny-noise-0.001 0.9535 -> 0.9622), none down. With every
// patch judged alone: +0.0232 (0.05: +0.0168; 0.2: +0.0273, the LiDAR scans down by 0.0002);
// every patch with its links: +0.0199 (the cow's far flank borders the near one at the
// silhouette). Without leaving out the grazing points the floors lost (ground-a-no-normals
// -0.0077 at 0.05); larger disks in the voting pass instead hid the floors at grazing angles
// (ground-a-no-normals -0.0069 with 1.5 x the radius).
constexpr double kMinSeenShare = 0.1;
constexpr std::int64_t kSeenSharePoints = 256;

// Drops the votes of the patches that `camera`'s voting pass (`seen`) saw less than kMinSeenShare
// of their face-on points in view of (above).
void drop_votes_seen_through_gaps(const CloudNormals& cloud, std::span<const Vec3f> positions, const Camera& camera,
                                  std::span<const std::uint8_t> seen, std::span<std::int64_t> votes, int threads) {
  const TowardsCamera towards = towards_camera(camera);
  const std::size_t patches = votes.size(), n = positions.size();
  // Per patch: seen points, face-on points in view; counted per thread slot (parallel_for.h), one
  // array each (allocated once, not per range: a cloud of 10^8 points has 50,000 patches), summed
  // after. Where parallel_ranges makes a single call on the calling thread, that is slot 0.
  constexpr std::size_t kGrain = 1 << 15;
  const bool one_call = runs_on_calling_thread(n, threads, kGrain);
  const auto slots = static_cast<std::size_t>(one_call ? 1 : resolved_threads(threads));
  std::vector<std::int64_t> counts(2 * patches * slots, 0);
  parallel_ranges(n, threads, kGrain, [&](std::size_t begin, std::size_t end) {
    std::int64_t* my_seen = &counts[2 * patches * (one_call ? 0 : static_cast<std::size_t>(thread_slot()))];
    std::int64_t* my_face_on = my_seen + patches;
    for (std::size_t i = begin; i < end; ++i) {
      const std::uint32_t p = cloud.patch[i];
      my_seen[p] += seen[i];
      const Vec3f v = towards(positions[i]), normal = cloud.normals[i];
      const double vv = dot(v, v), nn = dot(normal, normal), vn = dot(v, normal);
      const bool grazing = !(nn > 0 && vv > 0 && vn * vn >= kSelfHidingCos * kSelfHidingCos * vv * nn);
      if (!grazing && pixel_of(camera, to_double(positions[i])) >= 0) ++my_face_on[p];
    }
  });
  std::vector<std::int64_t> seen_in(patches, 0), face_on(patches, 0);
  for (std::size_t slot = 0; slot < slots; ++slot)
    for (std::size_t p = 0; p < patches; ++p) {
      seen_in[p] += counts[2 * patches * slot + p];
      face_on[p] += counts[2 * patches * slot + patches + p];
    }
  std::vector<std::int64_t> seen_around = seen_in, face_on_around = face_on;
  for (const CloudNormals::PatchLink& link : cloud.links) {
    seen_around[link.a] += seen_in[link.b];
    face_on_around[link.a] += face_on[link.b];
    seen_around[link.b] += seen_in[link.a];
    face_on_around[link.b] += face_on[link.a];
  }
  for (std::size_t p = 0; p < patches; ++p) {
    const bool alone = face_on[p] >= kSeenSharePoints;
    const double seen_share_base = static_cast<double>(alone ? face_on[p] : face_on_around[p]);
    if (static_cast<double>(alone ? seen_in[p] : seen_around[p]) < kMinSeenShare * seen_share_base) votes[p] = 0;
  }
}

// A surface seen at a grazing angle (a floor from a camera a few degrees above it) is hidden from
// the voting pass, which runs on the positions alone: each point's splat is a disk facing the
// camera at the point's depth, and at 3 degrees the floor one splat radius beyond a point lies 20
// radii behind it, far past the tolerance. Whole patches of such a floor then get no vote, and a
// patch without evidence is turned away from its one camera, so the view's own pass (whose splats
// follow the tangent planes: splat_slope) hides, as back points, a floor it would see (ground-a,
// 3 degrees up: 5,075 of the view's 5,512 misses). So the patches without evidence, neither their
// own votes nor their neighbours' (`decision` 0), get a second look where they are seen at a
// grazing angle (|cos| < kSelfHidingCos: only there can the first pass's disks have hidden them):
// a pass with the estimated normals, whose splats lie in the tangent planes and whose tolerance
// widens with the angle, back-point removal off as in the first (neither the slopes nor the
// widening depend on the signs in question). Where it sees at least kMinTangentPlaneVotes of a
// patch's grazing points, their votes decide for it. It runs on those points and on the ones the
// first pass saw, which are what can hide them (the others lie behind the seen surface): on a
// sphere of 10^6 points a view's turning took 106 -> 150 ms, 260 ms with the pass over every
// point (BM_OrientForOneViewMillionPoints, one thread, this shared machine), the training cases'
// F1 the same to within 1e-5. Only for patches without evidence: the widening lets the far side's
// first points behind a silhouette through, which is why the first pass runs without normals;
// measured (docs/accuracy.md), this pass's votes for every patch the first pass saw less than a
// tenth as much of took the clean dragon from 0.9531 to 0.9466, for every patch with a decision
// below one vote to 0.9531 but the cow from 0.9575 to 0.9574.
void vote_on_tangent_planes(const CloudNormals& cloud, std::span<const Vec3f> positions, const Camera& camera,
                            const VisibilitySettings& pass, std::span<const std::uint8_t> first_seen,
                            VisibilityScratch& scratch, std::vector<double>& decision) {
  const TowardsCamera towards = towards_camera(camera);
  const std::size_t n = positions.size();
  std::vector<std::uint8_t> asked(n, 0);
  std::vector<std::int64_t> asked_in(cloud.patches, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (decision[cloud.patch[i]] != 0) continue;
    const Vec3f v = towards(positions[i]), normal = cloud.normals[i];
    const double vv = dot(v, v), nn = dot(normal, normal), vn = dot(v, normal);
    // |cos| < kSelfHidingCos, without the square roots.
    if (nn > 0 && vv > 0 && vn * vn < kSelfHidingCos * kSelfHidingCos * vv * nn) {
      asked[i] = 1;
      ++asked_in[cloud.patch[i]];
    }
  }
  // A patch with fewer such points than the pass must see of it cannot be decided by it.
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (asked[i] && asked_in[cloud.patch[i]] < kMinTangentPlaneVotes) asked[i] = 0;
    any = any || asked[i];
  }
  if (!any) return;
  std::vector<std::uint32_t> subset;
  for (std::size_t i = 0; i < n; ++i)
    if (asked[i] || first_seen[i]) subset.push_back(static_cast<std::uint32_t>(i));
  const std::vector<Vec3f> sub_positions = detail::gathered(positions, subset, pass.threads);
  const std::vector<Vec3f> sub_normals = detail::gathered(cloud.normals, subset, pass.threads);
  std::vector<float> sub_thickness, sub_spacing;
  VisibilitySettings sub = pass;
  if (!pass.point_thickness.empty()) {
    sub_thickness = detail::gathered(pass.point_thickness, subset, pass.threads);
    sub.point_thickness = sub_thickness;
  }
  if (!pass.point_spacings.empty()) {
    sub_spacing = detail::gathered(pass.point_spacings, subset, pass.threads);
    sub.point_spacings = sub_spacing;
  }
  std::vector<std::uint8_t> seen(subset.size());
  compute_visible_mask(camera, PointsView{sub_positions, sub_normals, {}}, sub, seen, scratch);
  std::vector<std::int64_t> votes(cloud.patches, 0), count(cloud.patches, 0);
  for (std::size_t j = 0; j < subset.size(); ++j) {
    const std::uint32_t i = subset[j];
    if (!seen[j] || !asked[i]) continue;
    const float facing = dot(cloud.normals[i], towards(positions[i]));
    votes[cloud.patch[i]] += facing > 0 ? 1 : (facing < 0 ? -1 : 0);
    ++count[cloud.patch[i]];
  }
  for (std::uint32_t p = 0; p < cloud.patches; ++p)
    if (decision[p] == 0 && count[p] >= kMinTangentPlaneVotes) decision[p] = static_cast<double>(votes[p]);
}

void check(const VisibilityNormalsSettings& s, std::size_t points) {
  if (s.orientation == ViewOrientation::patch_votes && s.patch_points == 0)
    throw_bad_argument("normals for visibility: patch_points = 0; expected a patch size of at least 1 point");
  if (s.orientation == ViewOrientation::toward_sensors)
    detail::check_sensor_arguments("normals for visibility (toward_sensors)", points, s.sensor_positions, s.sensor_of_point);
}

// A point's thickness is its neighbourhood's spread across the fitted plane: the noise where the
// surface is smooth, but also the geometry where it is not (a crease, a thin part, a curved part
// fitted at a coarse scale), where a wider tolerance only lets the far side through. The noise of
// a scan varies slowly (with range, from frame to frame), the geometry's excess is local: each
// thickness is held to kNoiseSpread times the cloud's median, which is about 0 on clean samples
// and the noise on noisy ones. Chosen on the training cases (docs/accuracy.md): without the clamp
// clean clouds lost up to 0.01 of F1; 2 and 3 scored alike, 3 kept more of the fused scans' layers.
constexpr float kNoiseSpread = 3;

// Holds each thickness to kNoiseSpread times the cloud's median and returns that median (which the
// clamp leaves as it was: it lowers only values above it).
double clamp_to_the_clouds_noise(std::vector<float>& thickness) {
  const double median = detail::median_of_positive(thickness);
  if (median == 0) return 0;
  const float limit = kNoiseSpread * static_cast<float>(median);
  for (float& t : thickness) t = std::min(t, limit);
  return median;
}

// Isolated points (outliers, as photogrammetry leaves scattered in the volume) are far from any
// neighbour compared with the spacing of the surface around them: in front of it, their splats
// (as wide as the span of their far neighbours) and their pixels would hide it. A point is
// isolated when its nearest neighbour is more than kIsolatedSpacings times the median, over its
// kGraphDegree nearest, of the larger of their spacing and their thickness (a noisy layer is as
// thick as its noise, and the tails of the noise lie that far out). For an even random sample of
// the surface, whose median nearest-neighbour distance is the spacing, the chance of a nearest
// neighbour beyond c spacings is 2^(-c^2): none at 6. Measured (docs/accuracy.md, 2026-12-23):
// against the spacing alone, 3 flagged 900 of the noisy bunny's 20000 points and 4 one, 6 none
// of the small cases' but 1 % noise on 100k points lost 0.0085 of F1 (its tails flagged); with
// the thickness, no noisy case moved and 150 of the small bunny's 200 outliers are flagged.
constexpr float kIsolatedSpacings = 6;

// An outlier a few spacings from the surface has neighbours close enough not to be isolated, but
// it lies off their surface: its splat, a disk of the surface's size floating in front of it, hid
// the points behind (dragon-outliers-0.01: a third of its 1,000 outliers, and 5,566 truly visible
// surface points over its 8 views). A point whose median distance from its kGraphDegree nearest's
// tangent planes exceeds kOffSurfaceSpacings times the same local scale keeps its own pixel but
// splats the smallest disk. Measured on the 36 accuracy cases (docs/accuracy.md, "Outliers off the
// surface on 2026-12-24"): 2 scored +0.0119 and +0.0049 on the two outlier cases without normals
// but lidar-a -0.0015; 3 scored +0.0096 and +0.0031, no case down by more than 0.0002. Shrinking
// the splat alone beat treating such a point as isolated (turned away from the camera): with 2,
// fused-b lost 0.0049 that way, its layers a few spacings apart, and 0 this way.
constexpr float kOffSurfaceSpacings = 3;

// The isolated points (returned), with their splats and those of the points off their neighbours'
// surface the smallest there is (in `spacing`).
std::vector<std::uint8_t> isolated_points(std::span<const Vec3f> positions, std::span<const Vec3f> normals,
                                          std::span<const std::uint32_t> graph, std::span<const float> thickness,
                                          std::vector<float>& spacing, int threads) {
  std::vector<std::uint8_t> isolated(positions.size(), 0), off_surface(positions.size(), 0);
  // Each point's answer is its own (the spacings change only below): on the threads.
  parallel_ranges(positions.size(), threads, 1 << 14, [&](std::size_t begin, std::size_t end) {
    float around[detail::kGraphDegree], off_plane[detail::kGraphDegree];
    for (std::size_t i = begin; i < end; ++i) {
      const std::uint32_t* row = &graph[i * detail::kGraphDegree];
      std::size_t count = 0;
      for (std::size_t m = 0; m < detail::kGraphDegree; ++m) {
        const std::uint32_t j = row[m];
        if (j == detail::kNoNeighbour) continue;
        around[count] = std::max(spacing[j], thickness[j]);
        off_plane[count] = std::abs(dot(positions[i] - positions[j], normals[j]));  // the sign does not matter
        ++count;
      }
      if (count == 0) continue;
      std::nth_element(around, around + count / 2, around + count);
      const float local = around[count / 2];
      if (!(local > 0)) continue;
      if (length(positions[i] - positions[row[0]]) > kIsolatedSpacings * local) {
        isolated[i] = 1;
        continue;
      }
      std::nth_element(off_plane, off_plane + count / 2, off_plane + count);
      if (off_plane[count / 2] > kOffSurfaceSpacings * local) off_surface[i] = 1;
    }
  });
  // Their splats the smallest there is (half a pixel: splat_depth.h, disk_of): a spacing of 0
  // would mean "the cloud's" (surface_rule.h, spacing_of).
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (isolated[i] || off_surface[i]) spacing[i] = std::numeric_limits<float>::min();
  return isolated;
}


// The neighbours whose answers decide a noisy point's (CloudNormals::neighbours): those of its
// fit, at most kVoteNeighbours (measured in docs/accuracy.md, 2026-12-23, fourth pass).
constexpr std::size_t kVoteNeighbours = 32;

// What estimate_cloud_normals asks of each estimate: the layers, the graph where there are
// patches, `neighbours` nearest per point.
detail::FieldRequest with_layers(bool graph, std::size_t neighbours) {
  detail::FieldRequest request;
  request.graph = graph;
  request.layers = true;
  request.neighbours = neighbours;
  return request;
}

// The edges between patches that the patches' limits allow (not at a crease, not across a thin
// part), summed per pair of patches: +1 where the two normals agree, -1 where they disagree.
std::vector<CloudNormals::PatchLink> patch_links(const detail::PropagationLimits& limits, std::span<const Vec3f> normals,
                                                 std::span<const std::uint32_t> patch, std::span<const std::uint32_t> graph,
                                                 int threads) {
  struct Pair {
    std::uint64_t key;
    std::int32_t relation;
  };
  // The edges of each block of points on the threads, then all of them by pair (the sums below do
  // not depend on the order within a pair).
  constexpr std::size_t kBlock = 1 << 16;
  std::vector<std::vector<Pair>> per_block((normals.size() + kBlock - 1) / kBlock);
  parallel_ranges(per_block.size(), threads, 1, [&](std::size_t first, std::size_t last) {
    for (std::size_t block = first; block < last; ++block) {
      std::vector<Pair>& out = per_block[block];
      for (std::size_t i = block * kBlock; i < std::min(normals.size(), (block + 1) * kBlock); ++i) {
        const Vec3f ni = normals[i];
        if (ni == Vec3f{}) continue;
        for (std::size_t slot = 0; slot < detail::kGraphDegree; ++slot) {
          const std::uint32_t j = graph[i * detail::kGraphDegree + slot];
          if (j == detail::kNoNeighbour || patch[j] == patch[i] ||
              !detail::edge_allowed(limits, normals, static_cast<std::uint32_t>(i), j))
            continue;
          const float c = dot(ni, normals[j]);
          const std::uint32_t a = std::min(patch[i], patch[j]), b = std::max(patch[i], patch[j]);
          out.push_back({(std::uint64_t{a} << 32) | b, c > 0 ? 1 : -1});
        }
      }
    }
  });
  std::vector<Pair> pairs;
  for (const std::vector<Pair>& block : per_block) pairs.insert(pairs.end(), block.begin(), block.end());
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.key < y.key; });
  std::vector<CloudNormals::PatchLink> links;
  for (std::size_t k = 0; k < pairs.size();) {
    std::int32_t sum = 0;
    std::size_t e = k;
    for (; e < pairs.size() && pairs[e].key == pairs[k].key; ++e) sum += pairs[e].relation;
    if (sum != 0)
      links.push_back({static_cast<std::uint32_t>(pairs[k].key >> 32), static_cast<std::uint32_t>(pairs[k].key), sum});
    k = e;
  }
  return links;
}

}  // namespace

namespace {

// estimate_cloud_normals on the points in the order given; with `only_noisy`, an empty CloudNormals
// once the sample shows that the surface fit does not apply (estimate_noisy_cloud_normals).
CloudNormals estimate_in_given_order(std::span<const Vec3f> positions, const VisibilityNormalsSettings& settings,
                                     const NormalProgress& given_progress, bool only_noisy) {
  // A noisy cloud is estimated more than once (the sample, then the moved points): each estimate
  // counts its points from 0, and the caller hears only the counts that rise.
  // Where it stops at the sample (only_noisy), the step is done: its total is reported.
  std::size_t reported = 0, reported_total = 0;
  NormalProgress progress;
  if (given_progress)
    progress = [&](std::size_t done, std::size_t total) {
      if (done < reported) return;
      reported = done;
      reported_total = total;
      given_progress(done, total);
    };
  const auto stop_here = [&] {
    if (given_progress && reported_total > 0 && reported < reported_total) given_progress(reported_total, reported_total);
    return CloudNormals{};
  };
  NormalSettings estimate = settings.estimate;
  const bool patches = settings.orientation == ViewOrientation::patch_votes;
  estimate.orientation = settings.orientation == ViewOrientation::batch_votes ? NormalOrientation::consistent_outward
                                                                              : NormalOrientation::none;
  // Whether the cloud is noisier than the estimate's neighbourhood averages out (surface_positions
  // below) is decided on an even sample of the estimate, its median thickness and spacing: for a
  // noisy cloud the rest of an estimate on the points as they are would be thrown away. Measured
  // on 10^6 dragon points with noise of 0.5 % of the diagonal (2 threads): the whole estimate there
  // took 3.9 s, the sample 0.47 s. The sample's medians are not the whole cloud's (the noise 0.4 %
  // apart there), which moves the fit's subsample and so a few percent of the masks
  // (docs/accuracy.md, 2026-12-24: the noisy cases' F1 within -0.0015 and +0.0033); a clean
  // cloud's estimate is the same as in one pass (the test NormalField.*).
  const auto k = static_cast<std::size_t>(estimate.k);
  double noise = 0, sample_spacing = 0;
  detail::FieldRequest first = with_layers(patches, 0);
  first.go_on_after_sample = [&](const NormalEstimate& sample) {
    noise = detail::median_of_positive(sample.thickness);
    sample_spacing = detail::median_of_positive(sample.spacing);
    return !only_noisy && !detail::surface_fit_applies(noise, sample_spacing, k);
  };
  detail::NormalField field = detail::estimate_normal_field(positions, estimate, progress, first);
  if (only_noisy && !detail::surface_fit_applies(noise, sample_spacing, k)) return stop_here();
  CloudNormals out;
  // A cloud noisier than the estimate's neighbourhood averages out is seen on its surface
  // (surface_positions.cpp): the points moved across it, the thickness, spacing and neighbour graph
  // estimated again there (the thickness left is what the fit did not take out), and each fitted
  // point's normal that of its fit's plane, whose neighbourhood spans the noise rather than the 16
  // nearest (docs/accuracy.md, 2026-12-23, fourth pass: dragon-noise-0.01 0.8173 -> 0.8220,
  // dragon-noise-0.005-1m 0.8993 -> 0.9016 against the estimate's normals on the moved points).
  detail::SurfaceFit fit;
  if (detail::surface_fit_applies(noise, sample_spacing, k)) {
    fit = detail::surface_positions(positions, noise, sample_spacing, k, estimate.threads);
    // Too few points to fit: the cloud as it is, as a clean one.
    if (fit.positions.empty()) {
      if (only_noisy) return stop_here();
      field = detail::estimate_normal_field(positions, estimate, progress, with_layers(patches, 0));
    }
  }
  out.positions = std::move(fit.positions);
  if (!out.positions.empty()) {
    out.neighbours_per_point = static_cast<std::uint32_t>(std::min<std::size_t>(kVoteNeighbours, fit.fit_points));
    field = detail::estimate_normal_field(out.positions, estimate, progress, with_layers(patches, out.neighbours_per_point));
    for (std::size_t i = 0; i < fit.normals.size(); ++i)
      if (fit.normals[i] != Vec3f{}) field.estimate.normals[i] = fit.normals[i];
    out.neighbours = std::move(field.neighbours);
  }
  const std::span<const Vec3f> at = out.positions.empty() ? positions : std::span<const Vec3f>(out.positions);
  out.orientation = settings.orientation;
  out.degenerate = field.estimate.degenerate;
  out.without_position = field.estimate.without_position;
  out.thickness = std::move(field.estimate.thickness);
  clamp_to_the_clouds_noise(out.thickness);
  out.spacing = std::move(field.estimate.spacing);
  const double spacing_median = detail::median_of_positive(out.spacing);
  out.normals = std::move(field.estimate.normals);
  if (settings.orientation == ViewOrientation::batch_votes) {
    out.patch = std::move(field.estimate.piece);
    for (std::uint32_t p : out.patch) out.patches = std::max(out.patches, p + 1);
  } else if (patches) {
    detail::PropagationLimits limits;
    limits.min_abs_cos = kCreaseCos;
    limits.max_off_plane = kMaxOffPlane;
    limits.positions = at;
    limits.thickness = out.thickness;
    limits.max_piece = settings.patch_points;
    const detail::PieceSigns signs = detail::propagate_signs(out.normals, field.graph, limits, estimate.threads);
    for (std::size_t i = 0; i < out.normals.size(); ++i)
      if (signs.flip[i]) out.normals[i] = -out.normals[i];
    out.patch = signs.piece;
    out.patches = signs.count;
    out.links = patch_links(limits, out.normals, out.patch, field.graph, estimate.threads);
    out.patch_sizes.assign(out.patches, 0);
    for (std::uint32_t p : out.patch) ++out.patch_sizes[p];
    out.isolated = isolated_points(at, out.normals, field.graph, out.thickness, out.spacing, estimate.threads);
  } else if (settings.orientation == ViewOrientation::toward_sensors) {
    orient_toward_sensors(at, out.normals, settings.sensor_positions, settings.sensor_of_point);
  }
  // Each spacing held to kMaxSpacingOverCloud times the cloud's median (surface_rule.h says why);
  // the isolated points' (isolated_points) stay the smallest there is.
  const auto most = static_cast<float>(kMaxSpacingOverCloud * spacing_median);
  if (most > 0)
    for (float& s : out.spacing) s = std::min(s, most);
  // The tolerance's thickness takes in the layers (layer_thickness.cpp); the patches' limits and
  // the isolated points above keep the finest neighbourhood's, whose spread is the local noise.
  out.thickness_median = clamp_to_the_clouds_noise(field.layer_thickness);
  out.thickness = std::move(field.layer_thickness);
  return out;
}

}  // namespace

namespace {
template <class Cloud>
CloudNormals reordered(Cloud& cloud, std::span<const std::uint32_t> order, int threads);

// estimate_cloud_normals, or with `only_noisy` estimate_noisy_cloud_normals.
CloudNormals estimate_in_own_order(std::span<const Vec3f> positions, const VisibilityNormalsSettings& settings,
                                   const NormalProgress& progress, bool only_noisy) {
  check(settings, positions.size());
  // The estimate runs on the points in an order of their own (below), whatever the order
  // given, and the result comes back in the given order. Two reasons. Its answer depended on the
  // order: the coarser scales subsample every 4th, 16th, ... point of the neighbour grid's order,
  // whose ties go by index, and the patches grow in index order; shuffling a file moved a sampled
  // cow's mean F1 over 8 views between 0.9637 and 0.9655, a dragon's with 1 % noise between 0.8258
  // and 0.8352 (docs/accuracy.md, "The estimate in an order of its own"). And every step after the
  // neighbour search reads each point's neighbours in turn, which in a shuffled order (a sampled
  // mesh, merged scans) missed the cache: `pointvis visible` on 10^6 dragon points in random order
  // without normals, one view, 1.36-1.55 s before, 1.19-1.23 s after.
  // The order: by cells of 1/1024 of the box's longest side in Morton order (neighbours in space
  // near in memory), and within a cell by a hash of the coordinates (detail::cell_order). Ordered
  // within the cells by position as well (spatial_order), the same 36 cases scored 0.0079 lower in
  // sum (dragon-noise-0.01 0.8242, against 0.8258-0.8352 for the shuffles before; why was not
  // measured), with the hash within the range of the shuffles on each of the 5 cases measured
  // (0.8273 there).
  const int threads = settings.estimate.threads;
  const std::vector<std::uint32_t> order = detail::cell_order(positions, 10, true, threads);
  const std::vector<Vec3f> sorted = detail::gathered(positions, order, threads);
  VisibilityNormalsSettings sorted_settings = settings;
  std::vector<std::uint32_t> sorted_sensors;
  if (!settings.sensor_of_point.empty()) {
    sorted_sensors = detail::gathered(settings.sensor_of_point, order, threads);
    sorted_settings.sensor_of_point = sorted_sensors;
  }
  CloudNormals in_order = estimate_in_given_order(sorted, sorted_settings, progress, only_noisy);
  if (only_noisy && in_order.normals.empty()) return {};
  std::vector<std::uint32_t> place(order.size());
  for (std::size_t j = 0; j < order.size(); ++j) place[order[j]] = static_cast<std::uint32_t>(j);
  return reordered(in_order, place, threads);
}

}  // namespace

CloudNormals estimate_cloud_normals(std::span<const Vec3f> positions, const VisibilityNormalsSettings& settings,
                                    const NormalProgress& progress) {
  return estimate_in_own_order(positions, settings, progress, false);
}

CloudNormals detail::estimate_noisy_cloud_normals(std::span<const Vec3f> positions,
                                                  const VisibilityNormalsSettings& settings,
                                                  const NormalProgress& progress) {
  return estimate_in_own_order(positions, settings, progress, true);
}

std::vector<Vec3f> orient_for_cameras(const CloudNormals& cloud, std::span<const Vec3f> positions,
                                      std::span<const Camera> cameras, const VisibilitySettings& settings,
                                      std::size_t* flipped, VisibilityScratch* scratch,
                                      std::vector<std::uint8_t>* seen_isolated) {
  if (cloud.normals.size() != positions.size())
    throw_bad_argument("orient_for_cameras: normals for " + std::to_string(cloud.normals.size()) + " points, " +
                       std::to_string(positions.size()) + " positions; expected the cloud the normals were estimated for");
  std::vector<Vec3f> normals = cloud.normals;
  std::size_t changed = 0;
  if (seen_isolated) seen_isolated->assign(positions.size(), 0);
  switch (cloud.orientation) {
    case ViewOrientation::toward_sensors: break;
    case ViewOrientation::toward_camera:
      for (const Camera& camera : cameras.first(std::min<std::size_t>(cameras.size(), 1))) {
        const TowardsCamera towards = towards_camera(camera);
        for (std::size_t i = 0; i < normals.size(); ++i)
          if (dot(normals[i], towards(positions[i])) < 0) {
            normals[i] = -normals[i];
            ++changed;
          }
      }
      break;
    case ViewOrientation::batch_votes:
      changed = orient_pieces_toward_views(positions, normals, cloud.patch, cameras);
      break;
    case ViewOrientation::patch_votes: {
      if (cameras.empty() || positions.empty()) break;
      // What each camera sees without back-point removal (the normals' signs are in question),
      // in surface mode, whose splats keep far-side points seen through gaps from voting.
      VisibilitySettings s = settings;
      s.mode = VisibilityMode::surface;
      s.stages.back_points = false;
      // The thickness floor alone: a band as wide as the typical noise's lets the first points of
      // the far side behind a silhouette vote (VisibilitySettings::typical_thickness_band; the small
      // real RGB-D case of tests/eval/accuracy_regression_test.cpp fell from F1 0.989 to 0.966).
      s.typical_thickness_band = 0;
      s.point_spacing = spacing_for(s, positions);
      VisibilityScratch own_scratch;
      VisibilityScratch& passes = scratch ? *scratch : own_scratch;
      std::vector<std::uint8_t> seen(positions.size());
      std::vector<std::int64_t> votes(cloud.patches, 0);
      // The pass sees the points without normals: their signs are what is in question, and with
      // them the tolerance would widen at grazing angles (by up to 4x), most of all just behind a
      // silhouette, where the far side's first points would then be "seen" and vote their patch
      // the wrong way (a dense sphere in a 64-pixel image turned a whole band of the near side).
      const PointsView points{positions, {}, {}};
      // A long camera list (colorize's photos) votes in part: about kMaxVotingViews evenly strided
      // cameras give enough votes per patch at a small part of the batch's time.
      const std::size_t stride = std::max<std::size_t>(1, cameras.size() / kMaxVotingViews);
      std::vector<std::int64_t> camera_votes(cloud.patches);
      for (std::size_t c = 0; c < cameras.size(); c += stride) {
        std::fill(camera_votes.begin(), camera_votes.end(), 0);
        detail::add_view_votes(cameras[c], points, s, cloud.normals, cloud.patch, seen, passes, camera_votes);
        drop_votes_seen_through_gaps(cloud, positions, cameras[c], seen, camera_votes, s.threads);
        for (std::uint32_t p = 0; p < cloud.patches; ++p) votes[p] += camera_votes[p];
      }
      // Each patch decides on its votes plus its neighbours', signed by how their normals relate,
      // each neighbour's share in proportion to the border they share and all of them together
      // at most the patch's own size: a patch the view sees well decides for itself, one it
      // barely sees (a sliver of the far side within the tolerance behind a silhouette, whose
      // few votes all point the wrong way) follows the neighbours the view sees.
      std::vector<double> decision(votes.begin(), votes.end());
      std::vector<double> border(cloud.patches, 0);
      for (const CloudNormals::PatchLink& link : cloud.links) {
        border[link.a] += std::abs(link.relation);
        border[link.b] += std::abs(link.relation);
      }
      for (const CloudNormals::PatchLink& link : cloud.links) {
        const double sign = link.relation > 0 ? 1 : -1, weight = std::abs(link.relation);
        auto pull = [&](std::uint32_t to, std::uint32_t from) {
          const double size = static_cast<double>(cloud.patch_sizes[to]);
          const double v = std::clamp(static_cast<double>(votes[from]), -size, size);
          decision[to] += sign * v * weight / border[to];
        };
        pull(link.a, link.b);
        pull(link.b, link.a);
      }
      // A patch no voting view sees, nor any neighbour of it, has no evidence either way: its sign
      // is the propagation's guess. With one view, whose pass above found none of it visible, it is
      // turned to face away from that camera, so that back-point removal agrees with the pass (in
      // pixel mode it would otherwise show through the gaps of the near side).
      const bool one_view = cameras.size() == 1;
      if (one_view) vote_on_tangent_planes(cloud, positions, cameras[0], s, seen, passes, decision);
      // An isolated point the pass sees (a candidate there, with the smallest splat) lies in front
      // of the surface or against the background: seen, though turned away below.
      if (one_view && seen_isolated && !cloud.isolated.empty())
        for (std::size_t i = 0; i < positions.size(); ++i) (*seen_isolated)[i] = cloud.isolated[i] & seen[i];
      const TowardsCamera towards = towards_camera(cameras[0]);
      for (std::size_t i = 0; i < normals.size(); ++i) {
        const double d = decision[cloud.patch[i]];
        const bool flip = d < 0 || (d == 0 && one_view && dot(normals[i], towards(positions[i])) > 0);
        if (flip) {
          normals[i] = -normals[i];
          ++changed;
        }
      }
      break;
    }
  }
  // An isolated point is not a surface: turned away from the one camera, it is a back point,
  // so it wins no pixel (occludes nothing and enters no window) and its splat is the smallest
  // (its spacing, estimate_cloud_normals). The view's pass calls it hidden; seen_isolated above
  // says whether it is seen. Measured (docs/accuracy.md, 2026-12-23): turned toward the camera
  // where the voting pass sees it instead, 430 of the small bunny's 470 visible outliers were
  // found but they hid 350 more surface points (F1 +0.0007 there, -0.0010 on the cow).
  if (!cloud.isolated.empty() && cameras.size() == 1) {
    const TowardsCamera towards = towards_camera(cameras[0]);
    for (std::size_t i = 0; i < normals.size(); ++i)
      if (cloud.isolated[i]) {
        const bool was_changed = normals[i] != cloud.normals[i];
        normals[i] = -normalize(towards(positions[i]));
        const bool is_changed = normals[i] != cloud.normals[i];
        if (is_changed != was_changed) changed = is_changed ? changed + 1 : changed - 1;
      }
  }
  if (flipped) *flipped = changed;
  return normals;
}

namespace {

// reorder_cloud_normals's work on `cloud`, a const CloudNormals or one to consume: then each of its
// arrays is released as soon as its reordered copy is made, so that the whole cloud is not held
// twice (estimate_cloud_normals hands its estimate back in the order given this way). On
// `threads` (0 = all cores): a noisy cloud's estimate holds 32 neighbours a point, which took
// 0.5 s of one thread to renumber for 10^6 points.
template <class Cloud>
CloudNormals reordered(Cloud& cloud, std::span<const std::uint32_t> order, int threads) {
  constexpr bool kConsume = !std::is_const_v<Cloud>;
  const std::size_t points = cloud.normals.size();
  CloudNormals out;
  out.orientation = cloud.orientation;
  out.patches = cloud.patches;
  out.thickness_median = cloud.thickness_median;
  out.degenerate = cloud.degenerate;
  out.without_position = cloud.without_position;
  const std::uint32_t largest = order.empty() ? 0 : *std::max_element(order.begin(), order.end());
  auto take = [&](auto& from, auto& to) {
    if (from.empty()) return;
    if (largest >= from.size()) throw_bad_argument("reorder_cloud_normals: index " + std::to_string(largest) + " out of range");
    to = detail::gathered(from, order, threads);
    if constexpr (kConsume) std::remove_cvref_t<decltype(from)>().swap(from);
  };
  take(cloud.normals, out.normals);
  take(cloud.patch, out.patch);
  take(cloud.thickness, out.thickness);
  take(cloud.spacing, out.spacing);
  take(cloud.isolated, out.isolated);
  take(cloud.positions, out.positions);
  // The neighbours name points: renumbered, where `order` is a permutation.
  if (!cloud.neighbours.empty() && order.size() == points) {
    constexpr std::uint32_t kUnset = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> position_of(order.size(), kUnset);
    for (std::size_t j = 0; j < order.size(); ++j) position_of[order[j]] = static_cast<std::uint32_t>(j);
    const std::size_t k = cloud.neighbours_per_point;
    out.neighbours.resize(order.size() * k);
    std::atomic<bool> whole{true};
    parallel_ranges(order.size(), threads, std::size_t{1} << 12, [&](std::size_t begin, std::size_t end) {
      bool all = true;
      for (std::size_t j = begin; j < end; ++j)
        for (std::size_t m = 0; m < k; ++m) {
          const std::uint32_t to = position_of[cloud.neighbours[order[j] * k + m]];
          all = all && to != kUnset;
          out.neighbours[j * k + m] = to;
        }
      if (!all) whole = false;
    });
    if (whole) out.neighbours_per_point = cloud.neighbours_per_point;
    else out.neighbours.clear();
  }
  out.links = cloud.links;
  out.patch_sizes = cloud.patch_sizes;
  return out;
}

}  // namespace

CloudNormals reorder_cloud_normals(const CloudNormals& cloud, std::span<const std::uint32_t> order) {
  return reordered(cloud, order, 0);
}

VisibilityNormals normals_for_visibility(std::span<const Vec3f> positions, std::span<const Vec3f> given,
                                         bool estimate, std::span<const Camera> cameras,
                                         const VisibilityNormalsSettings& settings, const NormalProgress& progress) {
  VisibilityNormals out;
  if (!given.empty() || !estimate || positions.empty()) {
    out.normals = given;
    return out;
  }
  auto estimate_made = std::make_shared<CloudNormals>(estimate_cloud_normals(positions, settings, progress));
  const CloudNormals& cloud = *estimate_made;
  VisibilitySettings vote;
  vote.threads = settings.estimate.threads;
  detail::take_cloud_measures(vote, cloud);
  out.estimated = orient_for_cameras(cloud, cloud.positions.empty() ? positions : std::span<const Vec3f>(cloud.positions),
                                     cameras, vote, &out.turned);
  out.normals = out.estimated;
  out.degenerate = cloud.degenerate;
  out.cloud = std::move(estimate_made);
  out.thickness = out.cloud->thickness;
  out.spacing = out.cloud->spacing;
  return out;
}

}  // namespace pointvis
