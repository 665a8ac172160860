// Reading and writing clouds and meshes. Every reader is safe on untrusted input: it checks
// every read and throws Error(bad_input) naming the file and the line (text) or element index
// and byte offset (binary) and what was expected. Nothing is ever read past the data, and a
// truncated file is an error, never zeros. Writers go through write_file_atomic (files.h), so a
// failure never leaves a partial or destroyed file; they throw Error(write_failed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pointvis/files.h"
#include "pointvis/point_cloud.h"

namespace pointvis {

// ---- PLY ------------------------------------------------------------------------------------
// ascii, binary_little_endian and binary_big_endian 1.0; any property order; all scalar types
// (char/int8 ... double/float64). Element "vertex" with x, y, z is required; nx, ny, nz and
// red, green, blue (uchar, or float/double in [0, 1]) are optional; other vertex scalar
// properties are kept in PointCloud::extra; other elements are skipped. Faces are read from the
// element "face", list property "vertex_indices" or "vertex_index" (any list types); polygons with
// more than three corners are fan-triangulated.
// Validation: NaN/Inf coordinates or normals and zero-length normals are errors naming the vertex;
// so are face indices out of range.

enum class PlyFormat { ascii, binary_little_endian, binary_big_endian };

struct PlyData {
  PointCloud points;  ///< the vertex element
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< empty when the file has no faces
  PlyFormat format = PlyFormat::binary_little_endian;
};

PlyData read_ply(const std::string& path);
/// Parses PLY bytes already in memory; `source` names them in errors.
PlyData read_ply_bytes(std::span<const std::byte> bytes, const std::string& source);

struct PlyWriteOptions {
  PlyFormat format = PlyFormat::binary_little_endian;
  /// When non-empty (one per point, 0 or 1), written as the vertex property `uchar visible`.
  std::span<const std::uint8_t> visible;
  std::string comment = "written by pointvis";
};

/// Writes x y z (float), nx ny nz (float) when present, red green blue (uchar) when present,
/// every `extra` attribute with its own type, then `visible` when given.
void write_ply(const std::string& path, const PointCloud& cloud, const PlyWriteOptions& options = {});
/// Writes a mesh as vertices + faces (uchar count, int indices).
void write_ply_mesh(const std::string& path, const Mesh& mesh, const PlyWriteOptions& options = {});

// ---- OBJ --------------------------------------------------------------------------------------
/// Wavefront OBJ through tinyobjloader; polygons triangulated; vertex colours (the "v x y z r g b"
/// extension) kept; normals per vertex when the file gives one per position.
Mesh read_obj(const std::string& path);

// ---- XYZ text ---------------------------------------------------------------------------------
/// One point per line, 3, 6 or 9 columns: `x y z`, `x y z nx ny nz` or `x y z nx ny nz r g b`
/// (colours as integers 0..255). Six columns are always a normal, never a colour: the file does
/// not say which, so colours need the nine-column form. Separators: spaces, tabs or commas. Lines
/// end at "\n", "\r\n" or "\r". Blank lines and lines starting with '#' or '//' are skipped. All
/// lines must have the same column count; a zero normal is an error naming the line.
PointCloud read_xyz(const std::string& path);
/// Writes `x y z [nx ny nz [r g b]]` per line (shortest float text that reads back the same).
/// Throws Error(bad_argument) for a cloud with colours but no normals, which XYZ text cannot hold.
void write_xyz(const std::string& path, const PointCloud& cloud);

// ---- by file extension ------------------------------------------------------------------------
/// .ply, .obj, .xyz (XYZ text), .txt/.csv (columns detected, see scan_io.h), .pts, .las (positions
/// relative to LasData::origin: use read_las for world coordinates; .laz is refused with an
/// explanation), .pcd. A mesh file yields all its vertices, with area-weighted vertex normals when
/// the file has none (see sample.h). A file with no points gives an empty cloud.
PointCloud read_point_cloud(const std::string& path);
/// .ply or .obj.
Mesh read_mesh(const std::string& path);
/// .ply (options apply), .xyz/.txt (text), .pcd (binary) or .las (LAS 1.2, format 2 with colours
/// else 0, no normals; the decimal scale at or just above a float's resolution at the largest
/// coordinate, so reading it back gives the same coordinates to within half a step; offset at the
/// box's corner). Only PLY takes `options.visible`; the others refuse it (bad_argument).
void write_point_cloud(const std::string& path, const PointCloud& cloud,
                       const PlyWriteOptions& options = {});

}  // namespace pointvis
