// sample_mesh's points streamed into a PLY file (sample.h, sample_mesh_to_ply): big test clouds,
// such as the 10^9 points of issue 14's measurements, without holding them.
#include <bit>
#include <cstring>
#include <string>
#include <vector>

#include "io/ply_layout.h"
#include "io/streamed_file.h"
#include "pointvis/error.h"
#include "pointvis/sample.h"

namespace pointvis {

void sample_mesh_to_ply(const Mesh& mesh, const SampleSettings& settings, const std::string& path,
                        const SampleFileOptions& options) {
  const bool colors = !mesh.colors.empty();
  // The records are the floats' bytes as they are in memory, so the file says this machine's order.
  std::string header = ply_header_start(std::endian::native == std::endian::big ? PlyFormat::binary_big_endian
                                                                                : PlyFormat::binary_little_endian) +
                       "comment written by pointvis sample\nelement vertex " + std::to_string(settings.count) +
                       "\nproperty float x\nproperty float y\nproperty float z\n";
  if (options.normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "end_header\n";
  const std::size_t record = 12 + (options.normals ? 12 : 0) + (colors ? 3 : 0);

  StreamedFile file(path);
  file.append(std::as_bytes(std::span<const char>(header)));
  std::vector<std::byte> bytes;
  sample_mesh_chunks(
      mesh, settings, options.chunk_points,
      [&](std::uint64_t, const PointCloud& chunk) {
        const std::size_t m = chunk.size();
        if (!options.normals && !colors) {
          file.append(std::as_bytes(std::span<const Vec3f>(chunk.positions)));
          return;
        }
        bytes.resize(m * record);
        for (std::size_t i = 0; i < m; ++i) {
          std::byte* r = bytes.data() + i * record;
          std::memcpy(r, &chunk.positions[i], 12);
          if (options.normals) std::memcpy(r + 12, &chunk.normals[i], 12);
          if (colors) std::memcpy(r + (options.normals ? 24 : 12), &chunk.colors[i], 3);
        }
        file.append(bytes);
      },
      options.normals, options.threads);
  file.commit();
}

}  // namespace pointvis
