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
// red, green, blue (or diffuse_red..., or r g b) are optional; every other vertex scalar property
// is kept in PointCloud::extra; other elements are skipped. Faces are read from the element "face",
// list property "vertex_indices" or "vertex_index" (any list types); polygons with more than three
// corners are fan-triangulated.
// Positions stored wider than a float (double, 32-bit integers) are read in double and kept
// relative to an origin when large (PointCloud::origin, choose_origin), as write_ply writes them.
// Colours: uchar as they are, ushort scaled from 0..65535; any other type is read as numbers in
// [0, 1] (floats, Open3D's convention: scaled by 255) or [0, 255], decided over the whole cloud
// (colors_from_numbers); a value outside both is an error, never a black or white cloud.
// Unusable vertices keep their slot (PointCloud): NaN/Inf coordinates are kept, NaN/Inf/zero
// normals become (0, 0, 0), "no normal". Face indices out of range are errors.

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

/// Writes x y z (float; double world coordinates origin + position when the cloud has an origin),
/// nx ny nz (float) when present, red green blue (uchar) when present, every `extra` attribute with
/// its own type, then `visible` when given.
void write_ply(const std::string& path, const PointCloud& cloud, const PlyWriteOptions& options = {});
/// Writes a mesh as vertices + faces (uchar count, int indices).
void write_ply_mesh(const std::string& path, const Mesh& mesh, const PlyWriteOptions& options = {});

// ---- OBJ --------------------------------------------------------------------------------------
/// Wavefront OBJ through tinyobjloader; polygons triangulated; vertex colours (the "v x y z r g b"
/// extension) kept; normals per vertex when the file gives one per position. A line that is not an
/// OBJ statement (v, vn, vt, f, g, o, usemtl, ... or a '#' comment) is an error naming it, so a
/// file of garbage is an error rather than an empty mesh; coordinates must be finite.
Mesh read_obj(const std::string& path);
/// Parses OBJ bytes already in memory; `source` names them in errors.
Mesh read_obj_bytes(std::span<const std::byte> bytes, const std::string& source);

// ---- XYZ text ---------------------------------------------------------------------------------
/// read_text_columns(path) (scan_io.h): one parser for .xyz, .txt and .csv. Without a header line
/// the column count decides: 3 `x y z`, 4 `x y z i`, 6 `x y z nx ny nz`, 7 `x y z i r g b`, 9
/// `x y z nx ny nz r g b`. Six columns are always a normal, never a colour: the file does not say
/// which, so colours need the nine-column form (or a header line naming them).
PointCloud read_xyz(const std::string& path);
/// Writes `x y z [nx ny nz [r g b]]` per line: shortest float text that reads back the same, or for
/// a cloud with an origin the world coordinates in double (which read back relative to an origin).
/// Throws Error(bad_argument) for a cloud with colours but no normals, which XYZ text cannot hold.
void write_xyz(const std::string& path, const PointCloud& cloud);

// ---- by file extension ------------------------------------------------------------------------
/// .ply, .obj, .xyz (XYZ text), .txt/.csv (columns detected, see scan_io.h), .pts, .las (.laz is
/// refused with an explanation), .pcd. Every point keeps its slot, and every numeric vertex
/// property the format has is kept (PointCloud::extra). Large coordinates are kept relative to
/// PointCloud::origin (LAS always where floats would lose the file's resolution; PLY, PCD and text
/// when stored wider than a float). A mesh file yields all its vertices, with area-weighted vertex
/// normals when the file has none (see sample.h); a mesh's vertices must be finite. A file with no
/// points gives an empty cloud.
PointCloud read_point_cloud(const std::string& path);
/// .ply or .obj.
Mesh read_mesh(const std::string& path);
/// .ply (options apply), .xyz/.txt (text), .pcd (binary) or .las (LAS 1.2, format 2 with colours
/// else 0, no normals; the decimal scale at or just above a float's resolution at the largest local
/// coordinate, so reading it back gives the same coordinates to within half a step; offset at the
/// box's world corner). Every writer writes world coordinates (PointCloud::origin + position): PLY
/// as double properties and PCD as F 8 when the origin is not zero, text with the digits of the
/// double, LAS through its offset. Only PLY takes `options.visible`; the others refuse it
/// (bad_argument).
void write_point_cloud(const std::string& path, const PointCloud& cloud,
                       const PlyWriteOptions& options = {});

}  // namespace pointvis
