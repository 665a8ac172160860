// PCD reader (include/pointvis/scan_io.h), written from the PCL file format description
// (pointclouds.org, "The PCD (Point Cloud Data) file format") and PCL's binary_compressed layout.
//
// The header is text up to and including the DATA line (text_scan.h). Every field gets a type
// fixed once from its TYPE and SIZE; binary records are then decoded field by field in typed loops
// (binary_types.h), ascii lines token by token. binary_compressed data is LZF-compressed (liblzf)
// and stores the fields one after another ("structure of arrays") instead of record by record;
// once decompressed it is decoded like binary data with another field layout.
//
// Every point keeps its slot: organised clouds mark missing measurements with NaN coordinates,
// and a mask or count that drops them would no longer line up with the file.
#include <lzf.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_set>
#include <utility>
#include <vector>

#include "binary_types.h"
#include "core/prefault.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "text_scan.h"

namespace pointvis {
namespace {

using binary::Type;
using std::size_t;
using text::at_line;

ErrorLocation at_point(const std::string& source, std::int64_t line, std::uint64_t point, std::int64_t byte) {
  ErrorLocation where = at_line(source, line);
  where.element_name = "point";
  where.element = static_cast<std::int64_t>(point);
  where.byte_offset = byte;
  return where;
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// ---- header -----------------------------------------------------------------------------------

enum class Role : std::uint8_t { x, y, z, nx, ny, nz, rgb, r, g, b, extra, skip };

struct Field {
  std::string name;
  Type type = Type::float32;
  std::uint32_t count = 1;
  size_t offset = 0;       ///< bytes from the record start (binary)
  Role role = Role::skip;
  size_t extra_index = 0;  ///< Role::extra: index into PointCloud::extra
  size_t bytes() const { return binary::size_of(type) * count; }
};

enum class DataEncoding { ascii, binary, binary_compressed };

struct Header {
  std::vector<Field> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  Vec3d viewpoint_translation{};
  std::array<double, 4> viewpoint_rotation{1, 0, 0, 0};
  DataEncoding encoding = DataEncoding::ascii;
  size_t record_size = 0;      ///< binary record bytes
  size_t values_per_line = 0;  ///< ascii values per point
  size_t payload_offset = 0;
  std::int64_t payload_first_line = 0;
  std::int64_t points_line = 0;  ///< where the count was stated (for count errors)
  std::int64_t fields_line = 0;
  std::int64_t data_line = 0;
};

std::uint64_t parse_count(std::string_view token, const std::string& source, std::int64_t line, std::string_view what) {
  const text::Parsed<std::uint64_t> v = text::parse_integer<std::uint64_t>(token);
  if (!v.ok())
    throw_bad_input(at_line(source, line), std::string(what) + " " + text::quoted(token) +
                                               " is not a count; expected a non-negative integer");
  return v.value;
}

double parse_header_real(std::string_view token, const std::string& source, std::int64_t line) {
  const text::Parsed<double> v = text::parse_double(token);
  if (!v.ok() || !std::isfinite(v.value))
    throw_bad_input(at_line(source, line), "VIEWPOINT value " + text::quoted(token) + " is not a finite number");
  return v.value;
}

Type parse_type(std::string_view type, std::uint64_t size, const std::string& name, const std::string& source,
                std::int64_t line) {
  if (type == "F") {
    if (size == 4) return Type::float32;
    if (size == 8) return Type::float64;
  } else if (type == "I" || type == "U") {
    const bool is_signed = type == "I";
    switch (size) {
      case 1: return is_signed ? Type::int8 : Type::uint8;
      case 2: return is_signed ? Type::int16 : Type::uint16;
      case 4: return is_signed ? Type::int32 : Type::uint32;
      case 8: return is_signed ? Type::int64 : Type::uint64;
      default: break;
    }
  } else {
    throw_bad_input(at_line(source, line), "unknown field type " + text::quoted(type) + " for field " + text::quoted(name) +
                                               "; expected I (signed), U (unsigned) or F (floating point)");
  }
  throw_bad_input(at_line(source, line), "field " + text::quoted(name) + " has TYPE " + std::string(type) + " and SIZE " +
                                             std::to_string(size) +
                                             "; expected F of size 4 or 8, or I / U of size 1, 2, 4 or 8");
}

Header parse_header(std::string_view text, const std::string& source) {
  Header h;
  std::vector<std::string_view> names, sizes, types, counts;
  std::int64_t names_line = 0, sizes_line = 0, types_line = 0, counts_line = 0, width_line = 0, height_line = 0;
  std::optional<std::uint64_t> width, height, points;

  text::LineReader lines(text);
  text::Line line;
  std::vector<std::string_view> t;
  while (lines.next(line)) {
    const std::int64_t n = line.number;
    text::split_blanks(line.text, t);
    if (t.empty() || t[0].front() == '#') continue;
    const std::string_view key = t[0];
    const std::span<const std::string_view> args(t.data() + 1, t.size() - 1);
    auto once = [&](std::int64_t& seen_line) {
      if (seen_line != 0)
        throw_bad_input(at_line(source, n), "a second " + std::string(key) + " line (the first is line " +
                                                std::to_string(seen_line) + "); expected one");
      seen_line = n;
    };
    if (key == "VERSION") {
      // 0.7 and the older 0.5 / 0.6 share this layout; the number itself changes nothing here.
    } else if (key == "FIELDS" || key == "COLUMNS") {  // COLUMNS: the v0.5 name
      once(names_line);
      names.assign(args.begin(), args.end());
    } else if (key == "SIZE") {
      once(sizes_line);
      sizes.assign(args.begin(), args.end());
    } else if (key == "TYPE") {
      once(types_line);
      types.assign(args.begin(), args.end());
    } else if (key == "COUNT") {
      once(counts_line);
      counts.assign(args.begin(), args.end());
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::int64_t& seen = key == "WIDTH" ? width_line : key == "HEIGHT" ? height_line : h.points_line;
      once(seen);
      if (args.size() != 1)
        throw_bad_input(at_line(source, n), std::string(key) + " has " + std::to_string(args.size()) +
                                                " values; expected one count");
      const std::uint64_t v = parse_count(args[0], source, n, key);
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = v;
    } else if (key == "VIEWPOINT") {
      if (args.size() != 7)
        throw_bad_input(at_line(source, n), "VIEWPOINT has " + std::to_string(args.size()) +
                                                " values; expected 7 (tx ty tz qw qx qy qz)");
      h.viewpoint_translation = {parse_header_real(args[0], source, n), parse_header_real(args[1], source, n),
                                 parse_header_real(args[2], source, n)};
      for (size_t k = 0; k < 4; ++k) h.viewpoint_rotation[k] = parse_header_real(args[3 + k], source, n);
    } else if (key == "DATA") {
      if (args.size() != 1)
        throw_bad_input(at_line(source, n),
                        "malformed DATA line; expected 'DATA ascii', 'DATA binary' or 'DATA binary_compressed'");
      static constexpr std::pair<std::string_view, DataEncoding> kEncodings[] = {
          {"ascii", DataEncoding::ascii}, {"binary", DataEncoding::binary},
          {"binary_compressed", DataEncoding::binary_compressed}};
      h.encoding = text::keyword(args[0], kEncodings, at_line(source, n), "DATA encoding");
      h.payload_offset = lines.position();
      h.payload_first_line = n + 1;
      h.data_line = n;
      break;
    } else {
      throw_bad_input(text::at_token(source, line, key),
                      "unknown header keyword " + text::quoted(key) +
                          "; expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA");
    }
  }
  if (h.payload_first_line == 0)
    throw_bad_input(at_line(source, lines.number()), text.empty() ? "the file is empty; expected a PCD header"
                                                                  : "the header has no DATA line; expected one after POINTS");
  const std::int64_t data_line = h.data_line;
  if (names_line == 0) throw_bad_input(at_line(source, data_line), "the header has no FIELDS line; expected one");
  if (sizes_line == 0) throw_bad_input(at_line(source, data_line), "the header has no SIZE line; expected one");
  if (types_line == 0) throw_bad_input(at_line(source, data_line), "the header has no TYPE line; expected one");
  if (names.empty()) throw_bad_input(at_line(source, names_line), "FIELDS names no field; expected x y z at least");
  auto same_length = [&](const std::vector<std::string_view>& v, std::int64_t line_number, const char* what) {
    if (v.size() != names.size())
      throw_bad_input(at_line(source, line_number), std::string(what) + " has " + std::to_string(v.size()) +
                                                        " values for the " + std::to_string(names.size()) +
                                                        " FIELDS of line " + std::to_string(names_line) +
                                                        "; expected one per field");
  };
  same_length(sizes, sizes_line, "SIZE");
  same_length(types, types_line, "TYPE");
  if (counts_line != 0) same_length(counts, counts_line, "COUNT");

  h.fields.reserve(names.size());
  for (size_t f = 0; f < names.size(); ++f) {
    Field field;
    field.name = std::string(names[f]);
    const std::uint64_t size = parse_count(sizes[f], source, sizes_line, "SIZE");
    field.type = parse_type(types[f], size, field.name, source, types_line);
    if (counts_line != 0) {
      const std::uint64_t count = parse_count(counts[f], source, counts_line, "COUNT");
      // A bound far above any real descriptor keeps record sizes from overflowing.
      if (count == 0 || count > (1u << 20))
        throw_bad_input(at_line(source, counts_line), "field " + text::quoted(field.name) + " has COUNT " +
                                                          std::to_string(count) + "; expected 1 to 1048576");
      field.count = static_cast<std::uint32_t>(count);
    }
    field.offset = h.record_size;
    h.record_size += field.bytes();
    h.values_per_line += field.count;
    h.fields.push_back(std::move(field));
  }

  if (!width && !points)
    throw_bad_input(at_line(source, data_line), "the header has neither WIDTH nor POINTS; expected both");
  h.height = height.value_or(1);
  h.width = width.value_or(h.height == 0 ? 0 : *points / h.height);
  const std::int64_t size_line = width_line != 0 ? width_line : h.points_line;
  if (h.height != 0 && h.width > std::numeric_limits<std::uint64_t>::max() / h.height)
    throw_bad_input(at_line(source, size_line), "WIDTH * HEIGHT overflows; expected a point count that fits the file");
  const std::uint64_t grid = h.width * h.height;
  h.points = points.value_or(grid);
  if (h.points != grid)
    throw_bad_input(at_line(source, h.points_line != 0 ? h.points_line : size_line),
                    "POINTS " + std::to_string(h.points) + " differs from WIDTH * HEIGHT = " +
                        std::to_string(h.width) + " * " + std::to_string(h.height) + "; expected them equal");
  if (h.points_line == 0) h.points_line = size_line;
  h.fields_line = names_line;
  return h;
}

// Which field is what; errors for missing or malformed standard fields. Standard names match
// case-insensitively (PDAL writes "X Y Z"); extras keep the file's spelling.
void assign_roles(Header& h, PointCloud& cloud, const std::string& source) {
  constexpr std::pair<std::string_view, Role> kStandard[] = {
      {"x", Role::x},   {"y", Role::y},   {"z", Role::z},       {"normal_x", Role::nx}, {"normal_y", Role::ny},
      {"normal_z", Role::nz}, {"r", Role::r}, {"g", Role::g}, {"b", Role::b}, {"red", Role::r},
      {"green", Role::g}, {"blue", Role::b}};
  const std::int64_t line = h.fields_line;
  std::array<const Field*, 9> standard{};  // x y z nx ny nz r g b: the field holding each
  const Field* packed = nullptr;
  std::unordered_set<std::string> names;
  for (Field& f : h.fields) {
    if (f.name != "_" && !names.insert(f.name).second)
      throw_bad_input(at_line(source, line), "a second field " + text::quoted(f.name) + "; expected unique names");
    const std::string lower = lowercase(f.name);
    for (const auto& [name, role] : kStandard) {
      if (lower != name) continue;
      const Field*& slot = standard[static_cast<size_t>(role) > 6 ? static_cast<size_t>(role) - 1 : static_cast<size_t>(role)];
      if (slot != nullptr)
        throw_bad_input(at_line(source, line), "fields " + text::quoted(slot->name) + " and " + text::quoted(f.name) +
                                                   " name the same thing; expected one of them");
      if (f.count != 1)
        throw_bad_input(at_line(source, line), "field " + text::quoted(f.name) + " has COUNT " + std::to_string(f.count) +
                                                   "; expected 1");
      slot = &f;
      f.role = role;
    }
    if (f.role != Role::skip) continue;
    if ((lower == "rgb" || lower == "rgba") && packed == nullptr) {
      if (f.count != 1 || binary::size_of(f.type) != 4)
        throw_bad_input(at_line(source, line), "field " + text::quoted(f.name) + " has " +
                                                   std::to_string(binary::size_of(f.type)) + "-byte values, COUNT " +
                                                   std::to_string(f.count) + "; expected one 4-byte packed colour");
      f.role = Role::rgb;
      packed = &f;
    } else if (f.name != "_" && f.count == 1) {
      f.role = Role::extra;
    }
  }
  for (size_t s = 0; s < 3; ++s)
    if (standard[s] == nullptr)
      throw_bad_input(at_line(source, line), "FIELDS has no " + text::quoted(kStandard[s].first) + "; expected x, y and z");
  const int normals = (standard[3] != nullptr) + (standard[4] != nullptr) + (standard[5] != nullptr);
  if (normals != 0 && normals != 3)
    throw_bad_input(at_line(source, line),
                    "FIELDS has only some of normal_x, normal_y, normal_z; expected all three or none");
  // Separate colour channels: all three (and no packed rgb), or they are ordinary extras.
  const bool channels = standard[6] != nullptr && standard[7] != nullptr && standard[8] != nullptr && packed == nullptr;
  for (Field& f : h.fields) {
    if (!channels && (f.role == Role::r || f.role == Role::g || f.role == Role::b)) f.role = Role::extra;
    if (f.role != Role::extra) continue;
    f.extra_index = cloud.extra.size();
    cloud.extra.push_back({f.name, binary::scalar_type_of(f.type), {}});
  }
}

bool has_role(const Header& h, Role role) {
  return std::any_of(h.fields.begin(), h.fields.end(), [role](const Field& f) { return f.role == role; });
}

// ---- decoding ---------------------------------------------------------------------------------

/// Everything decoded for every record.
struct Columns {
  std::vector<Vec3d> positions;  // double: an F 8 coordinate is checked against float range later
  std::vector<Vec3f> normals;
  std::vector<Rgb8> colors;      // packed rgb
  std::vector<double> channels;  // separate r g b fields, three per point
};

Rgb8 unpack_rgb(std::uint32_t packed) {
  return {static_cast<std::uint8_t>((packed >> 16) & 0xFF), static_cast<std::uint8_t>((packed >> 8) & 0xFF),
          static_cast<std::uint8_t>(packed & 0xFF)};
}

void store_value(const Field& f, size_t i, double value, Columns& c, PointCloud& cloud) {
  switch (f.role) {
    case Role::x: c.positions[i].x = value; break;
    case Role::y: c.positions[i].y = value; break;
    case Role::z: c.positions[i].z = value; break;
    case Role::nx: c.normals[i].x = static_cast<float>(value); break;
    case Role::ny: c.normals[i].y = static_cast<float>(value); break;
    case Role::nz: c.normals[i].z = static_cast<float>(value); break;
    case Role::r: c.channels[3 * i] = value; break;
    case Role::g: c.channels[3 * i + 1] = value; break;
    case Role::b: c.channels[3 * i + 2] = value; break;
    case Role::extra: cloud.extra[f.extra_index].values[i] = value; break;
    case Role::rgb:
    case Role::skip: break;
  }
}

/// Decodes n records whose field f starts at base + field_start(f) and advances by stride(f) per
/// point: records one after another (binary), or fields one after another (binary_compressed).
template <class Start, class Stride>
void decode_fields(const std::byte* base, size_t n, const Header& h, Start&& field_start, Stride&& stride, Columns& c,
                   PointCloud& cloud) {
  for (const Field& f : h.fields) {
    if (f.role == Role::skip) continue;
    const std::byte* p = base + field_start(f);
    const size_t step = stride(f);
    if (f.role == Role::rgb) {
      for (size_t i = 0; i < n; ++i) c.colors[i] = unpack_rgb(binary::load_le<std::uint32_t>(p + i * step));
      continue;
    }
    binary::with_type(f.type, [&]<class T>() {
      for (size_t i = 0; i < n; ++i) store_value(f, i, static_cast<double>(binary::load_le<T>(p + i * step)), c, cloud);
    });
  }
}

void decode_binary(std::span<const std::byte> bytes, const Header& h, Columns& c, PointCloud& cloud,
                   const std::string& source) {
  const size_t n = static_cast<size_t>(h.points);
  const size_t available = bytes.size() - h.payload_offset;  // checked: at least n records
  if (available != n * h.record_size)
    throw_bad_input(at_point(source, -1, h.points, static_cast<std::int64_t>(h.payload_offset + n * h.record_size)),
                    std::to_string(available - n * h.record_size) + " bytes after the last of the " +
                        std::to_string(h.points) + " points; expected the file to end there");
  decode_fields(bytes.data() + h.payload_offset, n, h, [](const Field& f) { return f.offset; },
                [&](const Field&) { return h.record_size; }, c, cloud);
}

// LZF never expands data by more than this ratio (a back reference of at most 264 bytes costs 3),
// so an uncompressed size beyond it is a lie, found before anything of that size is allocated.
constexpr std::uint64_t kMaxLzfRatio = 100;

void decode_compressed(std::span<const std::byte> bytes, const Header& h, Columns& c, PointCloud& cloud,
                       const std::string& source) {
  const size_t start = h.payload_offset;
  const auto at = [&](size_t byte) { return at_point(source, -1, 0, static_cast<std::int64_t>(byte)); };
  if (bytes.size() - start < 8)
    throw_bad_input(at(start), "truncated: binary_compressed data needs an 8-byte size header; " +
                                   std::to_string(bytes.size() - start) + " bytes follow the header");
  const std::uint32_t compressed = binary::load_le<std::uint32_t>(bytes.data() + start);
  const std::uint32_t uncompressed = binary::load_le<std::uint32_t>(bytes.data() + start + 4);
  const size_t n = static_cast<size_t>(h.points);
  if (h.record_size != 0 && h.points > std::numeric_limits<std::uint32_t>::max() / h.record_size)
    throw_bad_input(at(start), "POINTS " + std::to_string(h.points) + " records of " + std::to_string(h.record_size) +
                                   " bytes do not fit binary_compressed's 32-bit size; expected fewer points");
  if (uncompressed != n * h.record_size)
    throw_bad_input(at(start + 4), "binary_compressed data of " + std::to_string(uncompressed) +
                                       " bytes for POINTS " + std::to_string(h.points) + " of " +
                                       std::to_string(h.record_size) + " bytes; expected " +
                                       std::to_string(n * h.record_size));
  if (compressed > bytes.size() - start - 8)
    throw_bad_input(at(start), "truncated: binary_compressed data claims " + std::to_string(compressed) +
                                   " compressed bytes but " + std::to_string(bytes.size() - start - 8) + " follow");
  if (uncompressed > kMaxLzfRatio * compressed + 64)
    throw_bad_input(at(start + 4), "binary_compressed data claims " + std::to_string(uncompressed) + " bytes from " +
                                       std::to_string(compressed) + " compressed ones; LZF cannot compress that much");
  std::vector<std::byte> plain(uncompressed);
  if (uncompressed > 0) {
    const unsigned got = lzf_decompress(bytes.data() + start + 8, compressed, plain.data(), uncompressed);
    if (got != uncompressed)
      throw_bad_input(at(start + 8), "binary_compressed data does not decompress (LZF) to the " +
                                         std::to_string(uncompressed) + " bytes it claims; the file is corrupt");
  }
  // Field f's values for every point, one after another, after those of the fields before it.
  decode_fields(plain.data(), n, h, [&](const Field& f) { return n * f.offset; }, [](const Field& f) { return f.bytes(); },
                c, cloud);
}


// "F 4", "U 2" ...: how the header spells a type.
std::string pcd_type_name(Type t) {
  return std::string(binary::is_float(t) ? "F " : binary::is_signed_integer(t) ? "I " : "U ") +
         std::to_string(binary::size_of(t));
}

// `slots`: the records allocated, at most h.points (fewer when the data cannot hold them all).
void decode_ascii(std::string_view text, const Header& h, size_t slots, Columns& c, PointCloud& cloud,
                  const std::string& source) {
  const std::uint64_t n = h.points;
  // Which field each value of a line belongs to.
  std::vector<const Field*> owner;
  owner.reserve(h.values_per_line);
  for (const Field& f : h.fields)
    for (std::uint32_t k = 0; k < f.count; ++k) owner.push_back(&f);
  const bool channels = has_role(h, Role::r);

  text::LineReader lines(text, h.payload_offset, h.payload_first_line - 1);
  text::Line line;
  size_t point = 0;
  while (lines.next(line)) {
    const std::int64_t line_number = line.number;
    text::Tokens tokens(line.text);
    std::string_view token;
    if (!tokens.next(token)) continue;
    if (point == n)
      throw_bad_input(at_line(source, line_number), "more point lines than the " + std::to_string(n) +
                                                        " POINTS of line " + std::to_string(h.points_line) +
                                                        "; expected the data to end");
    if (point == slots) {
      // `slots` bounds the complete lines the data can hold, so this line is short and fails
      // below; one more slot lets it be parsed up to its error.
      ++slots;
      c.positions.resize(slots);
      if (has_role(h, Role::nx)) c.normals.resize(slots);
      if (has_role(h, Role::rgb)) c.colors.resize(slots);
      if (channels) c.channels.resize(3 * slots);
      for (ScalarAttribute& a : cloud.extra) a.values.resize(slots);
    }
    size_t value = 0;
    do {
      const auto where = [&] { return at_point(source, line_number, point, -1); };
      if (value == owner.size())
        throw_bad_input(where(), "more than the " + std::to_string(owner.size()) +
                                   " values the FIELDS give; expected one line per point");
      const Field& f = *owner[value];
      ++value;
      if (f.role == Role::skip) continue;
      if (f.role == Role::rgb) {
        // PCL writes an F rgb as its packed integer (recent versions) or as the float whose bits it
        // is (older ones): an integer token is the former.
        std::optional<std::uint32_t> packed;
        if (const auto as_integer = text::parse_integer<std::uint32_t>(token); as_integer.ok()) packed = as_integer.value;
        else if (f.type == Type::float32) {
          if (const auto as_float = text::parse_float(token); as_float.ok()) packed = std::bit_cast<std::uint32_t>(as_float.value);
        } else if (f.type == Type::int32) {
          if (const auto as_signed = text::parse_integer<std::int32_t>(token); as_signed.ok())
            packed = static_cast<std::uint32_t>(as_signed.value);
        }
        if (!packed)
          throw_bad_input(where(), "field " + text::quoted(f.name) + " value " + text::quoted(token) +
                                       " is not a packed colour; expected an integer");
        c.colors[point] = unpack_rgb(*packed);
        continue;
      }
      const std::optional<double> v = text::parse_value(token, f.type);
      if (!v)
        throw_bad_input(where(), "field " + text::quoted(f.name) + " value " + text::quoted(token) + " is not a valid " +
                                   pcd_type_name(f.type) + (binary::is_float(f.type) ? " number" : " integer"));
      store_value(f, point, *v, c, cloud);
    } while (tokens.next(token));
    if (value != owner.size())
      throw_bad_input(at_point(source, line_number, point, -1),
                      std::to_string(value) + " values; expected " + std::to_string(owner.size()) + " (the FIELDS " +
                          "with their COUNTs)");
    ++point;
  }
  if (point != n)
    throw_bad_input(at_point(source, lines.number(), point, -1), "the data ends after " + std::to_string(point) +
                                                                     " of the " + std::to_string(n) + " POINTS of line " +
                                                                     std::to_string(h.points_line));
}

}  // namespace

PcdData read_pcd_bytes(std::span<const std::byte> bytes, const std::string& source) {
  const std::string_view text = text::as_text(bytes);
  Header h = parse_header(text, source);
  PcdData data;
  data.width = h.width;
  data.height = h.height;
  data.viewpoint_translation = h.viewpoint_translation;
  data.viewpoint_rotation = h.viewpoint_rotation;
  data.binary = h.encoding != DataEncoding::ascii;
  data.compressed = h.encoding == DataEncoding::binary_compressed;

  PointCloud& cloud = data.points;
  assign_roles(h, cloud, source);
  const bool has_normals = has_role(h, Role::nx);
  const bool has_rgb = has_role(h, Role::rgb);
  const bool has_channels = has_role(h, Role::r);

  // The count must fit the data before anything of its size is allocated.
  if (h.encoding == DataEncoding::binary) {
    const size_t available = bytes.size() - h.payload_offset;
    if (h.points > available / h.record_size) {
      const std::uint64_t complete = available / h.record_size;
      throw_bad_input(at_point(source, -1, complete,
                               static_cast<std::int64_t>(h.payload_offset + complete * h.record_size)),
                      "truncated: POINTS claims " + std::to_string(h.points) + " records of " +
                          std::to_string(h.record_size) + " bytes, but only " + std::to_string(available) +
                          " bytes follow the header (" + std::to_string(complete) + " complete records)");
    }
  } else if (h.encoding == DataEncoding::binary_compressed) {
    const size_t available = bytes.size() - h.payload_offset;
    if (h.points > kMaxLzfRatio * available / h.record_size + 1)
      throw_bad_input(at_point(source, -1, 0, static_cast<std::int64_t>(h.payload_offset)),
                      "POINTS " + std::to_string(h.points) + " records of " + std::to_string(h.record_size) +
                          " bytes cannot be compressed into the " + std::to_string(available) +
                          " bytes after the header; expected a count the data can hold");
  }
  // ascii: a value takes at least two bytes ("0 " or "0\n"; the last line may lack its newline),
  // so no more points than that fit; a larger count fails at the end of the data, naming the line.
  const size_t n = h.encoding != DataEncoding::ascii
                       ? static_cast<size_t>(h.points)
                       : static_cast<size_t>(std::min<std::uint64_t>(
                             h.points, (bytes.size() - h.payload_offset + 1) / (2 * h.values_per_line)));
  Columns c;
  detail::resize_huge_prefaulted(c.positions, n);
  if (has_normals) detail::resize_huge_prefaulted(c.normals, n);
  if (has_rgb) detail::resize_huge_prefaulted(c.colors, n);
  if (has_channels) c.channels.resize(3 * n);
  for (ScalarAttribute& a : cloud.extra) a.values.resize(n);

  switch (h.encoding) {
    case DataEncoding::binary: decode_binary(bytes, h, c, cloud, source); break;
    case DataEncoding::binary_compressed: decode_compressed(bytes, h, c, cloud, source); break;
    case DataEncoding::ascii: decode_ascii(text, h, n, c, cloud, source); break;
  }

  // Every point keeps its slot (scan_io.h): non-finite positions stay as they are. Coordinates
  // stored wider than a float (F 8, 4- and 8-byte integers) are kept relative to an origin when
  // they are large (PointCloud::origin), as write_pcd writes such clouds.
  const bool wide = std::any_of(h.fields.begin(), h.fields.end(), [](const Field& f) {
    return (f.role == Role::x || f.role == Role::y || f.role == Role::z) && binary::size_of(f.type) >= 4 &&
           f.type != Type::float32;
  });
  cloud.origin = wide ? choose_origin(c.positions) : Vec3d{};
  cloud.positions = positions_relative_to(c.positions, cloud.origin, source);
  for (const Vec3f& p : cloud.positions) data.invalid_positions += !is_usable_position(p);
  // A normal that is not finite or zero becomes (0, 0, 0), "no normal for this point".
  if (has_normals) {
    for (Vec3f& nrm : c.normals)
      if (!is_usable_normal(nrm)) {
        ++data.invalid_normals;
        nrm = {};
      }
    cloud.normals = std::move(c.normals);
  }
  if (has_rgb) cloud.colors = std::move(c.colors);
  if (has_channels) {
    const bool floats = std::any_of(h.fields.begin(), h.fields.end(),
                                    [](const Field& f) { return f.role == Role::r && binary::is_float(f.type); });
    cloud.colors = colors_from_numbers(c.channels, floats ? ColorRange::automatic : ColorRange::byte, source);
  }
  return data;
}

PcdData read_pcd(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_pcd_bytes(bytes, path);
}

}  // namespace pointvis
