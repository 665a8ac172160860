// The streaming sampler (sample.h: sample_mesh_chunks, sample_mesh_to_ply) against sample_mesh:
// the same points bit for bit, whatever the chunk size and thread count, and a file that reads
// back as them.
#include <gtest/gtest.h>

#include <bit>
#include <filesystem>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

bool same_bits(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::bit_cast<std::array<std::uint32_t, 3>>(a[i]) != std::bit_cast<std::array<std::uint32_t, 3>>(b[i])) return false;
  return true;
}

TEST(SampleMeshChunks, ConcatenatedChunksAreSampleMesh) {
  const Mesh mesh = read_mesh(test::data_path("spot.ply"));
  for (SampleNormals normals : {SampleNormals::face, SampleNormals::interpolated}) {
    SampleSettings s;
    s.count = 20011;
    s.seed = 42;
    s.normals = normals;
    const PointCloud whole = sample_mesh(mesh, s);
    for (const auto& setting : {std::pair{std::size_t{1000}, 2}, std::pair{std::size_t{7}, 1}, std::pair{std::size_t{1} << 20, 0}}) {
      const std::size_t chunk = setting.first;  // not a structured binding: clang 14 cannot capture those
      const int threads = setting.second;
      PointCloud joined;
      sample_mesh_chunks(mesh, s, chunk, [&](std::uint64_t first, const PointCloud& c) {
        EXPECT_EQ(first, joined.size());
        EXPECT_LE(c.size(), chunk);
        joined.positions.insert(joined.positions.end(), c.positions.begin(), c.positions.end());
        joined.normals.insert(joined.normals.end(), c.normals.begin(), c.normals.end());
        joined.colors.insert(joined.colors.end(), c.colors.begin(), c.colors.end());
      }, true, threads);
      EXPECT_TRUE(same_bits(joined.positions, whole.positions));
      EXPECT_TRUE(same_bits(joined.normals, whole.normals));
      ASSERT_EQ(joined.colors.size(), whole.colors.size());
      for (std::size_t i = 0; i < whole.colors.size(); ++i) ASSERT_TRUE(joined.colors[i] == whole.colors[i]) << i;
    }
  }
  EXPECT_THROW(sample_mesh_chunks(mesh, {}, 0, [](std::uint64_t, const PointCloud&) {}), Error);
}

TEST(SampleMeshToPly, TheFileReadsBackAsSampleMesh) {
  test::TempDir dir;
  const Mesh mesh = read_mesh(test::data_path("dragon_res3.ply"));
  SampleSettings s;
  s.count = 12345;
  const PointCloud whole = sample_mesh(mesh, s);
  SampleFileOptions options;
  options.chunk_points = 1000;
  sample_mesh_to_ply(mesh, s, dir.file("with.ply"), options);
  const PointCloud with = read_ply(dir.file("with.ply")).points;
  EXPECT_TRUE(same_bits(with.positions, whole.positions));
  EXPECT_TRUE(same_bits(with.normals, whole.normals));
  options.normals = false;
  sample_mesh_to_ply(mesh, s, dir.file("without.ply"), options);
  const PointCloud without = read_ply(dir.file("without.ply")).points;
  EXPECT_TRUE(same_bits(without.positions, whole.positions));
  EXPECT_FALSE(without.has_normals());
  // 12 bytes a point after the header.
  const std::string bytes = test::read_text(dir.file("without.ply"));
  EXPECT_EQ(bytes.size() - (bytes.find("end_header\n") + 11), 12u * s.count);
  // A mesh it cannot sample leaves no file, not even a temporary one.
  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW(sample_mesh_to_ply(flat, s, dir.file("flat.ply")), Error);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.path().filename().string().rfind("flat", 0) == 0;
  EXPECT_EQ(files, 0u);
}

}  // namespace
}  // namespace pointvis
