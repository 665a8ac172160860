// Streamed masks into files (stream.h, stream_visible_mask_files), and the figures the CLI uses to
// choose between the in-memory and the streamed path.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <system_error>

#include "io/open_file_limit.h"
#include "io/streamed_file.h"
#include "pointvis/error.h"
#include "pointvis/stream.h"

namespace pointvis {

std::uint64_t mask_file_offset(MaskFileFormat format, std::uint64_t point) {
  return format == MaskFileFormat::bits ? point / 8 : 2 * point;
}

std::uint64_t mask_file_size(MaskFileFormat format, std::uint64_t points) {
  return format == MaskFileFormat::bits ? (points + 7) / 8 : 2 * points;
}

StreamStats stream_visible_mask_files(const std::string& path, std::span<const Camera> cameras,
                                      const VisibilitySettings& settings, std::span<const std::string> outputs,
                                      MaskFileFormat format, const StreamSettings& stream) {
  if (outputs.size() != cameras.size())
    throw_bad_argument("stream_visible_mask_files: " + std::to_string(outputs.size()) + " output paths for " +
                       std::to_string(cameras.size()) + " cameras");
  namespace fs = std::filesystem;
  for (const std::string& out : outputs) {
    std::error_code ec;
    if (fs::exists(out, ec) && fs::equivalent(out, path, ec))
      throw_bad_argument("the output '" + out + "' is the input cloud; refusing to overwrite it");
  }
  // Every view's file stays open until the run ends (its pieces come chunk by chunk).
  if (!outputs.empty()) make_room_for_open_files(outputs.size(), outputs.front());
  std::vector<StreamedFile> files;
  files.reserve(outputs.size());
  for (const std::string& out : outputs) files.emplace_back(out);
  std::string text;
  auto sink = [&](const MaskBits& m) {
    StreamedFile& file = files[m.view];
    if (format == MaskFileFormat::bits) {
      file.write_at(mask_file_offset(format, m.first), std::as_bytes(m.bytes));
      return;
    }
    text.resize(2 * m.count);
    for (std::uint64_t k = 0; k < m.count; ++k) {
      text[2 * k] = (m.bytes[k / 8] >> (k % 8)) & 1 ? '1' : '0';
      text[2 * k + 1] = '\n';
    }
    file.write_at(mask_file_offset(format, m.first), std::as_bytes(std::span<const char>(text)));
  };
  StreamStats stats = stream_visible_masks(path, cameras, settings, sink, stream);
  for (StreamedFile& file : files) file.commit();
  return stats;
}

std::uint64_t in_memory_bytes_estimate(const PointFileInfo& info, std::size_t workers) {
  const std::uint64_t points =
      info.count_known ? info.point_count : info.file_size / 24;  // stream.h: short XYZ lines, an upper bound
  std::uint64_t per_point = 12 + 12 + 24 + 8 + 4 + 17 * std::max<std::size_t>(1, workers);
  if (info.format == PointFileFormat::las) per_point += 16;
  return points * per_point;
}

int launched_process_count() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* value = std::getenv(name)) {
      const int count = std::atoi(value);
      if (count > 0) return count;
    }
  return 0;
}

}  // namespace pointvis
