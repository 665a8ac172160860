// Normal estimation on a million points, k = 16, by thread count and orientation (away_from_center
// costs nothing beyond the estimate; consistent_outward, the default, adds the sign propagation,
// whose spanning forest grows on one thread); and the bundled dragon.
// Run: build/bench/pointvis_bench --benchmark_filter=Normals
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "pointvis/io.h"
#include "pointvis/normals.h"

namespace {

using namespace pointvis;

// A scan-like cloud: a million points spread over a sphere (a curved surface everywhere), in a
// spatially incoherent order, as after shuffling, so the neighbour queries are not helped by cache
// locality the way they are for a scanner's line order. Own generator: the same points everywhere.
const std::vector<Vec3f>& million_sphere_points() {
  static const std::vector<Vec3f> points = [] {
    std::vector<Vec3f> p;
    std::uint64_t state = 1;
    auto uniform = [&state] {
      std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    };
    for (int i = 0; i < 1'000'000; ++i) {
      const double z = 2 * uniform() - 1, phi = 2 * std::numbers::pi * uniform();
      const double rho = std::sqrt(1 - z * z);
      p.push_back(to_float(Vec3d{rho * std::cos(phi), rho * std::sin(phi), z}));
    }
    return p;
  }();
  return points;
}

// The same sphere with noise as scans carry it: Gaussian, sigma 0.5 % of the bounding box's
// diagonal (about 9 spacings), so the points fill a shell and most neighbourhoods need the coarser
// scales.
const std::vector<Vec3f>& noisy_million_sphere_points() {
  static const std::vector<Vec3f> points = [] {
    std::vector<Vec3f> p = million_sphere_points();
    std::uint64_t state = 7;
    auto uniform = [&state] {
      std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      return (static_cast<double>((z ^ (z >> 31)) >> 11) + 0.5) * 0x1.0p-53;
    };
    const double sigma = 0.005 * 2 * std::sqrt(3.0);
    for (Vec3f& q : p) {
      // Box-Muller, one normal deviate per axis.
      const auto deviate = [&] { return std::sqrt(-2 * std::log(uniform())) * std::cos(2 * std::numbers::pi * uniform()); };
      q = to_float(to_double(q) + sigma * Vec3d{deviate(), deviate(), deviate()});
    }
    return p;
  }();
  return points;
}

void BM_NormalsMillionPoints(benchmark::State& state) {
  const std::vector<Vec3f>& points = million_sphere_points();
  NormalSettings settings;
  settings.k = 16;
  settings.threads = static_cast<int>(state.range(0));
  settings.orientation = state.range(1) ? NormalOrientation::consistent_outward : NormalOrientation::away_from_center;
  for (auto _ : state) benchmark::DoNotOptimize(estimate_normals(points, settings));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_NormalsMillionPoints)
    ->ArgNames({"threads", "consistent"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_NormalsNoisyMillionPoints(benchmark::State& state) {
  const std::vector<Vec3f>& points = noisy_million_sphere_points();
  NormalSettings settings;
  settings.k = 16;
  settings.threads = static_cast<int>(state.range(0));
  settings.orientation = NormalOrientation::away_from_center;
  for (auto _ : state) benchmark::DoNotOptimize(estimate_normals(points, settings));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_NormalsNoisyMillionPoints)->ArgName("threads")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// What visibility from a known camera pays for a cloud without normals (issue 11's target: 1M
// points oriented in at most 1 s on 2 cores): estimate_cloud_normals (the estimate, its patches
// and their links, once per cloud), then orient_for_cameras for one view (one surface-mode pass
// without back-point removal, then the patch votes), as compute_visible_masks does per view.
void BM_VisibilityNormalsMillionPoints(benchmark::State& state) {
  const std::vector<Vec3f>& points = million_sphere_points();
  VisibilityNormalsSettings settings;
  settings.estimate.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(estimate_cloud_normals(points, settings));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_VisibilityNormalsMillionPoints)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same for the noisy sphere, as scans come: the noise decided on a sample of the estimate,
// the points moved onto their surface (two passes of height fields), the estimate and the
// neighbour lists on the moved points.
void BM_VisibilityNormalsNoisyMillionPoints(benchmark::State& state) {
  const std::vector<Vec3f>& points = noisy_million_sphere_points();
  VisibilityNormalsSettings settings;
  settings.estimate.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(estimate_cloud_normals(points, settings));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_VisibilityNormalsNoisyMillionPoints)->ArgName("threads")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OrientForOneViewMillionPoints(benchmark::State& state) {
  const std::vector<Vec3f>& points = million_sphere_points();
  static const CloudNormals cloud = estimate_cloud_normals(points);
  Camera camera;
  camera.width = camera.height = 1024;
  camera.fx = camera.fy = 1200;
  camera.cx = camera.cy = 512;
  camera.world_to_camera[11] = 3;  // the eye at z = -3, looking along +z at the sphere
  VisibilitySettings vote;
  vote.threads = static_cast<int>(state.range(0));
  vote.point_thickness = cloud.thickness;
  vote.point_spacings = cloud.spacing;
  vote.point_spacing = estimate_point_spacing(points);
  VisibilityScratch scratch;
  for (auto _ : state) benchmark::DoNotOptimize(orient_for_cameras(cloud, points, {&camera, 1}, vote, nullptr, &scratch));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_OrientForOneViewMillionPoints)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NormalsDragon(benchmark::State& state) {
  static const PointCloud dragon = read_point_cloud(std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply");
  NormalSettings settings;
  settings.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(estimate_normals(dragon.positions, settings));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(dragon.size()));
}
BENCHMARK(BM_NormalsDragon)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
