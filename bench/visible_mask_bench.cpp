// The fast path (compute_visible_mask) on the bundled dragon and on a million points sampled on
// it: image size, thread count, mode, and spatial order against file order; and the million off the
// image's centre.
// Run: build/bench/pointvis_bench --benchmark_filter=VisibleMask
#include <benchmark/benchmark.h>

#include "bench_support.h"
#include "pointvis/pointvis.h"

namespace {

using namespace pointvis;

struct Cloud {
  PointCloud file_order, spatial;
  double spacing = 0;
};

Cloud make_cloud(PointCloud c) {
  Cloud out;
  out.spacing = estimate_point_spacing(c.positions);
  out.spatial = reorder_points(c, spatial_order(c.positions));
  out.file_order = std::move(c);
  return out;
}

const Cloud& dragon() {
  static const Cloud cloud = make_cloud(read_point_cloud(std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply"));
  return cloud;
}

const Cloud& dragon_1m() {
  static const Cloud cloud = make_cloud(pointvis::bench::dragon_1m());
  return cloud;
}

Camera camera_for(const PointCloud& c, int size) {
  const Bounds b = bounding_box(c.positions);
  return frame_bounds(b.min, b.max, size, size, 40, {0.2, 0.25, 1});
}

// The same view of a box twice the cloud's height, the cloud in its upper half: the points land in
// the upper half of the image (a scene whose objects are not centred), where bands of image rows
// split the work unevenly.
Camera off_centre_camera_for(const PointCloud& c, int size) {
  const Bounds b = bounding_box(c.positions);
  Vec3f low = b.min;
  low.y -= b.max.y - b.min.y;
  return frame_bounds(low, b.max, size, size, 40, {0.2, 0.25, 1});
}

// Args: image side, threads, surface mode (0/1), spatial order (0/1).
void run(benchmark::State& state, const Cloud& cloud, bool off_centre = false,
         VisibilitySettings::SplatPass splat = VisibilitySettings::SplatPass::automatic) {
  const PointCloud& pts = state.range(3) ? cloud.spatial : cloud.file_order;
  const int side = static_cast<int>(state.range(0));
  const Camera c = off_centre ? off_centre_camera_for(pts, side) : camera_for(pts, side);
  VisibilitySettings s;
  s.threads = static_cast<int>(state.range(1));
  s.mode = state.range(2) ? VisibilityMode::surface : VisibilityMode::pixel;
  s.point_spacing = cloud.spacing;
  s.splat_pass = splat;
  VisibilityScratch scratch;
  std::vector<std::uint8_t> mask(pts.size());
  compute_visible_mask(c, view(pts), s, mask, scratch);  // sizes the scratch
  for (auto _ : state) benchmark::DoNotOptimize(compute_visible_mask(c, view(pts), s, mask, scratch));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
}

void BM_VisibleMaskDragon(benchmark::State& state) { run(state, dragon()); }
// Surface mode on 2 threads with pass 1b's bands of rows instead of each thread's own front image
// (VisibilitySettings::splat_pass): the automatic choice at these sizes is the thread images.
void BM_VisibleMaskDragon1MBands(benchmark::State& state) { run(state, dragon_1m(), false, VisibilitySettings::SplatPass::bands); }
void BM_VisibleMaskDragon1M(benchmark::State& state) { run(state, dragon_1m()); }
void BM_VisibleMaskDragon1MOffCentre(benchmark::State& state) { run(state, dragon_1m(), true); }

BENCHMARK(BM_VisibleMaskDragon)
    ->ArgNames({"size", "threads", "surface", "spatial"})
    ->ArgsProduct({{512, 1024, 2048}, {1, 2}, {0, 1}, {1}})
    ->Args({1024, 2, 0, 0})
    ->Args({1024, 2, 1, 0})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_VisibleMaskDragon1M)
    ->ArgNames({"size", "threads", "surface", "spatial"})
    ->ArgsProduct({{1024}, {1, 2}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_VisibleMaskDragon1MBands)
    ->ArgNames({"size", "threads", "surface", "spatial"})
    ->Args({1024, 2, 1, 1})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_VisibleMaskDragon1MOffCentre)
    ->ArgNames({"size", "threads", "surface", "spatial"})
    ->ArgsProduct({{1024}, {2}, {1}, {1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
