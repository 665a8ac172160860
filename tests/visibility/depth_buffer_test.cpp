#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "pointvis/error.h"
#include "pointvis/visibility.h"
#include "core/projection.h"
#include "test_support.h"

namespace pointvis {
namespace {

struct Scene {
  Camera camera;
  std::vector<Vec3f> points;
};

// Random points in a box in front of a 40x30 camera, many per pixel, some outside the view and
// some behind the eye; a few exact duplicates to exercise the tie rule.
Scene random_scene(std::uint64_t seed, std::size_t n) {
  Scene s{test::look_at({0, 0, 4}, {0, 0, 0}, 40, 30, 50), {}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-2.5f, 2.5f), z(-3.0f, 5.0f);
  for (std::size_t i = 0; i < n; ++i) s.points.push_back({u(rng), u(rng), z(rng)});
  for (std::size_t i = 0; i < n / 50; ++i) s.points.push_back(s.points[i * 7 % n]);
  return s;
}

struct Brute {
  std::vector<std::vector<std::pair<float, std::uint32_t>>> per_pixel;
};

Brute brute_force(const Scene& s, const std::vector<std::uint8_t>& candidates) {
  Brute b;
  b.per_pixel.resize(static_cast<std::size_t>(s.camera.width * s.camera.height));
  detail::ProjectionMatrix P = detail::projection_matrix(s.camera);
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (!candidates.empty() && !candidates[i]) continue;
    std::uint32_t pixel;
    float depth;
    if (detail::project_to_pixel(P, s.camera.width, s.camera.height, s.points[i], pixel, depth))
      b.per_pixel[pixel].push_back({depth, static_cast<std::uint32_t>(i)});
  }
  for (auto& v : b.per_pixel) std::sort(v.begin(), v.end());
  return b;
}

TEST(DepthBuffer, NearestPointPerPixelEqualsBruteForceSort) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Scene s = random_scene(seed, 20000);
    Brute b = brute_force(s, {});
    DepthBuffer d = build_depth_buffer(s.camera, s.points);
    ASSERT_EQ(d.point.size(), b.per_pixel.size());
    std::size_t covered = 0;
    for (std::size_t p = 0; p < b.per_pixel.size(); ++p) {
      if (b.per_pixel[p].empty()) {
        EXPECT_EQ(d.point[p], kNoPoint);
        EXPECT_EQ(d.depth[p], std::numeric_limits<float>::infinity());
      } else {
        ++covered;
        EXPECT_EQ(d.point[p], b.per_pixel[p].front().second) << "pixel " << p;
        EXPECT_EQ(d.depth[p], b.per_pixel[p].front().first);
      }
    }
    EXPECT_GT(covered, b.per_pixel.size() / 2);  // the scene really overlaps in most pixels
  }
}

TEST(DepthBuffer, CandidatesMaskIsRespected) {
  Scene s = random_scene(9, 5000);
  std::vector<std::uint8_t> cand(s.points.size());
  for (std::size_t i = 0; i < cand.size(); ++i) cand[i] = (i % 3) != 0;
  Brute b = brute_force(s, cand);
  DepthBuffer d = build_depth_buffer(s.camera, s.points, cand);
  for (std::size_t p = 0; p < b.per_pixel.size(); ++p)
    EXPECT_EQ(d.point[p], b.per_pixel[p].empty() ? kNoPoint : b.per_pixel[p].front().second);
}

TEST(DepthBuffer, KeepDepthWinnersClearsEveryOtherPoint) {
  Scene s = random_scene(4, 5000);
  DepthBuffer d = build_depth_buffer(s.camera, s.points);
  std::vector<std::uint8_t> visible(s.points.size(), 1);
  std::size_t winners = 0;
  for (auto i : d.point) winners += i != kNoPoint;
  EXPECT_EQ(keep_depth_winners(d, visible), s.points.size() - winners);
  std::size_t set = 0;
  for (auto v : visible) set += v;
  EXPECT_EQ(set, winners);
  for (auto i : d.point) {
    if (i != kNoPoint) {
      EXPECT_EQ(visible[i], 1);
    }
  }
}

// Sizes that do not match are an error in every build (not an assert compiled out in Release).
TEST(DepthBuffer, MismatchedSizesThrowBadArgument) {
  Scene s = random_scene(5, 500);
  std::vector<std::uint8_t> too_few(s.points.size() - 1, 1);
  EXPECT_THROW(build_depth_buffer(s.camera, s.points, too_few), Error);
  const DepthBuffer d = build_depth_buffer(s.camera, s.points);
  ASSERT_TRUE(std::any_of(d.point.begin(), d.point.end(), [](std::uint32_t i) { return i != kNoPoint; }));
  std::vector<std::uint8_t> none;  // every winner lies outside it
  EXPECT_THROW(keep_depth_winners(d, none), Error);
}

TEST(PixelSequences, AreTheBruteForceSortedLists) {
  Scene s = random_scene(5, 8000);
  Brute b = brute_force(s, {});
  PixelSequences q = build_pixel_sequences(s.camera, s.points);
  ASSERT_EQ(q.begin.size(), b.per_pixel.size() + 1);
  auto complexity = depth_complexity(q);
  DepthBuffer d = build_depth_buffer(s.camera, s.points);
  for (std::size_t p = 0; p < b.per_pixel.size(); ++p) {
    ASSERT_EQ(complexity[p], b.per_pixel[p].size());
    for (std::size_t k = 0; k < b.per_pixel[p].size(); ++k) {
      EXPECT_EQ(q.points[q.begin[p] + k], b.per_pixel[p][k].second);
      EXPECT_EQ(q.depths[q.begin[p] + k], b.per_pixel[p][k].first);
      if (k) {
        EXPECT_LE(q.depths[q.begin[p] + k - 1], q.depths[q.begin[p] + k]);
      }
    }
    // The first of each sequence is the depth buffer's winner.
    if (!b.per_pixel[p].empty()) {
      EXPECT_EQ(q.points[q.begin[p]], d.point[p]);
    }
  }
}

TEST(DepthBuffer, EmptyCloudGivesAnEmptyBuffer) {
  DepthBuffer d = build_depth_buffer(test::look_at({0, 0, 1}, {0, 0, 0}, 8, 4), {});
  EXPECT_EQ(d.point.size(), 32u);
  EXPECT_TRUE(std::all_of(d.point.begin(), d.point.end(), [](auto i) { return i == kNoPoint; }));
}

}  // namespace
}  // namespace pointvis
