// What surface mode measures of a cloud with normals (given_cloud.h, sample_surface's tangent
// offset), on scenes known by construction: spheres sampled with exact normals, with and without
// noise along them, and a ball on a floor whose truth is cast before the noise.
#include "pipeline/given_cloud.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "pointvis/pipeline.h"
#include "test_support.h"
#include "visibility/density_spread.h"

namespace pointvis {
namespace {

// n points evenly at random on the sphere of `radius` at the origin, outward normals; each moved
// along its normal by Gaussian noise of deviation `noise` (world units).
PointCloud sphere(std::size_t n, double radius, double noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  PointCloud c;
  while (c.positions.size() < n) {
    const Vec3d d{gauss(rng), gauss(rng), gauss(rng)};
    if (length(d) < 1e-9) continue;
    const Vec3d u = normalize(d);
    const double r = radius + noise * gauss(rng);
    c.positions.push_back(to_float(r * u));
    c.normals.push_back(to_float(u));
  }
  return c;
}

TEST(SampleSurface, TheTangentOffsetTellsNoiseFromTheSurfacesBend) {
  // 20,000 points on the unit sphere: spacing about 0.007, a radius of about 140 spacings.
  const PointCloud clean = sphere(20000, 1, 0, 1);
  const double spacing = estimate_point_spacing(clean.positions);
  const double clean_offset = detail::sample_surface(clean.positions, clean.normals, spacing, 2).tangent_offset;
  // 300 points: a radius of about 5 spacings, so that the bend is a fair part of the spacing.
  const PointCloud coarse = sphere(300, 1, 0, 2);
  const double coarse_offset =
      detail::sample_surface(coarse.positions, coarse.normals, estimate_point_spacing(coarse.positions), 2).tangent_offset;
  // Noise of 2 spacings along the normals (the spacing then grows too: a noisy cloud's offsets in
  // its own spacing level off at about 0.5).
  const PointCloud noisy = sphere(20000, 1, 2 * spacing, 1);
  const double noisy_spacing = estimate_point_spacing(noisy.positions);
  const double noisy_offset = detail::sample_surface(noisy.positions, noisy.normals, noisy_spacing, 2).tangent_offset;
  std::printf("tangent offsets (spacings): clean %.4f, coarse %.4f, noisy %.4f\n", clean_offset, coarse_offset, noisy_offset);
  EXPECT_LT(clean_offset, 0.05);
  EXPECT_LT(coarse_offset, 0.3);
  EXPECT_GT(noisy_offset, 0.4);
  // Without normals there is no tangent plane to measure against; the sparse area is the same.
  const detail::SampledSurface bare = detail::sample_surface(noisy.positions, {}, noisy_spacing, 2);
  EXPECT_EQ(bare.tangent_offset, 0.0);
  EXPECT_EQ(bare.sparse_area, detail::sampled_sparse_area(noisy.positions, noisy_spacing, 2));
  // The pooled median does not depend on the threads.
  EXPECT_EQ(detail::sample_surface(noisy.positions, noisy.normals, noisy_spacing, 1).tangent_offset, noisy_offset);
}

TEST(SampleSurface, WithoutTheDensityTheOffsetIsTheSame) {
  // The offsets alone look only within their own radius of each sample; the points they find
  // there, so their median, are the same. 20,000 points are counted one by one, 600,000 every
  // 4th (the stride of a large cloud).
  for (const std::size_t n : {std::size_t{20000}, std::size_t{600000}}) {
    const PointCloud clean = sphere(n, 1, 0, 5);
    const double spacing = estimate_point_spacing(clean.positions);
    const PointCloud noisy = sphere(n, 1, 2 * spacing, 5);
    const double noisy_spacing = estimate_point_spacing(noisy.positions);
    const detail::SampledSurface both = detail::sample_surface(noisy.positions, noisy.normals, noisy_spacing, 2);
    const detail::SampledSurface offsets = detail::sample_surface(noisy.positions, noisy.normals, noisy_spacing, 2, false);
    SCOPED_TRACE(n);
    EXPECT_GT(both.tangent_offset, 0.4);
    EXPECT_EQ(offsets.tangent_offset, both.tangent_offset);
    EXPECT_EQ(offsets.sparse_area, 0.0);
    // Neither asked for: nothing measured.
    const detail::SampledSurface none = detail::sample_surface(noisy.positions, {}, noisy_spacing, 2, false);
    EXPECT_EQ(none.tangent_offset, 0.0);
    EXPECT_EQ(none.sparse_area, 0.0);
  }
}

TEST(MeasureGivenCloud, OnlyANoisyCloudIsEstimated) {
  const PointCloud clean = sphere(20000, 1, 0, 3);
  const double spacing = estimate_point_spacing(clean.positions);
  const detail::GivenCloudMeasures kept =
      detail::measure_given_cloud(clean.positions, clean.normals, spacing, {}, true, true, 2);
  EXPECT_EQ(kept.noisy, nullptr);
  EXPECT_TRUE(kept.spacings.empty());  // evenly sampled
  // Noise of 1 spacing: above the offset's threshold, but the estimate's surface fit does not
  // apply (the noise is within what its neighbourhoods average out), so the cloud stays as given.
  const PointCloud slightly = sphere(20000, 1, spacing, 3);
  const detail::GivenCloudMeasures slight = detail::measure_given_cloud(
      slightly.positions, slightly.normals, estimate_point_spacing(slightly.positions), {}, true, true, 2);
  EXPECT_GT(slight.tangent_offset, 0.3);
  EXPECT_EQ(slight.noisy, nullptr);
  // Noise of 4 spacings: measured.
  const PointCloud noisy = sphere(20000, 1, 4 * spacing, 3);
  const detail::GivenCloudMeasures measured = detail::measure_given_cloud(
      noisy.positions, noisy.normals, estimate_point_spacing(noisy.positions), {}, true, true, 2);
  ASSERT_NE(measured.noisy, nullptr);
  EXPECT_FALSE(measured.noisy->positions.empty());  // moved onto the surface
  EXPECT_EQ(measured.noisy->thickness.size(), noisy.size());
  EXPECT_GT(measured.noisy->thickness_median, 0.0);
  // Asked not to follow the noise: the sample only.
  EXPECT_EQ(detail::measure_given_cloud(noisy.positions, noisy.normals, spacing, {}, true, false, 2).noisy, nullptr);
}

// A ball on a floor with exact normals, its points moved by isotropic noise, seen from 10 degrees
// above the floor; the truth is the clean scene's. Noise of 4 floor spacings: measured as a noisy
// cloud, the noisy front layer is no longer hidden behind itself. Noise of 1.5 spacings: the
// estimate's surface fit does not apply, and the cloud is taken as given.
struct NoisyBall {
  test::BallOnAFloor ball = test::ball_on_a_floor(60000, 21, 8000, 22);
  PointCloud noisy;
  Camera camera;
  explicit NoisyBall(double spacings) : noisy(ball.cloud) {
    const double spacing = estimate_point_spacing(ball.cloud.positions);
    std::mt19937 rng(23);
    std::normal_distribution<float> gauss(0, static_cast<float>(spacings * spacing));
    for (Vec3f& p : noisy.positions) p = p + Vec3f{gauss(rng), gauss(rng), gauss(rng)};
    const double elevation = 10 * std::numbers::pi / 180;
    camera = test::look_at({0.5, 3 * std::sin(elevation), 3 * std::cos(elevation)}, {0, 0.15, 0}, 512, 512);
  }
  // The mask of `cloud` with noise_follows_cloud = follow, and whether the noise was measured.
  std::vector<std::uint8_t> mask(const PointCloud& cloud, bool follow, bool* measured = nullptr,
                                 double* offset = nullptr) const {
    VisibleMasksSettings s;
    s.noise_follows_cloud = follow;
    std::vector<std::uint8_t> out;
    const VisibleMasksResult r = compute_visible_masks(view(cloud), {&camera, 1}, s, [&](const VisibleView& v) {
      out.assign(v.visible.begin(), v.visible.end());
    });
    r.rethrow_if_failed();
    EXPECT_FALSE(r.normals_estimated);
    if (measured) *measured = r.noise_measured;
    if (offset) *offset = r.tangent_offset;
    return out;
  }
};

TEST(ComputeVisibleMasks, ANoisyCloudWithNormalsIsMeasuredAsOneWithout) {
  const NoisyBall scene(4);
  bool measured = false, kept_measured = true;
  double offset = 0;
  const test::BallOnAFloor::Score as_given = scene.ball.score(scene.camera, scene.mask(scene.noisy, false, &kept_measured));
  const test::BallOnAFloor::Score score = scene.ball.score(scene.camera, scene.mask(scene.noisy, true, &measured, &offset));
  std::printf("tangent offset %.4f; F1 as given %.4f, measured %.4f; floor recall %.4f -> %.4f; "
              "behind the ball seen %zu -> %zu of %zu\n",
              offset, as_given.f1(), score.f1(), as_given.floor_recall(), score.floor_recall(), as_given.behind_ball_seen,
              score.behind_ball_seen, score.behind_ball);
  // Measured: 0.6985 -> 0.9747, floor recall 0.488 -> 0.962, 17 -> 141 of 4791 behind the ball seen.
  EXPECT_FALSE(kept_measured);
  EXPECT_TRUE(measured);
  EXPECT_GT(offset, 0.3);
  EXPECT_LT(as_given.f1(), 0.8);
  EXPECT_GT(score.f1(), 0.95);
  ASSERT_GT(score.behind_ball, 1000u);
  EXPECT_LT(static_cast<double>(score.behind_ball_seen), 0.05 * static_cast<double>(score.behind_ball));
}

TEST(ComputeVisibleMasks, ACleanOrSlightlyNoisyCloudWithNormalsIsTakenAsGiven) {
  const NoisyBall scene(1.5);
  for (const PointCloud* cloud : {&scene.ball.cloud, &scene.noisy}) {
    bool measured = true;
    const std::vector<std::uint8_t> followed = scene.mask(*cloud, true, &measured);
    EXPECT_FALSE(measured);
    EXPECT_EQ(followed, scene.mask(*cloud, false));
  }
}

}  // namespace
}  // namespace pointvis
