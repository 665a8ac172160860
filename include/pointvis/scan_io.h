// Scanner formats: LAS (LiDAR), PCD (PCL), Leica PTS, and delimited text (XYZ/TXT/CSV) read with a
// column spec. Same conventions as io.h: every reader is safe on untrusted input, checks every
// read, and throws Error(bad_input) naming the file, the line (text) or the point index and byte
// offset (binary), and what was expected. A truncated file is an error, never zeros; a count the
// file claims is checked against the bytes it has before anything is allocated. Writers write
// atomically (temporary file, then rename) and throw Error(write_failed), or Error(bad_argument)
// for a cloud or option the format cannot hold.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pointvis/point_cloud.h"
#include "pointvis/vec.h"

namespace pointvis {

// ---- LAS ------------------------------------------------------------------------------------------
// ASPRS LAS 1.0-1.4, uncompressed, point data record formats 0-10. A record may be longer than its
// format's standard length (20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67 bytes for formats 0..10):
// the "extra bytes" after the standard fields are skipped. VLRs and EVLRs are skipped, and so are
// GPS time, returns, scan angle, user data, point source id, NIR and waveform fields.
//
// Compressed LAS (LAZ) is refused with Error(bad_input) saying "compressed LAS (LAZ) is not
// supported; decompress it with laszip first": a .laz extension, bit 7 or 6 of the point format
// byte (set by LASzip), or a "laszip encoded" VLR marks one.
//
// Point count: the legacy 32-bit count, or in LAS 1.4 the 64-bit count (used whenever it is
// non-zero; the legacy one is 0 for formats 6-10 and for more than 2^32 - 1 points). Both
// non-zero and different is an error.

/// The header fields a caller may want, as the file states them.
struct LasHeaderInfo {
  std::uint8_t version_major = 1;
  std::uint8_t version_minor = 2;
  std::uint8_t point_format = 0;            ///< 0..10
  std::uint16_t point_record_length = 20;   ///< bytes per point record
  std::uint16_t extra_bytes_per_point = 0;  ///< point_record_length minus the format's standard length
  std::uint64_t point_count = 0;
  std::uint32_t offset_to_point_data = 0;
  std::uint32_t vlr_count = 0;
  Vec3d scale{1, 1, 1};  ///< world coordinate = integer * scale + offset
  Vec3d offset{};
  Vec3d bounds_min{}, bounds_max{};  ///< the header's bounds, not checked against the points
  std::string system_identifier;
  std::string generating_software;
};

/// A LAS file as read.
///
/// Positions: the world coordinate of point i is `points.origin + to_double(points.positions[i])`
/// (PointCloud::origin). LiDAR coordinates (UTM eastings like 500000.123) do not fit a float to a
/// millimetre, so each world coordinate is computed in double (integer * scale + offset), the origin
/// subtracted in double, and only the small remainder is stored as float. Per axis, the origin is 0
/// when floats already keep the file's resolution there (every |coordinate| * 2^-24 <= scale / 2, so
/// small local scans read as the file's own numbers), and otherwise floor(the smallest coordinate on
/// that axis) so positions run from 0 to the extent. An empty cloud has origin (0, 0, 0).
///
/// Point count: a file holding more whole records after the point data offset than its header
/// declares (before any LAS 1.3 waveform data or LAS 1.4 extended VLRs) is an error: reading only
/// the declared ones would drop points silently.
///
/// Colours (formats 2, 3, 5, 7, 8, 10): LAS stores 16-bit channels, most writers scaled to 0..65535,
/// some 0..255. When any channel of any point exceeds 255 every channel is divided by 257 (rounded),
/// which maps 0..65535 onto 0..255 exactly at both ends; otherwise the values are used as they are.
///
/// Extras, in this order: "intensity" (uint16) and "classification" (uint8; the 5-bit class of
/// formats 0-5, the whole byte of formats 6-10). No normals.
struct LasData {
  PointCloud points;
  LasHeaderInfo header;
};

LasData read_las(const std::string& path);
/// Parses LAS bytes already in memory; `source` names them in errors (no extension check).
LasData read_las_bytes(std::span<const std::byte> bytes, const std::string& source);

struct LasWriteOptions {
  /// 0, 1, 2, 3 (LAS 1.2) or 6, 7, 8 (LAS 1.4); -1 picks 2 when the cloud has colours, else 0.
  /// Fields the cloud does not have (GPS time, NIR, ...) are written as 0; every point is
  /// return 1 of 1.
  int point_format = -1;
  /// 2, 3 or 4; -1 picks 4 for formats 6-8, else 2. Formats 6-8 need 4.
  int version_minor = -1;
  /// Resolution of the stored integers, per axis, > 0.
  Vec3d scale{0.001, 0.001, 0.001};
  /// The header offset; unset: the cloud's origin. Every (world - offset) / scale must fit an int32.
  std::optional<Vec3d> offset;
};

/// Writes x y z as world coordinates (the cloud's origin + position, PointCloud::origin), RGB
/// (8-bit channels times 257) when the format has it, and every extra named as read_las names the
/// fields (LasData) that the format has, each within its field's range (classification 0..31 for
/// formats 0-3, 0..255 for 6-8; scan_angle rounded to the format's step); fields the cloud lacks
/// are 0, and every point is return 1 of 1 unless return_number / number_of_returns are given.
/// Other extras and normals are not written. Throws Error(bad_argument) for an unsupported format,
/// a format with RGB but a cloud without colours, a NaN or infinite coordinate (LAS has no way to
/// store one), a coordinate that does not fit the integers, or an extra out of its field's range.
void write_las(const std::string& path, const PointCloud& cloud, const LasWriteOptions& options = {});
/// The bytes write_las would write.
std::vector<std::byte> encode_las(const PointCloud& cloud, const LasWriteOptions& options = {});

// ---- PCD ------------------------------------------------------------------------------------------
// Point Cloud Library PCD, v0.7 (v0.5, v0.6 and header lines in any order tolerated): FIELDS, SIZE,
// TYPE, COUNT (default 1 each), WIDTH, HEIGHT (default 1), VIEWPOINT (default identity), POINTS
// (default and must equal WIDTH * HEIGHT), DATA ascii | binary | binary_compressed (PCL's LZF
// compression of the fields stored one after another). Types: I and U of 1, 2, 4 or 8 bytes, F of 4
// or 8 bytes.
//
// Fields (standard names match in any case: PDAL writes "X Y Z"): x y z required (COUNT 1);
// normal_x normal_y normal_z optional (all three or none); colour as rgb / rgba, 4 bytes packed
// 0x00RRGGBB (alpha ignored) stored as F (PCL's habit: the float's bits are the integer) or as U/I,
// or as three fields r g b / red green blue (integers 0..255, or floats in [0, 1] or [0, 255]: see
// colors_from_numbers). Every other field with COUNT 1 becomes an extra of its name and type
// (8-byte integers become float64); fields with COUNT > 1 (histograms, descriptors) and PCL's
// padding field "_" are skipped.
//
// Every point keeps its slot, in file order, so that per-point results line up with the file.
// Organized clouds (HEIGHT > 1, one point per sensor pixel) mark missing measurements with NaN:
// such points are kept as they are (see PointCloud) and counted in `invalid_positions`; a normal
// that is not finite or zero becomes (0, 0, 0), "no normal", counted in `invalid_normals`.

struct PcdData {
  PointCloud points;  ///< every point, in file order
  std::uint64_t width = 0, height = 0;  ///< as the header states them (height > 1: organized)
  std::uint64_t invalid_positions = 0;  ///< points kept with a non-finite coordinate
  std::uint64_t invalid_normals = 0;    ///< normals kept as (0, 0, 0): they were NaN, infinite or zero
  /// VIEWPOINT: sensor position and orientation (quaternion w, x, y, z), as the file gives them; the
  /// points are NOT transformed by it (PCL's convention).
  Vec3d viewpoint_translation{};
  std::array<double, 4> viewpoint_rotation{1, 0, 0, 0};
  bool binary = false;      ///< DATA binary or binary_compressed (else ascii)
  bool compressed = false;  ///< DATA binary_compressed
};

PcdData read_pcd(const std::string& path);
PcdData read_pcd_bytes(std::span<const std::byte> bytes, const std::string& source);

enum class PcdEncoding { ascii, binary };
/// Writes x y z (F 4), normal_x normal_y normal_z (F 4) when present, rgb (F 4, packed 0x00RRGGBB
/// as PCL does) when present, then every extra with its own type (names must be unique, non-empty
/// and without spaces). Throws Error(bad_argument) for inconsistent arrays or bad extra names.
void write_pcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding = PcdEncoding::binary);

// ---- Leica PTS ------------------------------------------------------------------------------------
// One or more blocks (Cyclone exports several scans as consecutive blocks), each a line holding the
// point count, then that many lines `x y z`, `x y z intensity`, `x y z r g b` or
// `x y z intensity r g b` (colours integers 0..255). Every line has the column count of the first
// point line. A block with fewer or more point lines than its count is an error naming the line.
// Intensity becomes the extra "intensity" (float32). Lines, separators and values as for delimited
// text below.

PointCloud read_pts(const std::string& path);
PointCloud read_pts_bytes(std::span<const std::byte> bytes, const std::string& source);

// ---- delimited text with a column spec -------------------------------------------------------------
// One point per line, split by the shared text scanner: lines end at "\n", "\r\n" or "\r";
// separators are runs of blanks, or one comma, or one semicolon (with blanks around it allowed),
// one kind per line (a line mixing them, as decimal commas "1,5;2,5" or "1,5 2,5" do, is an error
// saying so). Blank lines and lines starting with '#' or '//' are skipped. Numbers are read with
// std::from_chars (no locale: '.' is the decimal point). Every data line must have exactly as many
// columns as the spec or the first line. Errors name the file, the line and the column.
//
// Values: coordinates keep "nan" / "inf" (an unusable point keeps its slot, PointCloud); large
// coordinates (beyond kLocalCoordinateLimit) are kept relative to an origin (choose_origin), as
// write_xyz writes them. A zero or non-finite normal becomes (0, 0, 0), "no normal". Colours are
// numbers 0..255, or all in [0, 1] when written as real numbers ("0.5", "1.0": Open3D's
// convention, scaled by 255); a colour outside 0..255 is an error.

/// What each column of a text file is, in file order. Names: x y z nx ny nz r g b i (intensity), or
/// _ to skip the column. x, y, z are required; nx ny nz all or none; r g b all or none.
///
/// `names` empty means automatic: when line 1 is a header (see below) its names decide (x y z,
/// nx/normal_x..., r/red..., i/intensity, case-insensitive; any other name becomes an extra of that
/// name, float32, and an incomplete normal or colour triple becomes extras too); without a header
/// the column count decides as for io.h's read_xyz: 3 = x y z, 6 = x y z nx ny nz,
/// 9 = x y z nx ny nz r g b, and 4 = x y z i, 7 = x y z i r g b.
///
/// Header line: when `skip_header` is set the first non-blank, non-comment line is skipped;
/// otherwise line 1 (and only line 1) is taken as a header when any of its tokens is not a number.
/// A header naming a column twice (`x,x,y,z`, or `i` and `intensity`) is an error. A non-numeric
/// token on any later line is an error naming the line and the column.
struct TextColumns {
  std::vector<std::string> names;
  bool skip_header = false;
};

/// Parses "x,y,z,r,g,b,i" or "x y z nx ny nz _" (commas and/or blanks). Throws Error(bad_argument)
/// naming the problem for an unknown or repeated name, or a missing x / y / z or partial triple.
TextColumns parse_text_columns(std::string_view spec);

/// Intensity: the extra "intensity" (float32); other named columns: extras of their name
/// (float32). Values must fit a float.
PointCloud read_text_columns(const std::string& path, const TextColumns& columns = {});
PointCloud read_text_columns_bytes(std::span<const std::byte> bytes, const std::string& source,
                                   const TextColumns& columns = {});

}  // namespace pointvis
