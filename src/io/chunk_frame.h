// Internal, for the chunked reader (point_stream.cpp): a piece of a file decoded in the frame of
// the whole file. The whole-file readers of PLY (double or integer coordinates) and text choose
// their origin from every point (choose_origin); a piece of the file alone would choose its own,
// and its floats would then differ from the whole file's. With a ChunkFrame the readers take the
// origin they are given instead and report the world coordinates they saw, from which the caller
// finds the whole file's origin after one pass (origin_for_bounds, point_stream.h). Nothing else
// of their decoding changes.
#pragma once

#include <span>
#include <string>

#include "pointvis/io.h"
#include "pointvis/point_stream.h"
#include "pointvis/scan_io.h"

namespace pointvis {

struct ChunkFrame {
  Vec3d origin{};           ///< in: positions are world coordinates minus this
  CoordinateBounds bounds;  ///< out: widened by every finite world coordinate that could move the origin
};

/// read_ply_bytes in `frame`: when the positions are wide (double or integer properties), they are
/// relative to frame.origin and widen frame.bounds; otherwise as read_ply_bytes (origin 0).
PlyData read_ply_bytes_in_frame(std::span<const std::byte> bytes, const std::string& source, ChunkFrame& frame);

/// read_text_columns_bytes in `frame`: positions relative to frame.origin (on the axes where it is
/// not 0, as read_text_columns shifts only those), every coordinate widening frame.bounds.
PointCloud read_text_columns_bytes_in_frame(std::span<const std::byte> bytes, const std::string& source,
                                            const TextColumns& columns, ChunkFrame& frame);

}  // namespace pointvis
