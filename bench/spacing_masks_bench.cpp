// The per-cloud and per-view costs around the visibility passes that a whole command pays:
// the point spacing estimate (once per cloud in surface mode) and writing a view's mask, as text
// (one line per point) and as bits, against reading the text back.
// Run: build/bench/pointvis_bench --benchmark_filter='Spacing|Mask'
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <unistd.h>

#include "bench_support.h"
#include "pointvis/pointvis.h"

namespace {

using namespace pointvis;

using pointvis::bench::dragon_1m;

// Half ones in no pattern, like a view's mask.
const std::vector<std::uint8_t>& mask_1m() {
  static const std::vector<std::uint8_t> mask = [] {
    std::vector<std::uint8_t> m(1'000'000);
    std::mt19937 rng(3);
    for (auto& v : m) v = static_cast<std::uint8_t>(rng() & 1);
    return m;
  }();
  return mask;
}

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("pointvis-bench-") + std::to_string(getpid()) + "-" + name))
      .string();
}

void BM_EstimatePointSpacing_Dragon1M(benchmark::State& state) {
  const PointCloud& c = dragon_1m();
  for (auto _ : state) benchmark::DoNotOptimize(estimate_point_spacing(c.positions));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(c.size()));
}

void BM_PackMaskBits_1M(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(pack_mask_bits(mask_1m()));
  state.SetItemsProcessed(state.iterations() * 1'000'000);
}

// Each includes the file system: write_file_atomic's temporary, fsync and rename.
void BM_WriteMaskFile_1M(benchmark::State& state) {
  const std::string path = temp_path("mask.txt");
  for (auto _ : state) write_mask_file(path, mask_1m());
  std::filesystem::remove(path);
  state.SetItemsProcessed(state.iterations() * 1'000'000);
}

void BM_ReadMaskFile_1M(benchmark::State& state) {
  const std::string path = temp_path("read-mask.txt");
  write_mask_file(path, mask_1m());
  for (auto _ : state) benchmark::DoNotOptimize(read_mask_file(path));
  std::filesystem::remove(path);
  state.SetItemsProcessed(state.iterations() * 1'000'000);
}

}  // namespace

BENCHMARK(BM_EstimatePointSpacing_Dragon1M)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PackMaskBits_1M)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteMaskFile_1M)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadMaskFile_1M)->Unit(benchmark::kMillisecond);
