// Per-stage timings of the visibility pipeline on the bundled dragon (the paper's 100,250
// points) and on synthetic clouds. Run: build/bench/pointvis_bench --benchmark_filter=Visibility
#include <benchmark/benchmark.h>

#include <random>

#include "pointvis/pointvis.h"

namespace {

using namespace pointvis;

const PointCloud& dragon() {
  static const PointCloud cloud = read_point_cloud(std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply");
  return cloud;
}

Camera dragon_camera(int size) {
  const Bounds b = bounding_box(dragon().positions);
  return frame_bounds(b.min, b.max, size, size, 40, {0.2, 0.25, 1});
}

void BM_VisibilityDragonBackPoints(benchmark::State& state) {
  const Camera c = dragon_camera(static_cast<int>(state.range(0)));
  std::vector<std::uint8_t> visible(dragon().size());
  for (auto _ : state) {
    std::fill(visible.begin(), visible.end(), 1);
    benchmark::DoNotOptimize(remove_back_points(c, dragon().positions, dragon().normals, visible));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(dragon().size()));
}
BENCHMARK(BM_VisibilityDragonBackPoints)->Arg(1024)->Unit(benchmark::kMillisecond);

void BM_VisibilityDragonDepthBuffer(benchmark::State& state) {
  const Camera c = dragon_camera(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(build_depth_buffer(c, dragon().positions));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(dragon().size()));
}
BENCHMARK(BM_VisibilityDragonDepthBuffer)->Arg(512)->Arg(1024)->Arg(2048)->Unit(benchmark::kMillisecond);

void BM_VisibilityDragonWindowFilter(benchmark::State& state) {
  const Camera c = dragon_camera(static_cast<int>(state.range(0)));
  const DepthBuffer b = build_depth_buffer(c, dragon().positions);
  for (auto _ : state) benchmark::DoNotOptimize(window_hidden_pixels(b));
}
BENCHMARK(BM_VisibilityDragonWindowFilter)->Arg(512)->Arg(1024)->Arg(2048)->Unit(benchmark::kMillisecond);

void BM_VisibilityDragonPipeline(benchmark::State& state) {
  const Camera c = dragon_camera(static_cast<int>(state.range(0)));
  VisibilitySettings s;
  s.mode = VisibilityMode::pixel;
  s.gaps = state.range(1) ? GapMode::fill : GapMode::hide;
  for (auto _ : state) benchmark::DoNotOptimize(compute_visibility(c, view(dragon()), s));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(dragon().size()));
}
BENCHMARK(BM_VisibilityDragonPipeline)->Args({1024, 0})->Args({1024, 1})->Unit(benchmark::kMillisecond);

void BM_VisibilityDragonSurfaceMode(benchmark::State& state) {
  const Camera c = dragon_camera(1024);
  VisibilitySettings s;
  s.mode = VisibilityMode::surface;
  for (auto _ : state) benchmark::DoNotOptimize(compute_visibility(c, view(dragon()), s));
}
BENCHMARK(BM_VisibilityDragonSurfaceMode)->Unit(benchmark::kMillisecond);

void BM_VisibilityRandomDepthBuffer(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<Vec3f> pts(n);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  const Camera c = frame_bounds({-1, -1, -1}, {1, 1, 1}, 1024, 1024);
  for (auto _ : state) benchmark::DoNotOptimize(build_depth_buffer(c, pts));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_VisibilityRandomDepthBuffer)->Arg(1 << 20)->Arg(1 << 23)->Unit(benchmark::kMillisecond);

}  // namespace
