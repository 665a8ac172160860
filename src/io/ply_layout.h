// Internal: where a PLY file's vertex records are and what their properties are, as read_ply
// (ply_read.cpp) sees them, for the chunked reader (point_stream.cpp), which decodes the records
// itself without holding the file. The header is parsed by ply_read.cpp's own parser and its
// property roles (x y z, nx ny nz), so both readers agree on what a file holds.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/name_table.h"
#include "pointvis/io.h"
#include "pointvis/point_cloud.h"

namespace pointvis {

/// The original PLY name of a type ("uchar", "float", ...): every reader knows them, so the
/// writers put them in their headers.
inline const char* ply_type_name(ScalarType t) {
  static constexpr const char* kNames[] = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double"};
  return kNames[static_cast<std::size_t>(t)];
}

/// The encodings of a PLY 'format' line, as the header spells them (read_ply reads them, every
/// PLY writer writes them).
inline constexpr std::pair<std::string_view, PlyFormat> kPlyFormats[] = {
    {"ascii", PlyFormat::ascii},
    {"binary_little_endian", PlyFormat::binary_little_endian},
    {"binary_big_endian", PlyFormat::binary_big_endian}};

/// The first two lines of a PLY header: "ply\nformat <encoding> 1.0\n".
inline std::string ply_header_start(PlyFormat format) {
  return "ply\nformat " + std::string(name_of(format, kPlyFormats)) + " 1.0\n";
}

struct PlyVertexLayout {
  PlyFormat format = PlyFormat::binary_little_endian;
  std::uint64_t vertex_count = 0;
  std::size_t payload_offset = 0;        ///< first byte after the end_header line
  std::int64_t payload_first_line = 0;   ///< 1-based line of that byte (ascii)
  std::uint64_t records_before = 0;      ///< records of the elements declared before 'vertex'
  bool fixed_before = true;              ///< those elements have no list property
  std::uint64_t bytes_before = 0;        ///< their bytes (binary, when fixed_before)
  bool has_lists = false;                ///< the vertex element has a list property
  std::size_t record_size = 0;           ///< bytes per binary vertex record (when !has_lists)
  std::size_t property_count = 0;        ///< values per vertex record (ascii: per line, when !has_lists)
  struct Field {
    ScalarType type = ScalarType::float32;
    std::size_t offset = 0;  ///< byte offset in a binary record
    std::size_t column = 0;  ///< property index (the value's place on an ascii line)
  };
  std::array<Field, 3> position{};
  bool has_normals = false;
  std::array<Field, 3> normal{};
  std::vector<ScalarType> property_types;  ///< every vertex property's type, in order
  std::vector<std::string> property_names;
};

/// Parses the header at the start of `header_bytes` (it must hold the whole header, up to and
/// including the end_header line; what follows is not looked at) with read_ply's rules and
/// errors. Throws Error(bad_input) naming `source` and the header line.
PlyVertexLayout ply_vertex_layout(std::span<const std::byte> header_bytes, const std::string& source);

}  // namespace pointvis
