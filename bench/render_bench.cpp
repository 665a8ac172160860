// Rendering throughput: 1M random points with normals into a 1024 x 1024 image, as 1-pixel
// points and as 3 x 3 splats (square and disk), shaded with the headlight.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <random>

#include "pointvis/camera.h"
#include "pointvis/render.h"

namespace {

using namespace pointvis;

// Uniform in the cube [-1, 1]^3 with random unit normals; fixed seed so every run draws the same.
const PointCloud& random_cube_cloud() {
  static const PointCloud cloud = [] {
    constexpr std::size_t kPoints = 1'000'000;
    PointCloud c;
    std::mt19937 rng(12345);
    std::uniform_real_distribution<float> coordinate(-1.0f, 1.0f);
    std::normal_distribution<float> gaussian(0.0f, 1.0f);
    c.positions.reserve(kPoints);
    c.normals.reserve(kPoints);
    while (c.positions.size() < kPoints) {
      const Vec3f n{gaussian(rng), gaussian(rng), gaussian(rng)};
      if (length(n) < 1e-3f) continue;
      c.positions.push_back({coordinate(rng), coordinate(rng), coordinate(rng)});
      c.normals.push_back(normalize(n));
    }
    return c;
  }();
  return cloud;
}

void render_random_points(benchmark::State& state, int splat_size, SplatShape shape) {
  const PointCloud& cloud = random_cube_cloud();
  const Camera camera = frame_bounds({-1, -1, -1}, {1, 1, 1}, 1024, 1024);
  RenderSettings settings;
  settings.splat_size = splat_size;
  settings.splat_shape = shape;
  for (auto _ : state) {
    Image image = render_points(camera, view(cloud), {}, settings);
    benchmark::DoNotOptimize(image.rgb.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(cloud.size()));
}

void BM_RenderPoints1px(benchmark::State& state) { render_random_points(state, 1, SplatShape::square); }
void BM_RenderSquareSplats3px(benchmark::State& state) { render_random_points(state, 3, SplatShape::square); }
void BM_RenderDiskSplats3px(benchmark::State& state) { render_random_points(state, 3, SplatShape::disk); }

// Unshaded, to show what shading costs.
void BM_RenderPoints1pxFlat(benchmark::State& state) {
  const PointCloud& cloud = random_cube_cloud();
  const Camera camera = frame_bounds({-1, -1, -1}, {1, 1, 1}, 1024, 1024);
  RenderSettings settings;
  settings.shading = false;
  for (auto _ : state) {
    Image image = render_points(camera, view(cloud), {}, settings);
    benchmark::DoNotOptimize(image.rgb.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(cloud.size()));
}

BENCHMARK(BM_RenderPoints1px)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderPoints1pxFlat)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderSquareSplats3px)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderDiskSplats3px)->Unit(benchmark::kMillisecond);

}  // namespace
