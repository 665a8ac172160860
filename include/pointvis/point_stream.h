// Reading a point file in chunks, never all of it at once: for clouds larger than memory
// (issue 14) and for front ends that want points as they come.
//
// Formats: binary and ascii PLY (the vertex element), LAS 1.0-1.4 (every point data format,
// 0-10), and XYZ text (io.h's 3, 6 or 9 columns). A chunk holds positions and, when the file has
// them, normals, decoded with the rules and checks of the whole-file readers (io.h, scan_io.h):
// point i of a chunk stream equals point i of read_point_cloud(path) bit for bit, and a bad record
// gives the same Error(bad_input) naming the file and the vertex / line / byte. Colours and other
// properties are not decoded (visibility does not need them).
//
// What the chunked readers do not do that read_point_cloud does:
// - PLY: only the vertex element is read. A mesh file without vertex normals yields points without
//   normals (read_point_cloud derives area-weighted ones from the faces); faces and other elements
//   after the vertices are not checked. A vertex element with list properties, or one preceded by
//   an element with list properties (binary), is refused: its records have no fixed place.
// - The origin (PointCloud::origin): the whole-file readers choose it from every point's
//   coordinates (read_las always, to keep the file's resolution; read_ply for double or integer
//   coordinates and the text reader for coordinates beyond kLocalCoordinateLimit, by choose_origin).
//   A chunked reader cannot see every point first, so it starts from a guess, `info().origin`: for
//   LAS read_las's rule on the header's bounds, for text the first point's, for PLY (0, 0, 0).
//   `coordinate_bounds()` tells, after a whole pass, which origin the whole-file reader chose
//   (origin_for_bounds), and `PointReadOptions::origin` lets a caller that found out otherwise read
//   again with it (stream.h does this). The guess is right for every file whose coordinates need no
//   origin (float PLY, small coordinates) and for LAS files whose header bounds are right.
// - XYZ text states no point count: `info().count_known` is false until `count_points` counted them.
//
// Thread safety: one reader per thread; different readers of one file are independent.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pointvis/point_cloud.h"
#include "pointvis/vec.h"

namespace pointvis {

enum class PointFileFormat { ply_binary, ply_ascii, las, xyz };

/// "binary PLY", "ascii PLY", "LAS", "XYZ text".
const char* point_file_format_name(PointFileFormat format);

/// What a point file holds, from its header alone.
struct PointFileInfo {
  std::string path;
  PointFileFormat format = PointFileFormat::ply_binary;
  std::uint64_t file_size = 0;  ///< bytes
  bool count_known = true;      ///< false for XYZ text (no header)
  std::uint64_t point_count = 0;
  bool has_normals = false;
  /// Fixed-size records (binary PLY, LAS): point i is the record_size bytes from data_offset +
  /// i * record_size, so any range of points can be read on its own. 0 for text.
  std::uint32_t record_size = 0;
  /// Where the points start: the first record, or for XYZ text the first data line (after a
  /// header line and comments; for ascii PLY the line after end_header).
  std::uint64_t data_offset = 0;
  /// Positions are world coordinates minus this (see the top of this file).
  Vec3d origin{};
  /// LAS: the header's scale, offset and stated bounds, to tell the origin from point bounds.
  Vec3d las_scale{1, 1, 1}, las_offset{}, las_bounds_min{}, las_bounds_max{};
};

/// The smallest and largest world coordinate per axis over the points read (finite ones only;
/// lo > hi on an axis with none), of the coordinates that can move the origin: LAS, PLY double or
/// integer coordinates, text. Empty for float PLY.
struct CoordinateBounds {
  Vec3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity()};
  Vec3d hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           -std::numeric_limits<double>::infinity()};
  bool empty() const { return !(lo.x <= hi.x) && !(lo.y <= hi.y) && !(lo.z <= hi.z); }
  /// Takes in the finite coordinates of `world`.
  void widen(const Vec3d& world);
};

/// The origin the whole-file reader gives a file whose points span `bounds` (all points of the
/// file): read_las's rule for LAS, choose_origin's for the others; (0, 0, 0) for empty bounds.
Vec3d origin_for_bounds(const PointFileInfo& info, const CoordinateBounds& bounds);

struct PointReadOptions {
  /// Decode positions relative to this origin instead of `info().origin`'s guess (see the top).
  std::optional<Vec3d> origin;
};

/// Points [first, first + positions.size()) of a file.
struct PointChunk {
  std::uint64_t first = 0;
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;  ///< empty when the file has none
  std::size_t size() const { return positions.size(); }
  PointsView view() const { return {positions, normals, {}}; }
};

/// Reads a point file chunk by chunk. Opening reads and checks the header only (Error(bad_input)
/// as the whole-file readers, naming the path: unreadable file, unknown extension, bad header, a
/// claimed count the file cannot hold, LAZ). Reads are plain POSIX reads at computed offsets.
class PointChunkReader {
 public:
  explicit PointChunkReader(const std::string& path, const PointReadOptions& options = {});
  ~PointChunkReader();
  PointChunkReader(PointChunkReader&&) noexcept;
  PointChunkReader& operator=(PointChunkReader&&) noexcept;

  const PointFileInfo& info() const;

  /// Reads only points [first, end) from now on (end clamped to the point count), starting at
  /// `first`. Fixed-size records only; text files take first = 0 (Error(bad_argument) otherwise).
  void select(std::uint64_t first, std::uint64_t end = std::numeric_limits<std::uint64_t>::max());

  /// Replaces `chunk` with the next up to `max_points` (>= 1) points of the selection; false, and
  /// an empty chunk, when none are left. Throws Error(bad_input) for a bad record or a file that
  /// ends before the points its header declares.
  bool next(PointChunk& chunk, std::size_t max_points);

  /// The coordinate bounds of the points read since opening (every point read, across
  /// selections).
  const CoordinateBounds& coordinate_bounds() const;

  struct State;  ///< the implementation's (src/io/point_stream.cpp)

 private:
  std::unique_ptr<State> state_;
};

/// Points in the file: the header's count, or for XYZ text a pass counting its data lines (lines
/// that are not blank and not comments; malformed lines are counted, not checked).
std::uint64_t count_points(const PointFileInfo& info);

/// The header of `path` alone (what PointChunkReader(path).info() returns).
PointFileInfo inspect_point_file(const std::string& path);

}  // namespace pointvis
