// PLY reading speed (src/io/ply_read.cpp), reported as bytes/s of file read.
//
// "File" benchmarks read the file through read_point_cloud (what the CLI does); "Bytes" ones parse
// bytes already in memory, which is the parser alone; "FileBytes" is read_file_bytes alone and
// "FileThenBytes" the two public calls one after the other. The synthetic clouds are written once
// to the system temp folder and removed at exit. Issue 4's target: 1M points with normals (and
// colours) from the page cache in <= 30 ms, >= 1 GB/s; run with --benchmark_repetitions=5 and read
// the medians.
//
// BM_PlyFile_Dragon1M reads $POINTVIS_BENCH_DRAGON1M (default /tmp/dragon1m.ply), made with
//   pointvis sample data/dragon_res2.ply -n 1000000 -o /tmp/dragon1m.ply
// and is skipped when that file is missing.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "pointvis/io.h"

namespace {

using pointvis::PlyFormat;

// A synthetic cloud file kept for the whole run.
class SyntheticPly {
 public:
  enum class Attributes { xyz, normals, normals_colors };
  SyntheticPly(std::size_t points, Attributes attributes, PlyFormat format) {
    const bool with_normals = attributes != Attributes::xyz;
    const bool with_colors = attributes == Attributes::normals_colors;
    pointvis::PointCloud cloud;
    std::mt19937 random(42);
    std::uniform_real_distribution<float> coordinate(-1.0f, 1.0f);
    cloud.positions.resize(points);
    for (auto& p : cloud.positions) p = {coordinate(random), coordinate(random), coordinate(random)};
    if (with_normals) {
      cloud.normals.resize(points);
      for (auto& n : cloud.normals) n = {coordinate(random), coordinate(random), 1.0f};
    }
    if (with_colors) {
      cloud.colors.resize(points);
      for (std::size_t i = 0; i < points; ++i)
        cloud.colors[i] = {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i >> 8), 7};
    }
    const char* encoding = format == PlyFormat::ascii                  ? "ascii"
                           : format == PlyFormat::binary_little_endian ? "le"
                                                                       : "be";
    path_ = (std::filesystem::temp_directory_path() /
             ("pointvis_bench_" + std::to_string(points) + (with_colors ? "_nc_" : with_normals ? "_n_" : "_xyz_") + encoding +
              "_" + std::to_string(::getpid()) + ".ply"))
                .string();
    pointvis::PlyWriteOptions options;
    options.format = format;
    pointvis::write_ply(path_, cloud, options);
    bytes_ = pointvis::read_file_bytes(path_);
  }
  ~SyntheticPly() { std::remove(path_.c_str()); }
  SyntheticPly(const SyntheticPly&) = delete;
  SyntheticPly& operator=(const SyntheticPly&) = delete;
  const std::string& path() const { return path_; }
  const std::vector<std::byte>& bytes() const { return bytes_; }

 private:
  std::string path_;
  std::vector<std::byte> bytes_;
};

using Attributes = SyntheticPly::Attributes;

// Each file is written on first use (so a filtered run writes only the ones it reads) and removed
// at exit.
template <std::size_t Points, Attributes What, PlyFormat Format>
const SyntheticPly& synthetic_ply() {
  static const SyntheticPly ply(Points, What, Format);
  return ply;
}
constexpr auto* xyz_1m = &synthetic_ply<1'000'000, Attributes::xyz, PlyFormat::binary_little_endian>;
constexpr auto* normals_1m = &synthetic_ply<1'000'000, Attributes::normals, PlyFormat::binary_little_endian>;
constexpr auto* full_1m = &synthetic_ply<1'000'000, Attributes::normals_colors, PlyFormat::binary_little_endian>;
constexpr auto* full_1m_big_endian = &synthetic_ply<1'000'000, Attributes::normals_colors, PlyFormat::binary_big_endian>;
constexpr auto* full_100k_ascii = &synthetic_ply<100'000, Attributes::normals_colors, PlyFormat::ascii>;

std::string dragon_1m_path() {
  const char* from_environment = std::getenv("POINTVIS_BENCH_DRAGON1M");
  return from_environment != nullptr ? from_environment : "/tmp/dragon1m.ply";
}

std::string dragon_path() { return std::string(POINTVIS_DATA_DIR) + "/dragon_res2.ply"; }

void parse_bytes(benchmark::State& state, const std::vector<std::byte>& bytes) {
  for (auto _ : state) {
    pointvis::PlyData data = pointvis::read_ply_bytes(bytes, "bench");
    benchmark::DoNotOptimize(data.points.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes.size()));
}

void read_file(benchmark::State& state, const std::string& path) {
  std::error_code error;
  const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path, error));
  if (error) {
    state.SkipWithError(("cannot find " + path).c_str());
    return;
  }
  for (auto _ : state) {
    pointvis::PointCloud cloud = pointvis::read_point_cloud(path);
    benchmark::DoNotOptimize(cloud.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * size);
}

// read_ply, not read_point_cloud: for a mesh without normals the latter also computes normals.
void read_mesh_file(benchmark::State& state, const std::string& path) {
  const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    pointvis::PlyData data = pointvis::read_ply(path);
    benchmark::DoNotOptimize(data.points.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * size);
}

void read_bytes_only(benchmark::State& state, const std::string& path) {
  const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    std::vector<std::byte> bytes = pointvis::read_file_bytes(path);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * size);
}

void read_then_parse(benchmark::State& state, const std::string& path) {
  const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    const std::vector<std::byte> bytes = pointvis::read_file_bytes(path);
    pointvis::PlyData data = pointvis::read_ply_bytes(bytes, path);
    benchmark::DoNotOptimize(data.points.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * size);
}

void BM_PlyFile_Dragon(benchmark::State& state) { read_mesh_file(state, dragon_path()); }
void BM_PlyBytes_Dragon(benchmark::State& state) {
  const std::vector<std::byte> bytes = pointvis::read_file_bytes(dragon_path());
  parse_bytes(state, bytes);
}
void BM_PlyFile_Synthetic1M_xyz(benchmark::State& state) { read_file(state, xyz_1m().path()); }
void BM_PlyBytes_Synthetic1M_xyz(benchmark::State& state) { parse_bytes(state, xyz_1m().bytes()); }
void BM_PlyFile_Synthetic1M_xyz_normals(benchmark::State& state) { read_file(state, normals_1m().path()); }
void BM_PlyBytes_Synthetic1M_xyz_normals(benchmark::State& state) { parse_bytes(state, normals_1m().bytes()); }
void BM_PlyFile_Synthetic1M_xyz_normals_colors(benchmark::State& state) { read_file(state, full_1m().path()); }
void BM_PlyFileThenBytes_Synthetic1M_xyz_normals_colors(benchmark::State& state) {
  read_then_parse(state, full_1m().path());
}
void BM_FileBytes_Synthetic1M_xyz_normals_colors(benchmark::State& state) {
  read_bytes_only(state, full_1m().path());
}
void BM_PlyFile_Synthetic1M_xyz_normals_colors_big_endian(benchmark::State& state) {
  read_file(state, full_1m_big_endian().path());
}
void BM_PlyFile_Dragon1M(benchmark::State& state) { read_file(state, dragon_1m_path()); }
void BM_PlyBytes_Synthetic1M_xyz_normals_colors(benchmark::State& state) { parse_bytes(state, full_1m().bytes()); }
void BM_PlyBytes_Synthetic1M_xyz_normals_colors_big_endian(benchmark::State& state) {
  parse_bytes(state, full_1m_big_endian().bytes());
}
void BM_PlyBytes_Synthetic100k_ascii(benchmark::State& state) { parse_bytes(state, full_100k_ascii().bytes()); }

BENCHMARK(BM_PlyFile_Dragon)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyBytes_Dragon)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyFile_Synthetic1M_xyz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyBytes_Synthetic1M_xyz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyFile_Synthetic1M_xyz_normals)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyBytes_Synthetic1M_xyz_normals)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyFile_Synthetic1M_xyz_normals_colors)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyFileThenBytes_Synthetic1M_xyz_normals_colors)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FileBytes_Synthetic1M_xyz_normals_colors)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyFile_Synthetic1M_xyz_normals_colors_big_endian)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyFile_Dragon1M)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyBytes_Synthetic1M_xyz_normals_colors)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyBytes_Synthetic1M_xyz_normals_colors_big_endian)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyBytes_Synthetic100k_ascii)->Unit(benchmark::kMillisecond);

}  // namespace
