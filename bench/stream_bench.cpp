// Streamed visibility (include/pointvis/stream.h): how fast the chunked reader and each pass go,
// in points per second of the file, from the page cache.
//
// The cloud is $POINTVIS_BENCH_STREAM_CLOUD when set, else 10^7 points sampled from the bundled
// dragon (xyz only, 120 MB, in file order, i.e. in random order over the surface, the sampler's),
// written once to the system temp folder and removed at exit. Counters: points/s of the whole
// run, and of pass 1 and pass 2 alone (StreamStats' timings). Views: 1 or 16 at 1024^2 around the
// dragon. The surface-mode runs pass the spacing, so they time the two passes only.
//
//   build/bench/pointvis_bench --benchmark_filter=BM_Stream --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "pointvis/io.h"
#include "pointvis/point_stream.h"
#include "pointvis/sample.h"
#include "pointvis/stream.h"

namespace {

class BenchCloud {
 public:
  BenchCloud() {
    if (const char* given = std::getenv("POINTVIS_BENCH_STREAM_CLOUD")) {
      path_ = given;
      return;
    }
    path_ = (std::filesystem::temp_directory_path() / "pointvis_stream_bench_1e7.ply").string();
    owned_ = true;
    pointvis::SampleSettings s;
    s.count = 10'000'000;
    pointvis::SampleFileOptions f;
    f.normals = false;
    pointvis::sample_mesh_to_ply(pointvis::read_mesh(std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply"), s, path_, f);
  }
  ~BenchCloud() {
    if (owned_) std::filesystem::remove(path_);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  bool owned_ = false;
};

const BenchCloud& cloud() {
  static const BenchCloud c;
  return c;
}

std::vector<pointvis::Camera> ring(int views) {
  std::vector<pointvis::Camera> cams;
  for (int k = 0; k < views; ++k) {
    const double a = 2 * 3.14159265358979 * k / views;
    pointvis::LookAt la;
    la.eye = {0.28 * std::cos(a), 0.12 + 0.2 * std::sin(3 * a), 0.28 * std::sin(a)};
    la.target = {-0.01, 0.12, 0};
    la.width = la.height = 1024;
    cams.push_back(pointvis::make_look_at_camera(la));
  }
  return cams;
}

void BM_StreamRead(benchmark::State& state) {
  const std::string& path = cloud().path();
  std::uint64_t points = 0;
  for (auto _ : state) {
    pointvis::PointChunkReader reader(path);
    pointvis::PointChunk chunk;
    points = 0;
    while (reader.next(chunk, std::size_t{1} << 20)) points += chunk.size();
    benchmark::DoNotOptimize(chunk.positions.data());
  }
  state.counters["points/s"] = benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * points * 12));
}
BENCHMARK(BM_StreamRead)->Unit(benchmark::kMillisecond)->UseRealTime();

// Arguments: views, mode (0 pixel, 1 surface).
void BM_StreamPasses(benchmark::State& state) {
  const std::vector<pointvis::Camera> cams = ring(static_cast<int>(state.range(0)));
  pointvis::VisibilitySettings s;
  s.mode = state.range(1) ? pointvis::VisibilityMode::surface : pointvis::VisibilityMode::pixel;
  s.point_spacing = 0.0002;
  double pass1 = 0, pass2 = 0;
  std::uint64_t points = 0;
  for (auto _ : state) {
    const pointvis::StreamStats st =
        pointvis::stream_visible_masks(cloud().path(), cams, s, [](const pointvis::MaskBits&) {});
    pass1 += st.ms_pass1;
    pass2 += st.ms_pass2;
    points = st.points;
  }
  const double n = static_cast<double>(points) * static_cast<double>(state.iterations());
  state.counters["points/s"] = benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["pass1 points/s"] = n / (pass1 / 1000);
  state.counters["pass2 points/s"] = n / (pass2 / 1000);
}
BENCHMARK(BM_StreamPasses)
    ->ArgsProduct({{1, 16}, {0, 1}})
    ->ArgNames({"views", "surface"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
