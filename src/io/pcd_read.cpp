// PCD reader (include/pointvis/scan_io.h), written from the PCL file format description
// (pointclouds.org, "The PCD (Point Cloud Data) file format").
//
// The header is text up to and including the DATA line. Every field gets a decoder chosen once
// from its TYPE and SIZE; binary records are then decoded field by field in typed loops, ascii
// lines token by token. All N records are decoded first, with a keep flag per point; invalid
// points (NaN in organized clouds) are removed at the end in one compaction.
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"

namespace pointvis {
namespace {

using std::size_t;

constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

ErrorLocation at_line(const std::string& source, std::int64_t line) {
  ErrorLocation where;
  where.file = source;
  where.line = line;
  return where;
}

ErrorLocation at_point(const std::string& source, std::int64_t line, std::uint64_t point, std::int64_t byte) {
  ErrorLocation where;
  where.file = source;
  where.line = line;
  where.element_name = "point";
  where.element = static_cast<std::int64_t>(point);
  where.byte_offset = byte;
  return where;
}

std::string quoted(std::string_view token) {
  constexpr size_t kShown = 40;
  std::string s(token.substr(0, kShown));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  if (token.size() > kShown) s += "...";
  return "'" + s + "'";
}

std::vector<std::string_view> split_blanks(std::string_view line) {
  std::vector<std::string_view> parts;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i == line.size()) break;
    const size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    parts.push_back(line.substr(start, i - start));
  }
  return parts;
}

// ---- header -----------------------------------------------------------------------------------

enum class Kind : std::uint8_t { i8, u8, i16, u16, i32, u32, i64, u64, f32, f64 };

constexpr size_t size_of(Kind k) {
  switch (k) {
    case Kind::i8:
    case Kind::u8: return 1;
    case Kind::i16:
    case Kind::u16: return 2;
    case Kind::i32:
    case Kind::u32:
    case Kind::f32: return 4;
    case Kind::i64:
    case Kind::u64:
    case Kind::f64: return 8;
  }
  return 0;
}

constexpr bool is_float(Kind k) { return k == Kind::f32 || k == Kind::f64; }

// The ScalarType an extra of this kind keeps (64-bit integers have none: they become float64).
ScalarType scalar_type(Kind k) {
  switch (k) {
    case Kind::i8: return ScalarType::int8;
    case Kind::u8: return ScalarType::uint8;
    case Kind::i16: return ScalarType::int16;
    case Kind::u16: return ScalarType::uint16;
    case Kind::i32: return ScalarType::int32;
    case Kind::u32: return ScalarType::uint32;
    case Kind::f32: return ScalarType::float32;
    case Kind::i64:
    case Kind::u64:
    case Kind::f64: break;
  }
  return ScalarType::float64;
}

template <class F>
decltype(auto) with_kind(Kind k, F&& f) {
  switch (k) {
    case Kind::i8: return f.template operator()<std::int8_t>();
    case Kind::u8: return f.template operator()<std::uint8_t>();
    case Kind::i16: return f.template operator()<std::int16_t>();
    case Kind::u16: return f.template operator()<std::uint16_t>();
    case Kind::i32: return f.template operator()<std::int32_t>();
    case Kind::u32: return f.template operator()<std::uint32_t>();
    case Kind::i64: return f.template operator()<std::int64_t>();
    case Kind::u64: return f.template operator()<std::uint64_t>();
    case Kind::f32: return f.template operator()<float>();
    case Kind::f64: break;
  }
  return f.template operator()<double>();
}

template <class T>
T load_le(const std::byte* p) {
  std::array<std::byte, sizeof(T)> raw;
  std::memcpy(raw.data(), p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  return std::bit_cast<T>(raw);
}

enum class Role : std::uint8_t { x, y, z, nx, ny, nz, rgb, extra, skip };

struct Field {
  std::string name;
  Kind kind = Kind::f32;
  std::uint32_t count = 1;
  size_t offset = 0;  ///< bytes from the record start (binary)
  size_t first_value = 0;  ///< index of its first value on an ascii line
  Role role = Role::skip;
  size_t extra_index = 0;  ///< Role::extra: index into PointCloud::extra
};

enum class DataEncoding { ascii, binary };

struct Header {
  std::vector<Field> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  Vec3d viewpoint_translation{};
  std::array<double, 4> viewpoint_rotation{1, 0, 0, 0};
  DataEncoding encoding = DataEncoding::ascii;
  size_t record_size = 0;       ///< binary record bytes
  size_t values_per_line = 0;   ///< ascii values per point
  size_t payload_offset = 0;
  std::int64_t payload_first_line = 0;
  std::int64_t points_line = 0;  ///< where the count was stated (for count errors)
  std::int64_t fields_line = 0;
};

std::uint64_t parse_count(std::string_view token, const std::string& source, std::int64_t line, std::string_view what) {
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size())
    throw_bad_input(at_line(source, line), std::string(what) + " " + quoted(token) +
                                               " is not a count; expected a non-negative integer");
  return value;
}

double parse_header_real(std::string_view token, const std::string& source, std::int64_t line) {
  double value = 0;
  if (token.size() > 1 && token[0] == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(value))
    throw_bad_input(at_line(source, line), "VIEWPOINT value " + quoted(token) + " is not a finite number");
  return value;
}

Kind parse_kind(std::string_view type, std::uint64_t size, const std::string& name, const std::string& source,
                std::int64_t line) {
  if (type == "F") {
    if (size == 4) return Kind::f32;
    if (size == 8) return Kind::f64;
  } else if (type == "I" || type == "U") {
    const bool is_signed = type == "I";
    switch (size) {
      case 1: return is_signed ? Kind::i8 : Kind::u8;
      case 2: return is_signed ? Kind::i16 : Kind::u16;
      case 4: return is_signed ? Kind::i32 : Kind::u32;
      case 8: return is_signed ? Kind::i64 : Kind::u64;
      default: break;
    }
  } else {
    throw_bad_input(at_line(source, line), "unknown field type " + quoted(type) + " for field '" + name +
                                               "'; expected I (signed), U (unsigned) or F (floating point)");
  }
  throw_bad_input(at_line(source, line), "field '" + name + "' has TYPE " + std::string(type) + " and SIZE " +
                                             std::to_string(size) +
                                             "; expected F of size 4 or 8, or I / U of size 1, 2, 4 or 8");
}

Header parse_header(std::string_view text, const std::string& source) {
  Header h;
  std::vector<std::string_view> names, sizes, types, counts;
  std::int64_t names_line = 0, sizes_line = 0, types_line = 0, counts_line = 0, width_line = 0, height_line = 0;
  std::optional<std::uint64_t> width, height, points;

  size_t pos = 0;
  std::int64_t line_number = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    const bool last = end == std::string_view::npos;
    if (last) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = last ? text.size() : end + 1;
    ++line_number;
    const std::vector<std::string_view> t = split_blanks(line);
    if (t.empty() || t[0].front() == '#') continue;
    const std::string_view key = t[0];
    const std::span<const std::string_view> args(t.data() + 1, t.size() - 1);
    auto once = [&](std::int64_t& seen_line) {
      if (seen_line != 0)
        throw_bad_input(at_line(source, line_number), "a second " + std::string(key) + " line (the first is line " +
                                                          std::to_string(seen_line) + "); expected one");
      seen_line = line_number;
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
        throw_bad_input(at_line(source, line_number), std::string(key) + " has " + std::to_string(args.size()) +
                                                          " values; expected one count");
      const std::uint64_t v = parse_count(args[0], source, line_number, key);
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = v;
    } else if (key == "VIEWPOINT") {
      if (args.size() != 7)
        throw_bad_input(at_line(source, line_number), "VIEWPOINT has " + std::to_string(args.size()) +
                                                          " values; expected 7 (tx ty tz qw qx qy qz)");
      h.viewpoint_translation = {parse_header_real(args[0], source, line_number),
                                 parse_header_real(args[1], source, line_number),
                                 parse_header_real(args[2], source, line_number)};
      for (size_t k = 0; k < 4; ++k) h.viewpoint_rotation[k] = parse_header_real(args[3 + k], source, line_number);
    } else if (key == "DATA") {
      if (args.size() != 1)
        throw_bad_input(at_line(source, line_number), "malformed DATA line; expected 'DATA ascii' or 'DATA binary'");
      if (args[0] == "ascii") {
        h.encoding = DataEncoding::ascii;
      } else if (args[0] == "binary") {
        h.encoding = DataEncoding::binary;
      } else if (args[0] == "binary_compressed") {
        throw_bad_input(at_line(source, line_number),
                        "DATA binary_compressed is not supported; expected ascii or binary (convert with "
                        "'pcl_convert_pcd_ascii_binary in.pcd out.pcd 1')");
      } else {
        throw_bad_input(at_line(source, line_number), "unknown DATA encoding " + quoted(args[0]) +
                                                          "; expected ascii or binary");
      }
      h.payload_offset = pos;
      h.payload_first_line = line_number + 1;
      break;
    } else {
      throw_bad_input(at_line(source, line_number),
                      "unknown header keyword " + quoted(key) +
                          "; expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA");
    }
  }
  if (h.payload_first_line == 0)
    throw_bad_input(at_line(source, line_number), text.empty() ? "the file is empty; expected a PCD header"
                                                               : "the header has no DATA line; expected one after POINTS");
  const std::int64_t data_line = h.payload_first_line - 1;
  if (names_line == 0) throw_bad_input(at_line(source, data_line), "the header has no FIELDS line; expected one");
  if (sizes_line == 0) throw_bad_input(at_line(source, data_line), "the header has no SIZE line; expected one");
  if (types_line == 0) throw_bad_input(at_line(source, data_line), "the header has no TYPE line; expected one");
  if (names.empty()) throw_bad_input(at_line(source, names_line), "FIELDS names no field; expected x y z at least");
  auto same_length = [&](const std::vector<std::string_view>& v, std::int64_t line, const char* what) {
    if (v.size() != names.size())
      throw_bad_input(at_line(source, line), std::string(what) + " has " + std::to_string(v.size()) +
                                                 " values for the " + std::to_string(names.size()) +
                                                 " FIELDS of line " + std::to_string(names_line) + "; expected one per field");
  };
  same_length(sizes, sizes_line, "SIZE");
  same_length(types, types_line, "TYPE");
  if (counts_line != 0) same_length(counts, counts_line, "COUNT");

  for (size_t f = 0; f < names.size(); ++f) {
    Field field;
    field.name = std::string(names[f]);
    const std::uint64_t size = parse_count(sizes[f], source, sizes_line, "SIZE");
    field.kind = parse_kind(types[f], size, field.name, source, types_line);
    if (counts_line != 0) {
      const std::uint64_t count = parse_count(counts[f], source, counts_line, "COUNT");
      // A bound far above any real descriptor keeps record sizes from overflowing.
      if (count == 0 || count > (1u << 20))
        throw_bad_input(at_line(source, counts_line), "field '" + field.name + "' has COUNT " + std::to_string(count) +
                                                          "; expected 1 to 1048576");
      field.count = static_cast<std::uint32_t>(count);
    }
    field.offset = h.record_size;
    field.first_value = h.values_per_line;
    h.record_size += size_of(field.kind) * field.count;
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

// Which field is what; errors for missing or malformed standard fields.
void assign_roles(Header& h, PointCloud& cloud, const std::string& source, std::int64_t fields_line) {
  constexpr std::pair<std::string_view, Role> kStandard[] = {{"x", Role::x},         {"y", Role::y},
                                                             {"z", Role::z},         {"normal_x", Role::nx},
                                                             {"normal_y", Role::ny}, {"normal_z", Role::nz}};
  int have[6] = {0, 0, 0, 0, 0, 0};
  bool have_rgb = false;
  for (Field& f : h.fields) {
    for (size_t s = 0; s < std::size(kStandard); ++s) {
      if (f.name != kStandard[s].first) continue;
      if (have[s]) throw_bad_input(at_line(source, fields_line), "a second field '" + f.name + "'; expected unique names");
      if (f.count != 1)
        throw_bad_input(at_line(source, fields_line), "field '" + f.name + "' has COUNT " + std::to_string(f.count) +
                                                          "; expected 1");
      have[s] = 1;
      f.role = kStandard[s].second;
    }
    if (f.role != Role::skip) continue;
    if ((f.name == "rgb" || f.name == "rgba") && !have_rgb) {
      if (f.count != 1 || size_of(f.kind) != 4)
        throw_bad_input(at_line(source, fields_line), "field '" + f.name + "' has " + std::to_string(size_of(f.kind)) +
                                                          "-byte values, COUNT " + std::to_string(f.count) +
                                                          "; expected one 4-byte packed colour");
      f.role = Role::rgb;
      have_rgb = true;
    } else if (f.name != "_" && f.count == 1) {
      for (const ScalarAttribute& a : cloud.extra)
        if (a.name == f.name)
          throw_bad_input(at_line(source, fields_line), "a second field '" + f.name + "'; expected unique names");
      f.role = Role::extra;
      f.extra_index = cloud.extra.size();
      cloud.extra.push_back({f.name, scalar_type(f.kind), {}});
    }
  }
  for (size_t s = 0; s < 3; ++s)
    if (!have[s])
      throw_bad_input(at_line(source, fields_line), "FIELDS has no '" + std::string(kStandard[s].first) +
                                                        "'; expected x, y and z");
  const int normals = have[3] + have[4] + have[5];
  if (normals != 0 && normals != 3)
    throw_bad_input(at_line(source, fields_line),
                    "FIELDS has only some of normal_x, normal_y, normal_z; expected all three or none");
}

// ---- decoding ---------------------------------------------------------------------------------

/// Everything decoded for every record, before invalid points are dropped.
struct Columns {
  std::vector<Vec3d> positions;  // double: an F 8 coordinate is checked against float range later
  std::vector<Vec3f> normals;
  std::vector<Rgb8> colors;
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
    case Role::extra: cloud.extra[f.extra_index].values[i] = value; break;
    case Role::rgb:
    case Role::skip: break;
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
  const std::byte* base = bytes.data() + h.payload_offset;
  for (const Field& f : h.fields) {
    if (f.role == Role::skip) continue;
    const std::byte* p = base + f.offset;
    if (f.role == Role::rgb) {
      for (size_t i = 0; i < n; ++i) c.colors[i] = unpack_rgb(load_le<std::uint32_t>(p + i * h.record_size));
      continue;
    }
    with_kind(f.kind, [&]<class T>() {
      for (size_t i = 0; i < n; ++i) store_value(f, i, static_cast<double>(load_le<T>(p + i * h.record_size)), c, cloud);
    });
  }
}

double parse_ascii_value(std::string_view token, Kind kind, bool& ok) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') ++first;
  double value = 0;
  std::errc ec{};
  const char* end = nullptr;
  with_kind(kind, [&]<class T>() {
    T v{};
    const auto result = std::from_chars(first, last, v);
    ec = result.ec;
    end = result.ptr;
    value = static_cast<double>(v);
  });
  ok = ec == std::errc() && end == last;
  return value;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::i8: return "I 1";
    case Kind::u8: return "U 1";
    case Kind::i16: return "I 2";
    case Kind::u16: return "U 2";
    case Kind::i32: return "I 4";
    case Kind::u32: return "U 4";
    case Kind::i64: return "I 8";
    case Kind::u64: return "U 8";
    case Kind::f32: return "F 4";
    case Kind::f64: return "F 8";
  }
  return "?";
}

bool has_role(const Header& h, Role role) {
  return std::any_of(h.fields.begin(), h.fields.end(), [role](const Field& f) { return f.role == role; });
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

  size_t pos = h.payload_offset;
  std::int64_t line_number = h.payload_first_line - 1;
  size_t point = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    size_t i = 0;
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i == line.size()) continue;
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
      for (ScalarAttribute& a : cloud.extra) a.values.resize(slots);
    }
    size_t value = 0;
    while (i < line.size()) {
      const size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      const std::string_view token = line.substr(start, i - start);
      while (i < line.size() && is_blank(line[i])) ++i;
      if (value == owner.size())
        throw_bad_input(at_point(source, line_number, point, -1), "more than the " + std::to_string(owner.size()) +
                                                                      " values the FIELDS give; expected one line per point");
      const Field& f = *owner[value];
      ++value;
      if (f.role == Role::skip) continue;
      bool ok = false;
      double v = 0;
      if (f.role == Role::rgb) {
        // PCL writes an F rgb as its packed integer (recent versions) or as the float whose bits it
        // is (older ones): an integer token is the former.
        std::uint32_t packed = 0;
        const auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), packed);
        ok = ec == std::errc() && p == token.data() + token.size();
        if (!ok && f.kind == Kind::f32) {
          const double as_float = parse_ascii_value(token, Kind::f32, ok);
          packed = std::bit_cast<std::uint32_t>(static_cast<float>(as_float));
        } else if (!ok && f.kind == Kind::i32) {
          const double as_signed = parse_ascii_value(token, Kind::i32, ok);
          packed = static_cast<std::uint32_t>(static_cast<std::int32_t>(as_signed));
        }
        if (!ok)
          throw_bad_input(at_point(source, line_number, point, -1),
                          "field '" + f.name + "' value " + quoted(token) + " is not a packed colour; expected an integer");
        c.colors[point] = unpack_rgb(packed);
        continue;
      }
      v = parse_ascii_value(token, f.kind, ok);
      if (!ok)
        throw_bad_input(at_point(source, line_number, point, -1),
                        "field '" + f.name + "' value " + quoted(token) + " is not a valid " + kind_name(f.kind) +
                            (is_float(f.kind) ? " number" : " integer"));
      store_value(f, point, v, c, cloud);
    }
    if (value != owner.size())
      throw_bad_input(at_point(source, line_number, point, -1),
                      std::to_string(value) + " values; expected " + std::to_string(owner.size()) + " (the FIELDS " +
                          "with their COUNTs)");
    ++point;
  }
  if (point != n)
    throw_bad_input(at_point(source, line_number, point, -1), "the data ends after " + std::to_string(point) +
                                                                  " of the " + std::to_string(n) + " POINTS of line " +
                                                                  std::to_string(h.points_line));
}

}  // namespace

PcdData read_pcd_bytes(std::span<const std::byte> bytes, const std::string& source) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  Header h = parse_header(text, source);
  PcdData data;
  data.width = h.width;
  data.height = h.height;
  data.viewpoint_translation = h.viewpoint_translation;
  data.viewpoint_rotation = h.viewpoint_rotation;
  data.binary = h.encoding == DataEncoding::binary;

  PointCloud& cloud = data.points;
  assign_roles(h, cloud, source, h.fields_line);
  const bool has_normals = has_role(h, Role::nx);
  const bool has_rgb = has_role(h, Role::rgb);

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
  }
  // ascii: a value takes at least two bytes ("0 " or "0\n"; the last line may lack its newline),
  // so no more points than that fit; a larger count fails at the end of the data, naming the line.
  const size_t n = h.encoding == DataEncoding::binary
                       ? static_cast<size_t>(h.points)
                       : static_cast<size_t>(std::min<std::uint64_t>(
                             h.points, (bytes.size() - h.payload_offset + 1) / (2 * h.values_per_line)));
  Columns c;
  c.positions.resize(n);
  if (has_normals) c.normals.resize(n);
  if (has_rgb) c.colors.resize(n);
  for (ScalarAttribute& a : cloud.extra) a.values.resize(n);

  if (h.encoding == DataEncoding::binary) decode_binary(bytes, h, c, cloud, source);
  else decode_ascii(text, h, n, c, cloud, source);

  // Keep the valid points, in order.
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  size_t kept = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3d p = c.positions[i];
    if (!is_finite(p)) {
      ++data.dropped_invalid_positions;
      continue;
    }
    if (std::fabs(p.x) > kFloatMax || std::fabs(p.y) > kFloatMax || std::fabs(p.z) > kFloatMax)
      throw_bad_input(at_point(source, -1, i, -1), "coordinate " + std::to_string(std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)})) +
                                                       " does not fit a 32-bit float; expected a smaller value");
    if (has_normals) {
      const Vec3f nrm = c.normals[i];
      if (!is_finite(nrm) || (nrm.x == 0 && nrm.y == 0 && nrm.z == 0)) {
        ++data.dropped_invalid_normals;
        continue;
      }
      c.normals[kept] = nrm;
    }
    c.positions[kept] = p;
    if (has_rgb) c.colors[kept] = c.colors[i];
    for (ScalarAttribute& a : cloud.extra) a.values[kept] = a.values[i];
    ++kept;
  }
  cloud.positions.resize(kept);
  for (size_t i = 0; i < kept; ++i) cloud.positions[i] = to_float(c.positions[i]);
  if (has_normals) {
    c.normals.resize(kept);
    cloud.normals = std::move(c.normals);
  }
  if (has_rgb) {
    c.colors.resize(kept);
    cloud.colors = std::move(c.colors);
  }
  for (ScalarAttribute& a : cloud.extra) a.values.resize(kept);
  return data;
}

PcdData read_pcd(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_pcd_bytes(bytes, path);
}

}  // namespace pointvis
