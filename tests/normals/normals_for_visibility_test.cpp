// normals_for_visibility: the cloud's own normals untouched; otherwise an estimate turned to face
// the cameras; nothing when estimation is declined.
#include "pointvis/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "normals/normal_field.h"
#include "test_support.h"

namespace pointvis {
namespace {


// Two random samples of one plane, 0.04 apart along its normal: a fused scan whose frames are out
// of register by 8 times a layer's spacing. The 16 nearest of a point lie in its own layer, flat, so
// the finest thickness is 0; at coarser scales the neighbourhoods take in both layers
// (normals_for_visibility.cpp, widen_by_layers), and the surface tolerance, 4 x the thickness,
// spans the two. A camera above sees both layers as one surface and a plane 1 below them not at
// all. A clean sphere, curved at every scale, keeps a thickness near 0 (its curvature is fitted
// away).
PointCloud random_layers(const std::vector<float>& heights, std::size_t per_layer, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<float> along(-1, 1);
  PointCloud cloud;
  for (float z : heights)
    for (std::size_t i = 0; i < per_layer; ++i) cloud.positions.push_back({along(random), along(random), z});
  return cloud;
}

float median_of(std::vector<float> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// One view of `cloud` in surface mode, through the fast path and through the full pipeline
// (compute_visibility): both masks, which must be equal.
std::vector<std::vector<std::uint8_t>> fast_and_full_masks(const PointCloud& cloud, const Camera& camera) {
  std::vector<std::vector<std::uint8_t>> masks;
  for (const bool full : {false, true}) {
    VisibleMasksSettings settings;
    settings.visibility.mode = VisibilityMode::surface;
    settings.full_results = full;
    compute_visible_masks(view(cloud), {&camera, 1}, settings, [&](const VisibleView& v) {
      masks.emplace_back(v.visible.begin(), v.visible.end());
    }).rethrow_if_failed();
  }
  EXPECT_EQ(masks.size(), 2u);
  if (masks.size() == 2) {
    EXPECT_EQ(masks[0], masks[1]);  // the fast path and the full pipeline
  }
  return masks;
}

TEST(NormalsForVisibility, LayersFartherApartThanTheNeighbourhoodAreOneSurface) {
  constexpr float kApart = 0.04f;
  const PointCloud layers = random_layers({0, -kApart}, 40000, 3);
  const CloudNormals two = estimate_cloud_normals(layers.positions);
  EXPECT_GT(median_of(two.thickness), 0.25f * kApart);
  EXPECT_LT(median_of(two.thickness), 1.5f * kApart);
  const PointCloud sphere = test::random_sphere({0, 0, 0}, 1, 40000, 3);
  const CloudNormals round = estimate_cloud_normals(sphere.positions);
  EXPECT_LT(median_of(round.thickness), 0.005f);  // 0.5 % of its radius

  PointCloud scene = random_layers({0, -kApart, -1}, 40000, 4);
  const Camera above = test::look_at({0.1, 0.2, 3}, {0, 0, 0}, 1024, 1024);
  VisibleMasksSettings settings;
  settings.visibility.threads = 1;
  std::vector<std::uint8_t> mask;
  compute_visible_masks(view(scene), {&above, 1}, settings, [&](const VisibleView& v) {
    mask.assign(v.visible.begin(), v.visible.end());
  }).rethrow_if_failed();
  ASSERT_EQ(mask.size(), scene.size());
  // Per layer, [hidden, seen], away from the planes' edges (where the far plane shows beside the
  // near ones), all in the image (it spans about 2.2 x 2.2 around its target at the layers' depth). At 1024
  // pixels neither the spacing nor the pixel footprint terms of the tolerance reach 0.04.
  std::size_t upper[2] = {0, 0}, lower[2] = {0, 0}, far[2] = {0, 0};
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const Vec3d p = to_double(scene.positions[i]);
    if (std::abs(p.x) > 0.8 || std::abs(p.y) > 0.8) continue;
    (i < 40000 ? upper : i < 80000 ? lower : far)[mask[i] ? 1 : 0] += 1;
  }
  auto seen_fraction = [](const std::size_t* c) { return static_cast<double>(c[1]) / static_cast<double>(c[0] + c[1]); };
  EXPECT_GE(seen_fraction(upper), 0.995);
  EXPECT_GE(seen_fraction(lower), 0.99);
  // The far plane: hidden but where the random samples of the near ones leave a hole wider than
  // their splats (0.17 % of it, with the layers' thickness and without).
  EXPECT_GT(far[0], 10000u);
  EXPECT_LE(seen_fraction(far), 0.005);
}

TEST(NormalsForVisibility, OwnNormalsAreUsedAsTheyAre) {
  const PointCloud plane = test::grid_plane(-1, 1, -1, 1, 0, 20, 20, /*normal_up=*/false);
  const Camera above = test::look_at({0, 0, 3}, {0, 0, 0}, 64, 64);
  const VisibilityNormals n = normals_for_visibility(plane.positions, plane.normals, true, {&above, 1});
  EXPECT_FALSE(n.was_estimated());
  EXPECT_EQ(n.normals.data(), plane.normals.data());  // no copy, not turned although facing away
}

TEST(NormalsForVisibility, AnOpenScanIsTurnedToFaceItsCamera) {
  // A wall seen from below its box centre: the outward vote alone may face it either way; the view
  // decides, so every estimated normal faces the camera.
  PointCloud wall = test::grid_plane(-1, 1, -1, 1, 0, 30, 30);
  wall.normals.clear();
  for (const Vec3d eye : {Vec3d{0.2, 0.1, 3}, Vec3d{0.2, 0.1, -3}}) {
    const Camera camera = test::look_at(eye, {0, 0, 0}, 64, 64);
    const VisibilityNormals n = normals_for_visibility(wall.positions, {}, true, {&camera, 1});
    ASSERT_TRUE(n.was_estimated());
    ASSERT_EQ(n.normals.size(), wall.size());
    EXPECT_EQ(n.normals.data(), n.estimated.data());
    std::size_t facing = 0;
    for (std::size_t i = 0; i < wall.size(); ++i)
      facing += dot(to_double(n.normals[i]), eye - to_double(wall.positions[i])) > 0;
    EXPECT_EQ(facing, wall.size()) << "eye z " << eye.z;
  }
}

TEST(NormalsForVisibility, NothingWhenDeclinedOrEmpty) {
  PointCloud wall = test::grid_plane(-1, 1, -1, 1, 0, 10, 10);
  const Camera camera = test::look_at({0, 0, 3}, {0, 0, 0}, 64, 64);
  EXPECT_TRUE(normals_for_visibility(wall.positions, {}, false, {&camera, 1}).normals.empty());
  EXPECT_TRUE(normals_for_visibility({}, {}, true, {&camera, 1}).normals.empty());
  // Moved, the span still points at the estimate it came with.
  VisibilityNormals a = normals_for_visibility(wall.positions, {}, true, {&camera, 1});
  const Vec3f* data = a.estimated.data();
  VisibilityNormals b = std::move(a);
  EXPECT_EQ(b.normals.data(), data);
  EXPECT_EQ(b.estimated.data(), data);
  // The thickness and spacing point into the estimate the result keeps.
  ASSERT_TRUE(b.cloud);
  EXPECT_EQ(b.thickness.data(), b.cloud->thickness.data());
  EXPECT_EQ(b.spacing.data(), b.cloud->spacing.data());
  EXPECT_EQ(b.thickness.size(), wall.size());
  EXPECT_EQ(b.spacing.size(), wall.size());
}

// A point's own spacing is held to kMaxSpacingOverCloud (4) times the cloud's median: a patch 36
// times sparser than the plane beside it (its spacing 6 times the plane's) gets 4 times, the plane
// its own; the isolated points keep the smallest spacing there is.
TEST(NormalsForVisibility, OwnSpacingsAreHeldToFourTimesTheClouds) {
  std::mt19937_64 random(21);
  std::uniform_real_distribution<float> unit(0, 1);
  PointCloud cloud;
  for (int i = 0; i < 36000; ++i) cloud.positions.push_back({unit(random), unit(random), 0});
  const std::size_t dense = cloud.size();
  for (int i = 0; i < 1000; ++i) cloud.positions.push_back({1.5f + unit(random), unit(random), 0});
  const CloudNormals n = estimate_cloud_normals(cloud.positions);
  std::vector<float> plane(n.spacing.begin(), n.spacing.begin() + static_cast<std::ptrdiff_t>(dense));
  std::vector<float> patch(n.spacing.begin() + static_cast<std::ptrdiff_t>(dense), n.spacing.end());
  const float typical = median_of(plane);
  // The plane's median is the cloud's (36 of its 37 thousand points).
  EXPECT_NEAR(median_of(n.spacing), typical, 0.02 * typical);
  EXPECT_LE(*std::max_element(n.spacing.begin(), n.spacing.end()), 4 * median_of(n.spacing) * 1.0001f);
  EXPECT_NEAR(median_of(patch), 4 * median_of(n.spacing), 0.01 * typical);
  // The plane keeps its own (its rim's, whose neighbourhoods are one-sided, up to about 2x).
  const auto capped = std::count_if(plane.begin(), plane.end(), [&](float x) { return x > 3 * typical; });
  EXPECT_EQ(capped, 0);
}

TEST(NormalsForVisibility, IsolatedPointsHideNothingAndAreSeenWhereNothingHidesThem) {
  // A wall of 40 x 40 points, a few stray points between it and the camera and one behind it, each
  // 10 or more spacings from its nearest neighbour: they are flagged and turned away from the view,
  // so the whole wall stays visible; the strays in front are seen (the segment to them is free),
  // the one behind is not. The full pipeline and the fast path agree.
  PointCloud wall = test::grid_plane(-1, 1, -1, 1, 0, 40, 40);
  wall.normals.clear();
  const std::size_t n_wall = wall.size();
  for (const Vec3f stray : {Vec3f{0.1f, 0.2f, 0.6f}, Vec3f{-0.4f, 0.3f, 1.1f}, Vec3f{0.5f, -0.5f, 0.8f}, Vec3f{0.02f, 0.03f, -0.5f}})
    wall.positions.push_back(stray);
  const std::size_t behind = wall.size() - 1;
  const CloudNormals cloud = estimate_cloud_normals(wall.positions);
  ASSERT_EQ(cloud.isolated.size(), wall.size());
  for (std::size_t i = 0; i < wall.size(); ++i) EXPECT_EQ(cloud.isolated[i], i >= n_wall ? 1 : 0) << i;
  const Camera camera = test::look_at({0.05, 0.1, 3}, {0, 0, 0}, 128, 128);
  std::vector<std::uint8_t> seen;
  const std::vector<Vec3f> turned = orient_for_cameras(cloud, wall.positions, {&camera, 1}, {}, nullptr, nullptr, &seen);
  ASSERT_EQ(seen.size(), wall.size());
  for (std::size_t i = n_wall; i < wall.size(); ++i) {
    EXPECT_LT(dot(to_double(turned[i]), eye_position(camera) - to_double(wall.positions[i])), 0) << i;
    EXPECT_EQ(seen[i], i == behind ? 0 : 1) << i;
  }
  for (std::size_t i = 0; i < n_wall; ++i) EXPECT_EQ(seen[i], 0) << i;

  for (const bool full : {false, true}) {
    VisibleMasksSettings settings;
    settings.visibility.mode = VisibilityMode::surface;
    settings.full_results = full;
    std::vector<std::uint8_t> mask;
    VisibilityStats stats;
    compute_visible_masks(view(wall), {&camera, 1}, settings, [&](const VisibleView& v) {
      mask.assign(v.visible.begin(), v.visible.end());
      stats = v.stats;
    }).rethrow_if_failed();
    ASSERT_EQ(mask.size(), wall.size());
    std::size_t wall_seen = 0;
    for (std::size_t i = 0; i < n_wall; ++i) wall_seen += mask[i];
    EXPECT_EQ(wall_seen, n_wall) << "full " << full;
    for (std::size_t i = n_wall; i < wall.size(); ++i) EXPECT_EQ(mask[i], i == behind ? 0 : 1) << i << " full " << full;
    EXPECT_EQ(stats.visible, n_wall + 3) << "full " << full;
    EXPECT_EQ(stats.back_points, 1u) << "full " << full;
  }
}

// Two random sheets of 40,000 points, 0.5 apart, seen from above: on screen the near one's points
// lie about 5 pixels apart, and its disks leave about 6 % of the far sheet uncovered, where the
// voting pass sees it. Those points voted their patches to face the camera, and the view's pass
// then saw them through the same holes; a patch seen that little is seen through, not seen
// (normals_for_visibility.cpp, kMinSeenShare), so the far sheet's patches have no evidence and
// are turned away. The near sheet is seen whole, the far one hardly at all; the fast path and the
// full pipeline agree.
TEST(NormalsForVisibility, ASheetSeenThroughTheGapsOfANearerOneDoesNotVote) {
  const PointCloud sheets = random_layers({0, -0.5f}, 40000, 6);
  const Camera above = test::look_at({0.05, 0.1, 3}, {0, 0, 0}, 1024, 1024);
  const auto masks = fast_and_full_masks(sheets, above);
  ASSERT_EQ(masks.size(), 2u);
  const std::vector<std::uint8_t>& mask = masks[0];
  ASSERT_EQ(mask.size(), sheets.size());
  const auto near_seen = std::count(mask.begin(), mask.begin() + 40000, 1);
  const auto far_seen = std::count(mask.begin() + 40000, mask.end(), 1);
  EXPECT_EQ(near_seen, 40000);
  EXPECT_LT(far_seen, 40) << far_seen;  // measured: 0; 1,915 before, 1,237 with every patch judged alone
}

// Clumps of three stray points floating 0.05 (about ten spacings) above a random plane of 40,000
// points, as photogrammetry leaves: each stray's nearest is its clump mate, so none is isolated,
// but each lies off the tangent planes of its neighbours, so its splat is the smallest there is
// (normals_for_visibility.cpp, kOffSurfaceSpacings). Their disks, of the plane's spacing, hid 3
// of its points before; now the whole plane is seen from above, and so are the strays (nothing
// lies in front of them). The plane's own spacings are its own.
TEST(NormalsForVisibility, StraysOffTheSurfaceButNotIsolatedHideNothing) {
  PointCloud scene = random_layers({0}, 40000, 5);
  const std::size_t n_plane = scene.size();
  for (const Vec3f centre : {Vec3f{0.1f, 0.2f, 0.05f}, Vec3f{-0.4f, 0.3f, 0.05f}, Vec3f{0.5f, -0.5f, 0.06f}})
    for (const Vec3f offset : {Vec3f{0, 0, 0}, Vec3f{0.003f, 0, 0}, Vec3f{0, 0.003f, 0.001f}})
      scene.positions.push_back(centre + offset);
  const CloudNormals cloud = estimate_cloud_normals(scene.positions);
  ASSERT_EQ(cloud.isolated.size(), scene.size());
  ASSERT_EQ(cloud.spacing.size(), scene.size());
  for (std::size_t i = 0; i < scene.size(); ++i) EXPECT_EQ(cloud.isolated[i], 0) << i;
  for (std::size_t i = n_plane; i < scene.size(); ++i) EXPECT_EQ(cloud.spacing[i], std::numeric_limits<float>::min()) << i;
  const auto smallest = std::count_if(cloud.spacing.begin(), cloud.spacing.begin() + static_cast<std::ptrdiff_t>(n_plane),
                                      [](float s) { return s == std::numeric_limits<float>::min(); });
  EXPECT_EQ(smallest, 0);

  const Camera above = test::look_at({0.05, 0.1, 3}, {0, 0, 0}, 1024, 1024);
  const auto masks = fast_and_full_masks(scene, above);
  ASSERT_EQ(masks.size(), 2u);
  const std::vector<std::uint8_t>& mask = masks[0];
  ASSERT_EQ(mask.size(), scene.size());
  const auto plane_seen = std::count(mask.begin(), mask.begin() + static_cast<std::ptrdiff_t>(n_plane), 1);
  EXPECT_EQ(static_cast<std::size_t>(plane_seen), n_plane);
  for (std::size_t i = n_plane; i < scene.size(); ++i) EXPECT_EQ(mask[i], 1) << i;
}

// A sphere of radius 1 sampled at random (40000 points, spacing about 0.01), its points moved by
// Gaussian noise of 0.03 (three spacings) in every direction. A camera 4 away sees the cap that
// faces it: by construction, point i is visible when its clean position faces the eye. On the noisy
// positions the front layer is as thick as the noise, so the front surface of a pixel is its
// nearest noisy point and much of the layer lies beyond the tolerance behind it; the estimate moves
// the points onto the surface their neighbours describe (surface_positions.cpp), where the views
// then see them, and each point takes the majority answer of its neighbours along the surface
// (neighbour_majority.cpp), as off its true place as the noise. A clean sphere is left where it is.
TEST(NormalsForVisibility, NoiseWiderThanTheSpacingIsSeenOnTheSurface) {
  const PointCloud clean = test::random_sphere({0, 0, 0}, 1, 40000, 5);
  EXPECT_TRUE(estimate_cloud_normals(clean.positions).positions.empty());
  PointCloud noisy = clean;
  noisy.normals.clear();
  std::mt19937_64 random(6);
  std::normal_distribution<float> noise(0, 0.03f);
  for (Vec3f& p : noisy.positions) p = p + Vec3f{noise(random), noise(random), noise(random)};
  const CloudNormals cloud = estimate_cloud_normals(noisy.positions);
  ASSERT_EQ(cloud.positions.size(), noisy.size());
  std::vector<float> off_before, off_after;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    off_before.push_back(std::abs(static_cast<float>(length(to_double(noisy.positions[i]))) - 1));
    off_after.push_back(std::abs(static_cast<float>(length(to_double(cloud.positions[i]))) - 1));
  }
  // Each point's answer is its neighbours' majority: those of its fit (32 here), itself among
  // them; reordered with the cloud, they name the same points.
  ASSERT_GE(cloud.neighbours_per_point, 16u);
  ASSERT_LE(cloud.neighbours_per_point, 32u);
  ASSERT_EQ(cloud.neighbours.size(), noisy.size() * cloud.neighbours_per_point);
  const std::size_t k = cloud.neighbours_per_point;
  for (std::size_t i = 0; i < noisy.size(); i += 997)
    EXPECT_NE(std::find(cloud.neighbours.begin() + static_cast<std::ptrdiff_t>(i * k),
                        cloud.neighbours.begin() + static_cast<std::ptrdiff_t>((i + 1) * k), i),
              cloud.neighbours.begin() + static_cast<std::ptrdiff_t>((i + 1) * k)) << i;
  std::vector<std::uint32_t> reversed(noisy.size());
  for (std::size_t j = 0; j < reversed.size(); ++j) reversed[j] = static_cast<std::uint32_t>(reversed.size() - 1 - j);
  const CloudNormals backwards = reorder_cloud_normals(cloud, reversed);
  ASSERT_EQ(backwards.neighbours.size(), cloud.neighbours.size());
  for (std::size_t m = 0; m < k; ++m)
    EXPECT_EQ(backwards.neighbours[m], reversed.size() - 1 - cloud.neighbours[(reversed.size() - 1) * k + m]);
  // Every list renumbered (on the threads), not only the first.
  for (std::size_t j = 0; j < reversed.size(); j += 1009)
    for (std::size_t m = 0; m < k; ++m)
      ASSERT_EQ(backwards.neighbours[j * k + m], reversed.size() - 1 - cloud.neighbours[reversed[j] * k + m]) << j;
  EXPECT_EQ(backwards.positions[0], cloud.positions.back());
  EXPECT_EQ(backwards.thickness[1], cloud.thickness[cloud.thickness.size() - 2]);
  // An order that is no permutation (a point twice, one left out) names points the lists cannot:
  // they are dropped; an index past the cloud is refused, by its value.
  std::vector<std::uint32_t> twice = reversed;
  twice[0] = twice[1];
  const CloudNormals doubled = reorder_cloud_normals(cloud, twice);
  EXPECT_TRUE(doubled.neighbours.empty());
  EXPECT_EQ(doubled.neighbours_per_point, 0u);
  EXPECT_EQ(doubled.normals[0], cloud.normals[twice[1]]);
  twice[5] = static_cast<std::uint32_t>(noisy.size() + 7);
  const Error bad = test::expect_error(ErrorKind::bad_argument, [&] { reorder_cloud_normals(cloud, twice); });
  EXPECT_NE(std::string(bad.what()).find(std::to_string(noisy.size() + 7)), std::string::npos) << bad.what();
  // Off the sphere by 0.675 sigma at the median before (0.0203 measured); two fits to 48 points
  // (27 or so lie within 2 deviations) leave 0.0041.
  EXPECT_GT(median_of(off_before), 0.018f);
  EXPECT_LT(median_of(off_after), 0.4f * median_of(off_before));

  const Camera camera = test::look_at({0.3, 0.2, 4}, {0, 0, 0}, 512, 512);
  const Vec3d eye = eye_position(camera);
  const std::vector<std::vector<std::uint8_t>> masks = fast_and_full_masks(noisy, camera);
  ASSERT_EQ(masks.size(), 2u);
  // In a batch of two views (the points reordered in space for them), each view's mask is its own.
  const Camera other = test::look_at({-3, 1, -2}, {0, 0, 0}, 384, 384);
  const Camera batch[] = {other, camera};
  std::vector<std::vector<std::uint8_t>> batched(2);
  VisibleMasksSettings two;
  two.visibility.mode = VisibilityMode::surface;
  const VisibleMasksResult both = compute_visible_masks(view(noisy), batch, two, [&](const VisibleView& v) {
    batched[v.index].assign(v.visible.begin(), v.visible.end());
  });
  both.rethrow_if_failed();
  EXPECT_EQ(batched[1], masks[0]);
  std::size_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    const Vec3d c = to_double(clean.positions[i]);
    const bool truth = dot(c, eye - c) > 0, seen = masks[0][i] != 0;
    tp += truth && seen;
    fp += !truth && seen;
    fn += truth && !seen;
  }
  const double f1 = 2.0 * static_cast<double>(tp) / static_cast<double>(2 * tp + fp + fn);
  // Measured 0.9700 (precision 0.984, recall 0.956); 0.9595 with fits to the 27 points within 2
  // deviations only, 0.9369 with each point's own answer instead of its neighbours' majority,
  // 0.9050 on the noisy positions (recall 0.848).
  EXPECT_GT(f1, 0.96) << "tp " << tp << ", fp " << fp << ", fn " << fn;
}

// Two estimates the same point for point: every per-point array, and the patch count.
void expect_same_estimate(const CloudNormals& a, const CloudNormals& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.thickness, b.thickness);
  EXPECT_EQ(a.spacing, b.spacing);
  EXPECT_EQ(a.neighbours, b.neighbours);
  EXPECT_EQ(a.patch, b.patch);
  EXPECT_EQ(a.patches, b.patches);
  EXPECT_EQ(a.isolated, b.isolated);
}

// estimate_noisy_cloud_normals (normal_field.h), for clouds whose normals are given: the whole
// estimate where its surface fit applies, and nothing elsewhere, where only the estimate's sample is
// fitted (a quarter of these 40,000 points): a cloud with noise of about a spacing paid the whole
// estimate for nothing before (`pointvis visible` on 10^6 dragon points with normals and noise of
// 0.1 % of the diagonal, 3.25 s against 0.45 s). Noise of 0.03 is several spacings of this sphere,
// 0.004 about half of one.
TEST(NormalsForVisibility, ANoisyEstimateIsMadeOnlyWhereItsSurfaceFitApplies) {
  const PointCloud clean = test::random_sphere({0, 0, 0}, 1, 40000, 5);
  const auto with_noise = [&](float sigma) {
    std::vector<Vec3f> p = clean.positions;
    std::mt19937_64 random(6);
    std::normal_distribution<float> noise(0, sigma);
    for (Vec3f& q : p) q = q + Vec3f{noise(random), noise(random), noise(random)};
    return p;
  };
  std::vector<std::size_t> heard_counts;
  const NormalProgress heard = [&](std::size_t done, std::size_t total) {
    EXPECT_EQ(total, clean.size());
    heard_counts.push_back(done);
  };
  for (const std::vector<Vec3f>& points : {clean.positions, with_noise(0.004f)}) {
    ASSERT_TRUE(estimate_cloud_normals(points).positions.empty());  // the fit does not apply
    heard_counts.clear();
    const CloudNormals none = detail::estimate_noisy_cloud_normals(points, {}, heard);
    EXPECT_TRUE(none.normals.empty());
    EXPECT_TRUE(none.positions.empty());
    EXPECT_TRUE(none.thickness.empty());
    // The sample's counts, then the step's end.
    ASSERT_GE(heard_counts.size(), 2u);
    EXPECT_EQ(heard_counts.back(), points.size());
    EXPECT_GT(heard_counts[heard_counts.size() - 2], 0u);
    EXPECT_LE(heard_counts[heard_counts.size() - 2], points.size() / 4 + 4096);
  }
  const std::vector<Vec3f> noisy = with_noise(0.03f);
  const CloudNormals whole = estimate_cloud_normals(noisy);
  ASSERT_EQ(whole.positions.size(), noisy.size());
  expect_same_estimate(detail::estimate_noisy_cloud_normals(noisy), whole);
}

// The estimate depends on where the points are, not on the order they come in: a shuffled copy of
// a cloud (a noisy floor with a noisy ball on it and outliers above, so that the surface fit, the
// patches and the isolated points all come in) gets the same estimate point for point. Before, it ran in the order
// given: shuffling a sampled cow's file moved its mean F1 over 8 views between 0.9637 and 0.9655,
// a dragon's with 1 % noise between 0.8258 and 0.8352 (docs/accuracy.md).
TEST(NormalsForVisibility, AShuffledCloudGetsTheSameEstimate) {
  std::mt19937_64 random(21);
  std::uniform_real_distribution<float> along(-1, 1);
  std::normal_distribution<float> noise(0, 0.03f);
  PointCloud scene;
  for (int i = 0; i < 20000; ++i) scene.positions.push_back({along(random), noise(random), along(random)});
  for (const Vec3f& p : test::random_sphere({0, 0.5f, 0}, 0.5f, 10000, 22).positions)
    if (p.y > 0.05f) scene.positions.push_back(p + Vec3f{noise(random), noise(random), noise(random)});
  for (int i = 0; i < 30; ++i) scene.positions.push_back({along(random), 1 + along(random), along(random)});  // outliers
  std::vector<std::uint32_t> shuffle(scene.size());
  for (std::size_t i = 0; i < shuffle.size(); ++i) shuffle[i] = static_cast<std::uint32_t>(i);
  std::shuffle(shuffle.begin(), shuffle.end(), random);
  std::vector<Vec3f> shuffled(scene.size());
  for (std::size_t j = 0; j < shuffle.size(); ++j) shuffled[j] = scene.positions[shuffle[j]];
  const CloudNormals as_given = estimate_cloud_normals(scene.positions);
  const CloudNormals reordered = reorder_cloud_normals(as_given, shuffle);
  const CloudNormals of_shuffled = estimate_cloud_normals(shuffled);
  ASSERT_EQ(of_shuffled.normals.size(), shuffled.size());
  // Every part of the estimate ran: the surface fit moved the points (29,510 of them) and listed
  // their neighbours, and 24 of the 30 outliers are isolated.
  ASSERT_EQ(as_given.positions.size(), scene.size());
  ASSERT_FALSE(as_given.neighbours.empty());
  ASSERT_GT(std::count(as_given.isolated.begin(), as_given.isolated.end(), std::uint8_t{1}), 10);
  expect_same_estimate(of_shuffled, reordered);
  EXPECT_EQ(of_shuffled.patches, as_given.patches);
  // The cloud's measures come along (their loss made every view work the median out again).
  EXPECT_GT(as_given.thickness_median, 0);
  EXPECT_EQ(of_shuffled.thickness_median, as_given.thickness_median);
  EXPECT_EQ(reordered.thickness_median, as_given.thickness_median);
}

// A cloud smaller than the noise decision's sample (200 points: every point is in it, sample_step
// 1) and too small for coarse neighbourhoods to tell its noise from its spacing (a slab as thick
// as half its width: thickness 0.15 against a spacing of 0.12 measured, so no surface fit): the
// estimate goes on from the decision, the points stay where they are, and every point has its
// normal, thickness, spacing and patch.
TEST(NormalsForVisibility, ASmallThickSlabIsEstimatedWhereItIs) {
  std::mt19937_64 random(12);
  std::uniform_real_distribution<float> along(-1, 1);
  std::normal_distribution<float> noise(0, 0.5f);
  std::vector<Vec3f> points;
  for (int i = 0; i < 200; ++i) points.push_back({along(random), along(random), noise(random)});
  const CloudNormals cloud = estimate_cloud_normals(points);
  EXPECT_TRUE(cloud.positions.empty());
  EXPECT_TRUE(cloud.neighbours.empty());
  ASSERT_EQ(cloud.normals.size(), points.size());
  ASSERT_EQ(cloud.patch.size(), points.size());
  ASSERT_EQ(cloud.thickness.size(), points.size());
  ASSERT_EQ(cloud.spacing.size(), points.size());
  std::size_t measured = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(length(cloud.normals[i]), 1.0f, 1e-5f) << i;
    EXPECT_LT(cloud.patch[i], cloud.patches) << i;
    measured += cloud.thickness[i] > 0 && cloud.spacing[i] > 0 ? 1 : 0;
  }
  EXPECT_EQ(measured, points.size());
}

// A floor seen from 3 degrees above it, with a ball standing on it, without normals. The voting
// pass, on the positions alone, splats disks facing the camera, and at that angle the floor one
// splat radius beyond a point lies about 20 radii behind it, past the tolerance: whole patches of
// the far floor got no vote and were turned away from the camera, and the view's own pass, whose
// splats follow the tangent planes, then hid them as back points (normals_for_visibility.cpp,
// vote_on_tangent_planes). Truth by construction: a floor point in the image is visible unless the
// segment to the eye crosses the ball, a ball point when it faces the eye.
TEST(NormalsForVisibility, AFloorSeenAtAGrazingAngleIsSeen) {
  const test::BallOnAFloor ball = test::ball_on_a_floor(60000, 7, 8000, 8);
  PointCloud scene;
  scene.positions = ball.cloud.positions;  // without normals
  const double elevation = 3 * std::numbers::pi / 180;
  const Camera camera = test::look_at({0.4, 4 * std::sin(elevation), 4 * std::cos(elevation)}, {0, 0.1, 0}, 512, 512);
  const std::vector<std::vector<std::uint8_t>> masks = fast_and_full_masks(scene, camera);
  ASSERT_EQ(masks.size(), 2u);
  const test::BallOnAFloor::Score score = ball.score(camera, masks[0]);
  const double f1 = score.f1();
  // Measured 0.8494: 0.8254 with the front's step from pixel to pixel (mask_rules.h,
  // front_depth_step), before its reach grew with the thickness and the estimate ran in an order of
  // its own; 0.7936 (precision 0.999, recall 0.658) before that step, 0.4276 before the tangent-plane pass
  // (recall 0.272). With the scene's own normals 0.8833 before that step: at 3 degrees the
  // tolerance's widening, held to 4x, does not span the depth a pixel covers on the far floor
  // (ComputeVisibility.SurfaceModeSeesAFloorAtAGrazingAngleButNotBehindTheBallOnIt). At 6 degrees
  // 0.8962 (0.6848 before the tangent-plane pass).
  EXPECT_GT(f1, 0.7) << "tp " << score.tp << ", fp " << score.fp << ", fn " << score.fn << ", floor seen "
                      << score.floor_seen << " of " << score.floor_visible;
}

}  // namespace
}  // namespace pointvis
