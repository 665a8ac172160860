// One view of a cloud file from a camera JSON, through the library's two calls: the fast path
// itself (compute_visible_mask, a reused scratch) and the batch call with one camera
// (compute_visible_masks, which the Python module's visible() runs). The C++ side of
// bench/python_call.py, which writes the files, runs these and times pointvis.visible() on the
// same arrays in the same run (issue 13: Python within 10 % of the C++ call).
// Run: POINTVIS_BENCH_CLOUD=cloud.ply POINTVIS_BENCH_CAMERA=cam.json
//      build/bench/pointvis_bench --benchmark_filter=VisibleCall
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "pointvis/pointvis.h"

namespace {

using namespace pointvis;

struct Input {
  PointCloud cloud;
  Camera camera;
  double spacing = 0;
};

// The files named by the environment, read once; nothing when either is unset.
const std::optional<Input>& input() {
  static const std::optional<Input> in = []() -> std::optional<Input> {
    const char* cloud = std::getenv("POINTVIS_BENCH_CLOUD");
    const char* camera = std::getenv("POINTVIS_BENCH_CAMERA");
    if (!cloud || !camera) return std::nullopt;
    Input i{read_point_cloud(cloud), read_camera_json(camera), 0};
    i.spacing = estimate_point_spacing(i.cloud.positions);
    return i;
  }();
  return in;
}

// What python_call.py passes to visible(): the mode, the thread count and the cloud's spacing.
VisibilitySettings settings_for(const Input& in, bool surface, int threads) {
  VisibilitySettings s;
  s.mode = surface ? VisibilityMode::surface : VisibilityMode::pixel;
  s.threads = threads;
  s.point_spacing = in.spacing;
  return s;
}

// Args: surface (0 pixel, 1 surface), threads.
void BM_VisibleCallMask(benchmark::State& state) {
  const std::optional<Input>& in = input();
  if (!in) return state.SkipWithError("set POINTVIS_BENCH_CLOUD and POINTVIS_BENCH_CAMERA (bench/python_call.py does)");
  const VisibilitySettings s = settings_for(*in, state.range(0) != 0, static_cast<int>(state.range(1)));
  const PointsView points = view(in->cloud);
  std::vector<std::uint8_t> mask(in->cloud.size());
  VisibilityScratch scratch;
  for (auto _ : state) benchmark::DoNotOptimize(compute_visible_mask(in->camera, points, s, mask, scratch));
}
BENCHMARK(BM_VisibleCallMask)->ArgNames({"surface", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The batch call with one camera and the cloud's own normals, its mask copied out as visible() does.
void BM_VisibleCallMasks(benchmark::State& state) {
  const std::optional<Input>& in = input();
  if (!in) return state.SkipWithError("set POINTVIS_BENCH_CLOUD and POINTVIS_BENCH_CAMERA (bench/python_call.py does)");
  VisibleMasksSettings s;
  s.visibility = settings_for(*in, state.range(0) != 0, static_cast<int>(state.range(1)));
  const PointsView points = view(in->cloud);
  std::vector<std::uint8_t> out(in->cloud.size());
  std::vector<VisibilityScratch> scratch(1);  // one, as the module keeps per Python thread
  for (auto _ : state) {
    compute_visible_masks(points, {&in->camera, 1}, s,
                          [&](const VisibleView& v) { std::copy(v.visible.begin(), v.visible.end(), out.begin()); }, scratch)
        .rethrow_if_failed();
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_VisibleCallMasks)->ArgNames({"surface", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
