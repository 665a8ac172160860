// Normal estimation on a million points, k = 16, by thread count and orientation (away_from_center
// costs nothing beyond the estimate; consistent_outward, the default, adds its single-threaded
// propagation); and the bundled dragon.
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
// spatially incoherent order, as after shuffling, so the KD-tree queries are not helped by cache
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

void BM_NormalsDragon(benchmark::State& state) {
  static const PointCloud dragon = read_point_cloud(std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply");
  NormalSettings settings;
  settings.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(estimate_normals(dragon.positions, settings));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(dragon.size()));
}
BENCHMARK(BM_NormalsDragon)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
