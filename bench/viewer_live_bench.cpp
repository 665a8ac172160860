// The viewer's live visibility (POST /api/visibility, viewer.h) on a million points sampled on the
// bundled dragon: the whole handler (parse the camera, compute_visible_mask with the server's
// reused scratch, pack the bits), and its parts side by side, so that a change shows where the
// time goes. Also the points in progressive order (what the server holds) against one Morton
// order (what a separate visibility copy would cost in memory), and the preparation stages.
// Run: build/bench/pointvis_bench --benchmark_filter=Viewer
#include <benchmark/benchmark.h>

#include "bench_support.h"
#include "pointvis/pointvis.h"
#include "pointvis/viewer.h"

namespace {

using namespace pointvis;

// The server's scene: progressive order, the cloud's own normals (sample_mesh gives face normals).
const ViewerScene& dragon_1m_scene() {
  static const ViewerScene scene = make_viewer_scene(bench::dragon_1m(), {}, {}, {}, ViewerSources{});
  return scene;
}

// The page's camera: the home view of a 1280 x 720 canvas (the default of a laptop's browser window).
Camera page_camera(const ViewerScene& scene, int width, int height) {
  return frame_bounds(scene.bounds.min, scene.bounds.max, width, height, 40, {0.4, 0.3, 1});
}

// The same million without normals: the scene estimates them once, and each request runs the
// pipeline's per-view rules on that estimate (compute_visible_masks with normals_estimate).
const ViewerScene& dragon_1m_scene_without_normals() {
  static const ViewerScene scene = [] {
    PointCloud cloud = bench::dragon_1m();
    cloud.normals.clear();
    return make_viewer_scene(cloud, {}, {}, {}, ViewerSources{});
  }();
  return scene;
}

// Args: image width, height. The whole request, as the server answers it (no socket).
void run_live_request(benchmark::State& state, const ViewerScene& scene) {
  ViewerWorkspace ws;
  const Camera camera = page_camera(scene, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const ViewerRequest request{"POST", "/api/visibility", camera_to_json(camera)};
  if (handle_viewer_request(scene, ws, request).status != 200) state.SkipWithError("the request failed");
  for (auto _ : state) benchmark::DoNotOptimize(handle_viewer_request(scene, ws, request));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(scene.positions.size()));
}
void BM_ViewerLiveRequest(benchmark::State& state) { run_live_request(state, dragon_1m_scene()); }
void BM_ViewerLiveRequestWithoutNormals(benchmark::State& state) {
  run_live_request(state, dragon_1m_scene_without_normals());
}
BENCHMARK(BM_ViewerLiveRequest)->Args({1280, 720})->Args({1920, 1080})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ViewerLiveRequestWithoutNormals)->Args({1280, 720})->Unit(benchmark::kMillisecond)->UseRealTime();

// Args: image width, height, Morton order (0: the server's progressive order, 1: one Morton order).
void BM_ViewerLiveCompute(benchmark::State& state) {
  const ViewerScene& scene = dragon_1m_scene();
  std::vector<Vec3f> positions = scene.positions, normals = scene.normals;
  if (state.range(2)) {
    const std::vector<std::uint32_t> order = spatial_order(scene.positions);
    for (std::size_t j = 0; j < order.size(); ++j) {
      positions[j] = scene.positions[order[j]];
      normals[j] = scene.normals[order[j]];
    }
  }
  const Camera camera = page_camera(scene, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  VisibilityScratch scratch;
  std::vector<std::uint8_t> mask(positions.size());
  const PointsView points{positions, normals, {}};
  compute_visible_mask(camera, points, scene.settings, mask, scratch);  // sizes the scratch
  for (auto _ : state) benchmark::DoNotOptimize(compute_visible_mask(camera, points, scene.settings, mask, scratch));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(positions.size()));
}
BENCHMARK(BM_ViewerLiveCompute)->Args({1280, 720, 0})->Args({1280, 720, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// The answer's encoding: a million 0/1 bytes to 125 KB of bits.
void BM_ViewerLiveEncode(benchmark::State& state) {
  const ViewerScene& scene = dragon_1m_scene();
  ViewerWorkspace ws;
  const Camera camera = page_camera(scene, 1280, 720);
  std::vector<std::uint8_t> mask(scene.positions.size());
  compute_visible_mask(camera, {scene.positions, scene.normals, {}}, scene.settings, mask, ws.live_scratch);
  for (auto _ : state) benchmark::DoNotOptimize(pack_mask_bits(mask));
}
BENCHMARK(BM_ViewerLiveEncode)->Unit(benchmark::kMillisecond)->UseRealTime();

// What the page waits for: the coarse level (progressive_first_level) against the whole order.
void BM_ViewerFirstLevel(benchmark::State& state) {
  const PointCloud& cloud = bench::dragon_1m();
  for (auto _ : state) benchmark::DoNotOptimize(progressive_first_level(cloud.positions));
}
BENCHMARK(BM_ViewerFirstLevel)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ViewerProgressiveOrder(benchmark::State& state) {
  const PointCloud& cloud = bench::dragon_1m();
  for (auto _ : state) benchmark::DoNotOptimize(progressive_order(cloud.positions));
}
BENCHMARK(BM_ViewerProgressiveOrder)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
