// PLY reader (include/pointvis/io.h): a hand-written parser that is safe on untrusted bytes.
//
// The header becomes a list of elements and their properties; the elements are then decoded in
// file order from the byte span. Before any element is allocated, its count is checked against
// the bytes that are left (every record takes at least a known number of bytes), so a tiny file
// claiming 10^12 vertices fails at once instead of allocating.
//
// Speed (issue 4): read_ply maps the file (file_view.h) instead of copying it. Binary vertex
// elements without list properties (nearly every file) have fixed-size records. The common
// layout, float32 x/y/z[/nx/ny/nz] as adjacent triples in native byte order and optional uchar
// red/green/blue, is appended to the output arrays straight from the records (no zero-fill, no
// conversion), and the zero/NaN-normal test is a bit test over each block just written;
// clear_unusable_normal runs only on a block where it finds one. Other fixed layouts are decoded column by column, one tight loop per
// property whose type and byte order are template parameters; there is no per-value dispatch.
// Faces and records with lists are walked record by record, with one type dispatch per list, not
// per value. ascii goes line by line.
//
// An element count of 0 is not an error here: a file with no vertices yields an empty cloud, and
// the caller decides whether that is acceptable.
#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <unordered_set>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "binary_types.h"
#include "core/huge_pages.h"
#include "core/prefault.h"
#include "file_view.h"
#include "pointvis/point_cloud.h"
#include "text_scan.h"
#include "chunk_frame.h"
#include "ply_layout.h"

namespace pointvis {
namespace {

using std::size_t;

// ---- scalar types (binary_types.h) and text (text_scan.h) ---------------------------------------

using binary::is_integer;
using binary::load;
using binary::size_of;
using binary::with_integer_type;
using binary::with_type;

const char* type_name(ScalarType t) { return binary::name_of(t); }

std::optional<ScalarType> parse_type_name(std::string_view name) {
  static constexpr std::pair<std::string_view, ScalarType> kNames[] = {
      {"char", ScalarType::int8},      {"int8", ScalarType::int8},       {"uchar", ScalarType::uint8},
      {"uint8", ScalarType::uint8},    {"short", ScalarType::int16},     {"int16", ScalarType::int16},
      {"ushort", ScalarType::uint16},  {"uint16", ScalarType::uint16},   {"int", ScalarType::int32},
      {"int32", ScalarType::int32},    {"uint", ScalarType::uint32},     {"uint32", ScalarType::uint32},
      {"float", ScalarType::float32},  {"float32", ScalarType::float32}, {"double", ScalarType::float64},
      {"float64", ScalarType::float64}};
  return lookup(name, kNames);
}

template <bool kSwap>
double load_as_double(ScalarType t, const std::byte* p) {
  return with_type(t, [&]<class T>() { return static_cast<double>(load<T, kSwap>(p)); });
}

// Colour channels read straight into bytes: uint8 as they are, uint16 scaled from 0..65535. Every
// other colour type is read as numbers and converted by colors_from_numbers (VertexRoles).
template <class T>
std::uint8_t color_byte(T v) {
  if constexpr (std::is_same_v<T, std::uint16_t>)
    return static_cast<std::uint8_t>((static_cast<std::uint32_t>(v) * 255u + 32767u) / 65535u);
  else
    return static_cast<std::uint8_t>(v);
}

std::uint8_t color_byte_of(ScalarType t, double v) {
  return with_type(t, [&]<class T>() { return color_byte<T>(static_cast<T>(v)); });
}

// ---- errors -----------------------------------------------------------------------------------

ErrorLocation location(const std::string& file, std::int64_t line, std::string_view element_name = {},
                       std::int64_t element = -1, std::int64_t byte_offset = -1) {
  ErrorLocation where;
  where.file = file;
  where.line = line;
  where.element_name = std::string(element_name);
  where.element = element;
  where.byte_offset = byte_offset;
  return where;
}

std::int64_t as_signed(std::uint64_t v) { return static_cast<std::int64_t>(v); }

// ---- header -----------------------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::float32;  ///< the value type, or the item type of a list
  bool is_list = false;
  ScalarType count_type = ScalarType::uint8;  ///< lists only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::int64_t header_line = 0;

  bool has_lists() const {
    return std::any_of(properties.begin(), properties.end(), [](const PlyProperty& p) { return p.is_list; });
  }
  /// Bytes of a binary record when every list is empty: the exact size when there are no lists.
  size_t min_record_size() const {
    size_t bytes = 0;
    for (const PlyProperty& p : properties) bytes += size_of(p.is_list ? p.count_type : p.type);
    return bytes;
  }
};

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
  size_t payload_offset = 0;
  std::int64_t payload_first_line = 0;  ///< 1-based line number of the first payload line (ascii)
};

std::uint64_t parse_element_count(std::string_view token, const std::string& file, std::int64_t line,
                                  std::string_view element) {
  const std::string what = "element " + text::quoted(element) + " count " + text::quoted(token);
  if (!token.empty() && token.front() == '-')
    throw_bad_input(location(file, line), what + " is negative; expected a non-negative integer");
  const text::Parsed<std::uint64_t> count = text::parse_integer<std::uint64_t>(token);
  if (count.status == text::NumberStatus::out_of_range)
    throw_bad_input(location(file, line), what + " is too large; expected a count that fits the file");
  if (!count.ok()) throw_bad_input(location(file, line), what + " is not a number; expected a non-negative integer");
  return count.value;
}

ScalarType parse_property_type(std::string_view token, const std::string& file, std::int64_t line) {
  if (auto type = parse_type_name(token)) return *type;
  throw_bad_input(location(file, line), "unknown property type " + text::quoted(token) +
                                            "; expected one of char/int8, uchar/uint8, short/int16, "
                                            "ushort/uint16, int/int32, uint/uint32, float/float32, "
                                            "double/float64");
}

PlyHeader parse_header(std::span<const std::byte> bytes, const std::string& file) {
  const std::string_view text = text::as_text(bytes);
  text::LineReader lines(text);
  text::Line line;
  if (!lines.next(line) || line.content != "ply")
    throw_bad_input(location(file, 1), text.empty() ? "the file is empty; expected a PLY header starting with 'ply'"
                                                    : "the file does not start with the PLY magic line 'ply'");
  PlyHeader header;
  bool have_format = false;
  // Names seen so far, so that a header of 200,000 properties is checked in linear time.
  std::unordered_set<std::string_view> element_names, property_names;
  std::vector<std::string_view> t;
  while (lines.next(line)) {
    const std::int64_t n = line.number;
    // A header is text: a control byte (a NUL most often) means a damaged or non-PLY file, and
    // would otherwise surface as a misleading "lacks 'x'" once it is glued to a name.
    if (const auto bad = std::find_if(line.text.begin(), line.text.end(),
                                      [](char c) { return static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r' && c != '\v' && c != '\f'; });
        bad != line.text.end()) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(*bad)));
      throw_bad_input(location(file, n), std::string(*bad == '\0' ? "a NUL byte" : "a control byte") + " (" + code +
                                             ") at column " + std::to_string(bad - line.text.begin() + 1) +
                                             " of the header; expected text up to 'end_header' (is the file damaged?)");
    }
    text::split_blanks(line.text, t);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    const std::string keyword(t[0]);
    if (keyword == "format") {
      if (have_format) throw_bad_input(location(file, n), "a second 'format' line; expected exactly one");
      if (t.size() != 3) throw_bad_input(location(file, n), "malformed format line; expected 'format <encoding> 1.0'");
      header.format = text::keyword(t[1], kPlyFormats, location(file, n), "format");
      if (t[2] != "1.0" && t[2] != "1")
        throw_bad_input(location(file, n), "unsupported PLY version " + text::quoted(t[2]) + "; expected 1.0");
      have_format = true;
    } else if (keyword == "element") {
      if (t.size() != 3)
        throw_bad_input(location(file, n), "malformed element line; expected 'element <name> <count>'");
      if (!element_names.insert(t[1]).second)
        throw_bad_input(location(file, n), "a second element named " + text::quoted(t[1]) + "; expected unique names");
      property_names.clear();
      PlyElement element;
      element.name = std::string(t[1]);
      element.count = parse_element_count(t[2], file, n, t[1]);
      element.header_line = n;
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty())
        throw_bad_input(location(file, n), "a property before any element; expected 'element' first");
      PlyProperty property;
      if (t.size() >= 2 && t[1] == "list") {
        if (t.size() != 5)
          throw_bad_input(location(file, n),
                          "malformed list property; expected 'property list <count type> <item type> <name>'");
        property.is_list = true;
        property.count_type = parse_property_type(t[2], file, n);
        property.type = parse_property_type(t[3], file, n);
        property.name = std::string(t[4]);
        if (!is_integer(property.count_type))
          throw_bad_input(location(file, n), "list " + text::quoted(property.name) + " has count type " +
                                                 type_name(property.count_type) + "; expected an integer type");
      } else {
        if (t.size() != 3)
          throw_bad_input(location(file, n), "malformed property line; expected 'property <type> <name>'");
        property.type = parse_property_type(t[1], file, n);
        property.name = std::string(t[2]);
      }
      PlyElement& element = header.elements.back();
      if (!property_names.insert(t.back()).second)
        throw_bad_input(location(file, n), "element " + text::quoted(element.name) + " has a second property " +
                                               text::quoted(property.name) + "; expected unique names");
      element.properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      if (t.size() != 1) throw_bad_input(location(file, n), "malformed end_header line; expected 'end_header' alone");
      if (!have_format)
        throw_bad_input(location(file, n), "the header has no 'format' line; expected one before end_header");
      header.payload_offset = lines.position();
      header.payload_first_line = n + 1;
      return header;
    } else {
      throw_bad_input(location(file, n), "unknown header keyword " + text::quoted(keyword) +
                                             "; expected format, comment, obj_info, element, property or end_header");
    }
  }
  throw_bad_input(location(file, lines.number()),
                  "the header has no 'end_header' line; expected one after the properties");
}

// ---- what each property becomes --------------------------------------------------------------

constexpr float Vec3f::*kAxes[3] = {&Vec3f::x, &Vec3f::y, &Vec3f::z};
constexpr double Vec3d::*kWideAxes[3] = {&Vec3d::x, &Vec3d::y, &Vec3d::z};
constexpr std::uint8_t Rgb8::*kChannels[3] = {&Rgb8::r, &Rgb8::g, &Rgb8::b};

struct VertexRoles {
  std::array<int, 3> position{-1, -1, -1};
  std::array<int, 3> normal{-1, -1, -1};
  std::array<int, 3> color{-1, -1, -1};
  std::vector<int> extras;  ///< property indices, in the order of PointCloud::extra
  /// The colour properties are neither all uchar nor all ushort: they are read as the last three
  /// extras and turned into colours by colors_from_numbers (finish_colors), which decides the
  /// range (floats in [0, 1] or [0, 255]) from every value and refuses values outside both.
  bool colors_as_numbers = false;
  bool color_floats = false;
};

struct Plan {
  int vertex_element = -1;
  VertexRoles roles;
  int face_element = -1;
  int face_indices = -1;  ///< the list property vertex_indices / vertex_index of the face element
  std::uint64_t vertex_count = 0;
  /// x, y or z is stored wider than a float (double, 32-bit integers): positions are decoded in
  /// double first and kept relative to an origin when large (PointCloud::origin, choose_origin).
  bool wide_positions = false;
};

int find_property(const PlyElement& element, std::string_view name) {
  for (size_t i = 0; i < element.properties.size(); ++i)
    if (element.properties[i].name == name) return static_cast<int>(i);
  return -1;
}

// Three properties forming one attribute: all present (their indices), none (nullopt), or an error.
// `required` makes none an error too.
std::optional<std::array<int, 3>> find_triple(const PlyElement& element, const std::array<std::string_view, 3>& names,
                                              const std::string& what, bool required, const std::string& file) {
  std::array<int, 3> found{};
  int present = 0;
  for (size_t i = 0; i < 3; ++i) {
    found[i] = find_property(element, names[i]);
    if (found[i] < 0) continue;
    ++present;
    if (element.properties[static_cast<size_t>(found[i])].is_list)
      throw_bad_input(location(file, element.header_line),
                      "vertex property '" + std::string(names[i]) + "' is a list; expected a scalar");
  }
  if (present == 3) return found;
  if (present == 0 && !required) return std::nullopt;
  std::string missing;
  for (size_t i = 0; i < 3; ++i)
    if (found[i] < 0) missing += (missing.empty() ? "'" : ", '") + std::string(names[i]) + "'";
  throw_bad_input(location(file, element.header_line, element.name),
                  "element 'vertex' lacks " + missing + "; expected " + what);
}

VertexRoles vertex_roles(const PlyElement& vertex, const std::string& file) {
  VertexRoles roles;
  roles.position = *find_triple(vertex, {"x", "y", "z"}, "all of x, y, z", true, file);
  if (auto normal = find_triple(vertex, {"nx", "ny", "nz"}, "all three of nx, ny, nz or none", false, file))
    roles.normal = *normal;
  // Colour: the first complete family wins. red/green/blue and diffuse_* are only ever colours, so
  // a partial set is an error; r/g/b are common single-letter names for other things too, so a
  // partial set of those is simply kept as extra properties.
  if (auto c = find_triple(vertex, {"red", "green", "blue"}, "all of red, green, blue or none", false, file))
    roles.color = *c;
  else if (auto d = find_triple(vertex, {"diffuse_red", "diffuse_green", "diffuse_blue"},
                                "all of diffuse_red, diffuse_green, diffuse_blue or none", false, file))
    roles.color = *d;
  else if (int r = find_property(vertex, "r"), g = find_property(vertex, "g"), b = find_property(vertex, "b");
           r >= 0 && g >= 0 && b >= 0 && !vertex.properties[static_cast<size_t>(r)].is_list &&
           !vertex.properties[static_cast<size_t>(g)].is_list && !vertex.properties[static_cast<size_t>(b)].is_list)
    roles.color = {r, g, b};
  const bool rgb_letters = roles.color[0] >= 0 && vertex.properties[static_cast<size_t>(roles.color[0])].name == "r";

  for (size_t i = 0; i < vertex.properties.size(); ++i) {
    const PlyProperty& p = vertex.properties[i];
    const int index = static_cast<int>(i);
    if (p.is_list) continue;
    auto claimed = [&](const std::array<int, 3>& triple) {
      return std::find(triple.begin(), triple.end(), index) != triple.end();
    };
    if (claimed(roles.position) || claimed(roles.normal) || claimed(roles.color)) continue;
    if (p.name == "alpha" || p.name == "diffuse_alpha" || (rgb_letters && p.name == "a")) continue;
    roles.extras.push_back(index);
  }
  if (roles.color[0] >= 0) {
    const auto all_of_type = [&](ScalarType t) {
      return std::all_of(roles.color.begin(), roles.color.end(),
                         [&](int p) { return vertex.properties[static_cast<size_t>(p)].type == t; });
    };
    if (!all_of_type(ScalarType::uint8) && !all_of_type(ScalarType::uint16)) {
      roles.colors_as_numbers = true;
      roles.color_floats = std::any_of(roles.color.begin(), roles.color.end(), [&](int p) {
        return !is_integer(vertex.properties[static_cast<size_t>(p)].type);
      });
      roles.extras.insert(roles.extras.end(), roles.color.begin(), roles.color.end());
      roles.color = {-1, -1, -1};
    }
  }
  return roles;
}

// The colours read as numbers (VertexRoles::colors_as_numbers): the last three extras become
// PointCloud::colors.
void finish_colors(const VertexRoles& roles, PointCloud& cloud, const std::string& file) {
  if (!roles.colors_as_numbers) return;
  const size_t n = cloud.size(), first = cloud.extra.size() - 3;
  std::vector<double> rgb(3 * n);
  for (size_t c = 0; c < 3; ++c)
    for (size_t i = 0; i < n; ++i) rgb[3 * i + c] = cloud.extra[first + c].values[i];
  cloud.extra.resize(first);
  cloud.colors = colors_from_numbers(rgb, roles.color_floats ? ColorRange::automatic : ColorRange::byte, file);
}

Plan make_plan(const PlyHeader& header, const std::string& file) {
  Plan plan;
  for (size_t e = 0; e < header.elements.size(); ++e) {
    if (header.elements[e].name == "vertex") plan.vertex_element = static_cast<int>(e);
    if (header.elements[e].name == "face") plan.face_element = static_cast<int>(e);
  }
  if (plan.vertex_element < 0)
    throw_bad_input(location(file, header.payload_first_line - 1),
                    "the header declares no element 'vertex'; expected one with properties x, y, z");
  const PlyElement& vertex = header.elements[static_cast<size_t>(plan.vertex_element)];
  plan.roles = vertex_roles(vertex, file);
  plan.vertex_count = vertex.count;
  for (int p : plan.roles.position) {
    const ScalarType t = vertex.properties[static_cast<size_t>(p)].type;
    plan.wide_positions = plan.wide_positions || t == ScalarType::float64 || t == ScalarType::int32 ||
                          t == ScalarType::uint32;
  }
  if (plan.face_element >= 0) {
    const PlyElement& face = header.elements[static_cast<size_t>(plan.face_element)];
    plan.face_indices = find_property(face, "vertex_indices");
    if (plan.face_indices < 0) plan.face_indices = find_property(face, "vertex_index");
    if (plan.face_indices < 0)
      throw_bad_input(location(file, face.header_line, "face"),
                      "element 'face' has no property 'vertex_indices' or 'vertex_index'; expected a list of "
                      "vertex indices");
    const PlyProperty& indices = face.properties[static_cast<size_t>(plan.face_indices)];
    if (!indices.is_list || !is_integer(indices.type))
      throw_bad_input(location(file, face.header_line, "face"),
                      "face property '" + indices.name + "' is " +
                          (indices.is_list ? std::string("a list of ") + type_name(indices.type) : "not a list") +
                          "; expected a list of integer vertex indices");
  }
  return plan;
}

// ---- decoding shared by all encodings ----------------------------------------------------------

struct Context {
  std::span<const std::byte> bytes;
  const std::string& file;
  const PlyHeader& header;
  const Plan& plan;
  std::vector<Vec3d>* world;  ///< Plan::wide_positions: the positions in double, else null
};

void allocate_extras(const PlyElement& vertex, const VertexRoles& roles, size_t n, PointCloud& cloud) {
  for (int p : roles.extras) {
    const PlyProperty& property = vertex.properties[static_cast<size_t>(p)];
    cloud.extra.push_back(ScalarAttribute{property.name, property.type, std::vector<double>(n)});
  }
}

void allocate_vertices(const Context& c, const PlyElement& vertex, size_t n, PointCloud& cloud) {
  const VertexRoles& roles = c.plan.roles;
  if (c.world != nullptr) c.world->resize(n);
  detail::resize_huge_prefaulted(cloud.positions, n);
  if (roles.normal[0] >= 0) detail::resize_huge_prefaulted(cloud.normals, n);
  if (roles.color[0] >= 0) detail::resize_huge_prefaulted(cloud.colors, n);
  allocate_extras(vertex, roles, n, cloud);
}

// One vertex from its property values (ascii, and binary records with lists).
void store_vertex_row(const Context& c, std::span<const double> row, const PlyElement& vertex, size_t i,
                      PointCloud& cloud) {
  const VertexRoles& roles = c.plan.roles;
  auto at = [&](int p) { return row[static_cast<size_t>(p)]; };
  for (size_t a = 0; a < 3; ++a) cloud.positions[i].*kAxes[a] = static_cast<float>(at(roles.position[a]));
  if (c.world != nullptr) (*c.world)[i] = {at(roles.position[0]), at(roles.position[1]), at(roles.position[2])};
  if (cloud.has_normals())
    for (size_t a = 0; a < 3; ++a) cloud.normals[i].*kAxes[a] = static_cast<float>(at(roles.normal[a]));
  if (cloud.has_colors())
    for (size_t ch = 0; ch < 3; ++ch)
      cloud.colors[i].*kChannels[ch] =
          color_byte_of(vertex.properties[static_cast<size_t>(roles.color[ch])].type, at(roles.color[ch]));
  for (size_t k = 0; k < roles.extras.size(); ++k) cloud.extra[k].values[i] = at(roles.extras[k]);
}

// Every vertex keeps its slot (io.h): a non-finite position stays as it is, a normal that is zero
// or not finite becomes (0, 0, 0), "no normal for this point".
void clear_unusable_normal(PointCloud& cloud, size_t i) {
  if (cloud.has_normals() && !is_usable_normal(cloud.normals[i])) cloud.normals[i] = {};
}

void append_fan(std::span<const std::uint32_t> corners, std::vector<std::array<std::uint32_t, 3>>& triangles) {
  for (size_t k = 2; k < corners.size(); ++k) triangles.push_back({corners[0], corners[k - 1], corners[k]});
}

std::string index_range_text(std::uint64_t vertex_count) {
  return vertex_count == 0 ? std::string("expected no face (the file has no vertices)")
                           : "expected 0.." + std::to_string(vertex_count - 1) + " (the file has " +
                                 std::to_string(vertex_count) + " vertices)";
}

// ---- binary ------------------------------------------------------------------------------------

[[noreturn]] void fail_truncated(const Context& c, const PlyElement& element, std::uint64_t index, size_t offset,
                                 size_t needed) {
  throw_bad_input(location(c.file, -1, element.name, as_signed(index), static_cast<std::int64_t>(offset)),
                  "truncated: " + element.name + " " + std::to_string(index) + " of the " +
                      std::to_string(element.count) + " the header declares needs " + std::to_string(needed) +
                      " bytes from byte " + std::to_string(offset) + " but the file ends at byte " +
                      std::to_string(c.bytes.size()) + "; expected the complete payload");
}

// Walks one binary record from `offset`: on_scalar(property, pointer) for each scalar,
// on_list(property, count, items pointer, items offset) for each list, whose items are known to
// be inside the data. Returns the offset after the record.
template <bool kSwap, class OnScalar, class OnList>
size_t walk_binary_record(const Context& c, const PlyElement& element, std::uint64_t index, size_t offset,
                          OnScalar&& on_scalar, OnList&& on_list) {
  const std::byte* data = c.bytes.data();
  const size_t size = c.bytes.size();
  for (size_t p = 0; p < element.properties.size(); ++p) {
    const PlyProperty& property = element.properties[p];
    if (!property.is_list) {
      const size_t bytes = size_of(property.type);
      if (bytes > size - offset) fail_truncated(c, element, index, offset, bytes);
      on_scalar(p, data + offset);
      offset += bytes;
      continue;
    }
    const size_t count_bytes = size_of(property.count_type);
    if (count_bytes > size - offset) fail_truncated(c, element, index, offset, count_bytes);
    const std::int64_t count = with_integer_type(
        property.count_type, [&]<class T>() { return static_cast<std::int64_t>(load<T, kSwap>(data + offset)); });
    if (count < 0)
      throw_bad_input(
          location(c.file, -1, element.name, as_signed(index), static_cast<std::int64_t>(offset)),
          "list '" + property.name + "' has count " + std::to_string(count) + "; expected a non-negative count");
    offset += count_bytes;
    const size_t items_bytes = static_cast<size_t>(count) * size_of(property.type);
    if (items_bytes > size - offset) fail_truncated(c, element, index, offset, items_bytes);
    on_list(p, static_cast<std::uint64_t>(count), data + offset, offset);
    offset += items_bytes;
  }
  return offset;
}

template <bool kSwap>
size_t skip_binary_element(const Context& c, const PlyElement& element, size_t offset) {
  if (!element.has_lists()) return offset + static_cast<size_t>(element.count) * element.min_record_size();
  auto ignore_scalar = [](size_t, const std::byte*) {};
  auto ignore_list = [](size_t, std::uint64_t, const std::byte*, size_t) {};
  for (std::uint64_t i = 0; i < element.count; ++i)
    offset = walk_binary_record<kSwap>(c, element, i, offset, ignore_scalar, ignore_list);
  return offset;
}

// One attribute of consecutive fixed-size records seen as a sequence of T (Vec3f or Rgb8) whose
// bytes lie `stride` apart. Lets std::vector::insert construct the attribute straight from the
// file bytes: a resize would first zero-fill the whole array, another pass over memory as large
// as the output. Only what insert uses on a random-access iterator is defined.
template <class T>
struct RecordIterator {
  using iterator_category = std::random_access_iterator_tag;
  using value_type = T;
  using difference_type = std::ptrdiff_t;
  using pointer = const T*;
  using reference = T;

  const std::byte* at;
  size_t stride;

  T operator*() const {
    T value;
    std::memcpy(&value, at, sizeof value);
    return value;
  }
  RecordIterator& operator++() {
    at += stride;
    return *this;
  }
  RecordIterator operator++(int) {
    RecordIterator before = *this;
    at += stride;
    return before;
  }
  RecordIterator& operator--() {
    at -= stride;
    return *this;
  }
  RecordIterator& operator+=(difference_type k) {
    at += k * static_cast<difference_type>(stride);
    return *this;
  }
  friend difference_type operator-(const RecordIterator& a, const RecordIterator& b) {
    return (a.at - b.at) / static_cast<difference_type>(a.stride);
  }
  friend bool operator==(const RecordIterator& a, const RecordIterator& b) { return a.at == b.at; }
};
static_assert(std::is_trivially_copyable_v<Vec3f> && sizeof(Vec3f) == 12);
static_assert(std::is_trivially_copyable_v<Rgb8> && sizeof(Rgb8) == 3);

// Whether any of `count` normals is zero or not finite (clear_unusable_normal has work): IEEE bit
// tests (exponent all ones: Inf or NaN; magnitude bits all zero: +-0) that compile to branch-free
// code, so the per-vertex fix runs only on a block that needs it.
bool any_unusable_normal(const Vec3f* normals, size_t count) {
  constexpr std::uint32_t kExponent = 0x7f800000u;
  constexpr std::uint32_t kMagnitude = 0x7fffffffu;
  auto non_finite = [](std::uint32_t bits) { return (bits & kExponent) == kExponent; };
  bool suspect = false;
  for (size_t i = 0; i < count; ++i) {
    const std::uint32_t x = std::bit_cast<std::uint32_t>(normals[i].x);
    const std::uint32_t y = std::bit_cast<std::uint32_t>(normals[i].y);
    const std::uint32_t z = std::bit_cast<std::uint32_t>(normals[i].z);
    // Into locals first, then a bitwise or: no branch per value (clang warns on `|` between calls).
    const bool bad_x = non_finite(x), bad_y = non_finite(y), bad_z = non_finite(z), zero = ((x | y | z) & kMagnitude) == 0;
    suspect |= bad_x | bad_y | bad_z | zero;
  }
  return suspect;
}

// The fast path: fixed-size records, decoded one property column at a time. The columns are
// taken in blocks of records small enough to stay in cache, so the record bytes come from memory
// once however many properties there are.
template <bool kSwap>
size_t read_fixed_vertices(const Context& c, const PlyElement& vertex, size_t offset, PointCloud& cloud) {
  const VertexRoles& roles = c.plan.roles;
  const size_t n = vertex.count;
  const size_t stride = vertex.min_record_size();
  std::vector<size_t> property_offset(vertex.properties.size());
  for (size_t p = 0, at = 0; p < vertex.properties.size(); at += size_of(vertex.properties[p].type), ++p)
    property_offset[p] = at;
  const std::byte* base = c.bytes.data() + offset;
  auto column = [&](int p) { return base + property_offset[static_cast<size_t>(p)]; };
  auto type_of = [&](int p) { return vertex.properties[static_cast<size_t>(p)].type; };
  auto packed_floats = [&](const std::array<int, 3>& props) {
    return !kSwap && type_of(props[0]) == ScalarType::float32 && type_of(props[1]) == ScalarType::float32 &&
           type_of(props[2]) == ScalarType::float32 && column(props[1]) == column(props[0]) + 4 &&
           column(props[2]) == column(props[0]) + 8;
  };
  const bool positions_packed = packed_floats(roles.position);
  const bool normals_packed = roles.normal[0] >= 0 && packed_floats(roles.normal);

  auto read_vec3 = [&](const std::array<int, 3>& props, bool packed, Vec3f* out, size_t begin, size_t end) {
    if (packed) {
      const std::byte* from = column(props[0]);
      if (stride == sizeof(Vec3f)) {
        std::memcpy(out + begin, from + begin * stride, (end - begin) * sizeof(Vec3f));
      } else {
        for (size_t i = begin; i < end; ++i) std::memcpy(out + i, from + i * stride, sizeof(Vec3f));
      }
      return;
    }
    for (size_t a = 0; a < 3; ++a)
      with_type(type_of(props[a]), [&]<class T>() {
        const std::byte* from = column(props[a]);
        float Vec3f::*axis = kAxes[a];
        for (size_t i = begin; i < end; ++i) out[i].*axis = static_cast<float>(load<T, kSwap>(from + i * stride));
      });
  };

  // The common layout (float32 x/y/z and nx/ny/nz, each triple adjacent, in native order; uchar
  // colours): each attribute array is appended block by block straight from the records, with no
  // zero-fill and no conversion. The checks run on the block just written, still in cache.
  auto all_uint8 = [&](const std::array<int, 3>& props) {
    return type_of(props[0]) == ScalarType::uint8 && type_of(props[1]) == ScalarType::uint8 &&
           type_of(props[2]) == ScalarType::uint8;
  };
  const bool with_normals = roles.normal[0] >= 0;
  const bool with_colors = roles.color[0] >= 0;
  auto packed_bytes = [&](const std::array<int, 3>& props) {
    return column(props[1]) == column(props[0]) + 1 && column(props[2]) == column(props[0]) + 2;
  };
  const bool one_pass = positions_packed && (!with_normals || normals_packed) &&
                        (!with_colors || (all_uint8(roles.color) && packed_bytes(roles.color)));
  if (one_pass) {
    allocate_extras(vertex, roles, n, cloud);
    detail::reserve_huge(cloud.positions, n);
    if (with_normals) detail::reserve_huge(cloud.normals, n);
    if (with_colors) detail::reserve_huge(cloud.colors, n);
    // The append below is one thread's copy: its page faults, in parallel first (prefault.h).
    detail::prefault_for_writing({{cloud.positions.data(), n * sizeof(Vec3f)},
                                  {with_normals ? cloud.normals.data() : nullptr, n * sizeof(Vec3f)},
                                  {with_colors ? cloud.colors.data() : nullptr, n * sizeof(cloud.colors[0])}});
  } else {
    allocate_vertices(c, vertex, n, cloud);
  }
  auto append = [&]<class T>(std::vector<T>& to, int first_property, size_t begin, size_t end) {
    const std::byte* from = column(first_property);
    to.insert(to.end(), RecordIterator<T>{from + begin * stride, stride}, RecordIterator<T>{from + end * stride, stride});
  };

  constexpr size_t kBlockBytes = 64 * 1024;
  const size_t block = std::max<size_t>(1, kBlockBytes / std::max<size_t>(1, stride));
  for (size_t begin = 0; begin < n; begin += block) {
    const size_t end = std::min(n, begin + block);
    if (one_pass) {
      append(cloud.positions, roles.position[0], begin, end);
      if (with_normals) append(cloud.normals, roles.normal[0], begin, end);
      if (with_colors) append(cloud.colors, roles.color[0], begin, end);
    } else {
      if (c.world != nullptr) {
        for (size_t ax = 0; ax < 3; ++ax)
          with_type(type_of(roles.position[ax]), [&]<class T>() {
            const std::byte* from = column(roles.position[ax]);
            double Vec3d::*axis = kWideAxes[ax];
            Vec3d* world = c.world->data();
            for (size_t i = begin; i < end; ++i) world[i].*axis = static_cast<double>(load<T, kSwap>(from + i * stride));
          });
      } else {
        read_vec3(roles.position, positions_packed, cloud.positions.data(), begin, end);
      }
      if (cloud.has_normals()) read_vec3(roles.normal, normals_packed, cloud.normals.data(), begin, end);
      if (cloud.has_colors())
        for (size_t ch = 0; ch < 3; ++ch)
          with_type(type_of(roles.color[ch]), [&]<class T>() {
            const std::byte* from = column(roles.color[ch]);
            std::uint8_t Rgb8::*channel = kChannels[ch];
            Rgb8* colors = cloud.colors.data();
            for (size_t i = begin; i < end; ++i) colors[i].*channel = color_byte<T>(load<T, kSwap>(from + i * stride));
          });
    }
    for (size_t k = 0; k < roles.extras.size(); ++k)
      with_type(type_of(roles.extras[k]), [&]<class T>() {
        const std::byte* from = column(roles.extras[k]);
        double* values = cloud.extra[k].values.data();
        for (size_t i = begin; i < end; ++i) values[i] = static_cast<double>(load<T, kSwap>(from + i * stride));
      });
    if (with_normals && any_unusable_normal(cloud.normals.data() + begin, end - begin))
      for (size_t i = begin; i < end; ++i) clear_unusable_normal(cloud, i);
  }
  return offset + n * stride;
}

// Vertex records with list properties (rare): record by record, lists skipped.
template <bool kSwap>
size_t read_variable_vertices(const Context& c, const PlyElement& vertex, size_t offset, PointCloud& cloud) {
  std::vector<double> row(vertex.properties.size());
  auto ignore_list = [](size_t, std::uint64_t, const std::byte*, size_t) {};
  for (size_t i = 0; i < vertex.count; ++i) {
    offset = walk_binary_record<kSwap>(
        c, vertex, i, offset,
        [&](size_t p, const std::byte* at) { row[p] = load_as_double<kSwap>(vertex.properties[p].type, at); },
        ignore_list);
    store_vertex_row(c, row, vertex, i, cloud);
    clear_unusable_normal(cloud, i);
  }
  return offset;
}

[[noreturn]] void fail_face_index(const Context& c, std::uint64_t face, size_t corner, std::int64_t index,
                                  size_t byte_offset) {
  throw_bad_input(location(c.file, -1, "face", as_signed(face), static_cast<std::int64_t>(byte_offset)),
                  "corner " + std::to_string(corner) + " has vertex index " + std::to_string(index) + "; " +
                      index_range_text(c.plan.vertex_count));
}

// Faces whose only property is the index list (nearly every mesh file): count and index types are
// template parameters, triangles take a branch of their own.
template <bool kSwap, class CountT, class IndexT>
size_t read_index_only_faces(const Context& c, const PlyElement& face, size_t offset,
                             std::vector<std::array<std::uint32_t, 3>>& triangles) {
  const std::byte* data = c.bytes.data();
  const size_t size = c.bytes.size();
  const std::uint64_t vertex_count = c.plan.vertex_count;
  std::vector<std::uint32_t> corners;
  auto corner = [&](std::uint64_t f, const std::byte* items, size_t items_offset, size_t k) {
    const IndexT v = load<IndexT, kSwap>(items + k * sizeof(IndexT));
    bool in_range = static_cast<std::uint64_t>(v) < vertex_count;
    if constexpr (std::is_signed_v<IndexT>) in_range = in_range && v >= 0;
    if (!in_range) [[unlikely]]
      fail_face_index(c, f, k, static_cast<std::int64_t>(v), items_offset + k * sizeof(IndexT));
    return static_cast<std::uint32_t>(v);
  };
  for (std::uint64_t f = 0; f < face.count; ++f) {
    if (sizeof(CountT) > size - offset) fail_truncated(c, face, f, offset, sizeof(CountT));
    const CountT raw_count = load<CountT, kSwap>(data + offset);
    if (raw_count < 3) [[unlikely]]
      throw_bad_input(location(c.file, -1, "face", as_signed(f), static_cast<std::int64_t>(offset)),
                      "has " + std::to_string(raw_count) + " corners; expected at least 3");
    const auto count = static_cast<size_t>(raw_count);
    offset += sizeof(CountT);
    if (count * sizeof(IndexT) > size - offset) fail_truncated(c, face, f, offset, count * sizeof(IndexT));
    const std::byte* items = data + offset;
    if (count == 3) {
      triangles.push_back({corner(f, items, offset, 0), corner(f, items, offset, 1), corner(f, items, offset, 2)});
    } else {
      corners.resize(count);
      for (size_t k = 0; k < count; ++k) corners[k] = corner(f, items, offset, k);
      append_fan(corners, triangles);
    }
    offset += count * sizeof(IndexT);
  }
  return offset;
}

template <bool kSwap>
size_t read_binary_faces(const Context& c, const PlyElement& face, size_t offset,
                         std::vector<std::array<std::uint32_t, 3>>& triangles) {
  const size_t index_property = static_cast<size_t>(c.plan.face_indices);
  const ScalarType index_type = face.properties[index_property].type;
  const std::uint64_t vertex_count = c.plan.vertex_count;
  if (face.properties.size() == 1)
    return with_integer_type(face.properties[0].count_type, [&]<class CountT>() {
      return with_integer_type(index_type, [&]<class IndexT>() {
        return read_index_only_faces<kSwap, CountT, IndexT>(c, face, offset, triangles);
      });
    });
  std::vector<std::uint32_t> corners;
  auto ignore_scalar = [](size_t, const std::byte*) {};
  for (std::uint64_t f = 0; f < face.count; ++f) {
    const size_t record_offset = offset;
    offset = walk_binary_record<kSwap>(
        c, face, f, offset, ignore_scalar,
        [&](size_t p, std::uint64_t count, const std::byte* items, size_t items_offset) {
          if (p != index_property) return;
          if (count < 3)
            throw_bad_input(location(c.file, -1, "face", as_signed(f), static_cast<std::int64_t>(record_offset)),
                            "has " + std::to_string(count) + " corners; expected at least 3");
          corners.resize(static_cast<size_t>(count));
          with_integer_type(index_type, [&]<class T>() {
            for (size_t k = 0; k < corners.size(); ++k) {
              const T v = load<T, kSwap>(items + k * sizeof(T));
              bool in_range = static_cast<std::uint64_t>(v) < vertex_count;
              if constexpr (std::is_signed_v<T>) in_range = in_range && v >= 0;
              if (!in_range) [[unlikely]]
                fail_face_index(c, f, k, static_cast<std::int64_t>(v), items_offset + k * sizeof(T));
              corners[k] = static_cast<std::uint32_t>(v);
            }
          });
          append_fan(corners, triangles);
        });
  }
  return offset;
}

template <bool kSwap>
void decode_binary(const Context& c, PlyData& out) {
  size_t offset = c.header.payload_offset;
  for (size_t e = 0; e < c.header.elements.size(); ++e) {
    const PlyElement& element = c.header.elements[e];
    // Every record takes at least min_record_size bytes: check the count before allocating.
    const size_t min_size = element.min_record_size();
    const size_t remaining = c.bytes.size() - offset;
    if (min_size > 0 && element.count > remaining / min_size) {
      if (!element.has_lists()) {
        const std::uint64_t first_missing = remaining / min_size;
        fail_truncated(c, element, first_missing, offset + first_missing * min_size, min_size);
      }
      skip_binary_element<kSwap>(c, element, offset);  // stops at the first record past the end
      fail_truncated(c, element, element.count, c.bytes.size(), min_size);
    }
    if (static_cast<int>(e) == c.plan.vertex_element) {
      if (element.has_lists()) {
        allocate_vertices(c, element, static_cast<size_t>(element.count), out.points);
        offset = read_variable_vertices<kSwap>(c, element, offset, out.points);
      } else {
        offset = read_fixed_vertices<kSwap>(c, element, offset, out.points);  // allocates them itself
      }
    } else if (static_cast<int>(e) == c.plan.face_element) {
      // A valid face has at least 3 indices: reserve no more triangles than the bytes could hold.
      const size_t index_size = size_of(element.properties[static_cast<size_t>(c.plan.face_indices)].type);
      out.triangles.reserve(
          std::min<size_t>(static_cast<size_t>(element.count), remaining / (min_size + 3 * index_size)));
      offset = read_binary_faces<kSwap>(c, element, offset, out.triangles);
    } else {
      offset = skip_binary_element<kSwap>(c, element, offset);
    }
  }
  // Bytes after the last element are ignored (some writers pad their files).
}

// ---- ascii -------------------------------------------------------------------------------------


// Walks one ascii record (one line): on_scalar(property, value) per scalar, on_list(property,
// items) per list. Too few values, non-numeric tokens and extra values are errors naming the line.
template <class OnScalar, class OnList>
void walk_ascii_record(const Context& c, const PlyElement& element, std::uint64_t index, std::string_view line,
                       std::int64_t line_number, std::vector<double>& items, OnScalar&& on_scalar, OnList&& on_list) {
  text::Tokens tokens(line);
  auto where = [&] { return location(c.file, line_number, element.name, as_signed(index)); };
  // `what` names the value, built only for a message: the loop runs once per value.
  auto next_value = [&](ScalarType type, auto&& what) {
    std::string_view token;
    if (!tokens.next(token))
      throw_bad_input(where(), "the line ends early; expected " + what() + " (" + type_name(type) + ")");
    const std::optional<double> value = text::parse_value(token, binary::type_of(type));
    if (!value)
      throw_bad_input(where(), text::quoted(token) + " is not a valid " + type_name(type) + " for " + what());
    return *value;
  };
  for (size_t p = 0; p < element.properties.size(); ++p) {
    const PlyProperty& property = element.properties[p];
    if (!property.is_list) {
      on_scalar(p, next_value(property.type, [&] { return "property '" + property.name + "'"; }));
      continue;
    }
    const double count = next_value(property.count_type, [&] { return "the count of list '" + property.name + "'"; });
    if (count < 0)
      throw_bad_input(where(), "list '" + property.name + "' has count " +
                                   std::to_string(static_cast<std::int64_t>(count)) +
                                   "; expected a non-negative count");
    items.clear();
    const auto n = static_cast<std::uint64_t>(count);
    for (std::uint64_t k = 0; k < n; ++k)
      items.push_back(next_value(property.type, [&] {
        return "item " + std::to_string(k) + " of the " + std::to_string(n) + " in list '" + property.name + "'";
      }));
    on_list(p, std::span<const double>(items));
  }
  std::string_view extra;
  if (tokens.next(extra))
    throw_bad_input(where(), "more values than the header declares for one " + element.name + " (" +
                                 text::quoted(extra) + " after the last property); expected " +
                                 std::to_string(element.properties.size()) + " properties per line");
}

void decode_ascii(const Context& c, PlyData& out) {
  text::LineReader lines(text::as_text(c.bytes), c.header.payload_offset, c.header.payload_first_line - 1);
  std::vector<double> row;
  std::vector<double> items;
  std::vector<std::uint32_t> corners;
  auto ignore_scalar = [](size_t, double) {};
  auto ignore_list = [](size_t, std::span<const double>) {};
  for (size_t e = 0; e < c.header.elements.size(); ++e) {
    const PlyElement& element = c.header.elements[e];
    // Every record is a line holding at least one character and one separator per value (the last
    // line may lack its newline), so at most `fit` records can follow. A larger count is an error
    // found below at the exact line where the records run out or stop making sense; until then
    // nothing beyond `fit` records is allocated.
    const size_t min_size = std::max<size_t>(1, 2 * element.properties.size());
    const size_t remaining = c.bytes.size() - lines.position();
    const size_t fit = (remaining + 1) / min_size;
    const size_t allocated = static_cast<size_t>(std::min<std::uint64_t>(element.count, fit + 1));
    const bool is_vertex = static_cast<int>(e) == c.plan.vertex_element;
    const bool is_face = static_cast<int>(e) == c.plan.face_element;
    if (is_vertex) {
      allocate_vertices(c, element, allocated, out.points);
      row.assign(element.properties.size(), 0.0);
    }
    if (is_face) out.triangles.reserve(allocated);
    const size_t index_property = static_cast<size_t>(c.plan.face_indices);
    text::Line record;
    for (std::uint64_t i = 0; i < element.count; ++i) {
      if (!lines.next(record))
        throw_bad_input(location(c.file, lines.number() + 1, element.name, as_signed(i)),
                        "the file ends after " + std::to_string(i) + " of the " + std::to_string(element.count) + " " +
                            element.name + " records the header declares; expected one record per line");
      const std::int64_t n = record.number;
      const std::string_view line = record.text;
      if (is_vertex) {
        if (i >= allocated)  // unreachable by the bound above; kept so a mistake there cannot write out of range
          throw_bad_input(location(c.file, n, "vertex", as_signed(i)), "more vertex records than the file can hold");
        walk_ascii_record(
            c, element, i, line, n, items, [&](size_t p, double v) { row[p] = v; }, ignore_list);
        store_vertex_row(c, row, element, static_cast<size_t>(i), out.points);
        clear_unusable_normal(out.points, static_cast<size_t>(i));
      } else if (is_face) {
        walk_ascii_record(c, element, i, line, n, items, ignore_scalar, [&](size_t p, std::span<const double> list) {
          if (p != index_property) return;
          if (list.size() < 3)
            throw_bad_input(location(c.file, n, "face", as_signed(i)),
                            "has " + std::to_string(list.size()) + " corners; expected at least 3");
          corners.resize(list.size());
          for (size_t k = 0; k < list.size(); ++k) {
            if (list[k] < 0 || list[k] >= static_cast<double>(c.plan.vertex_count))
              throw_bad_input(location(c.file, n, "face", as_signed(i)),
                              "corner " + std::to_string(k) + " has vertex index " +
                                  std::to_string(static_cast<std::int64_t>(list[k])) + "; " +
                                  index_range_text(c.plan.vertex_count));
            corners[k] = static_cast<std::uint32_t>(list[k]);
          }
          append_fan(corners, out.triangles);
        });
      } else {
        walk_ascii_record(c, element, i, line, n, items, ignore_scalar, ignore_list);
      }
    }
  }
  // Unlike binary padding, more text after the last record usually means a count is wrong.
  text::Line line;
  while (lines.next(line))
    if (!line.content.empty())
      throw_bad_input(location(c.file, line.number),
                      "unexpected data after the last element; expected the end of the file (are the element "
                      "counts in the header right?)");
}

}  // namespace

namespace {

// `frame`: the chunked reader's (chunk_frame.h); null for a whole file.
PlyData decode_ply(std::span<const std::byte> bytes, const std::string& source, ChunkFrame* frame) {
  const PlyHeader header = parse_header(bytes, source);
  const Plan plan = make_plan(header, source);
  std::vector<Vec3d> world;
  const Context context{bytes, source, header, plan, plan.wide_positions ? &world : nullptr};
  PlyData data;
  data.format = header.format;
  constexpr bool kNativeBig = std::endian::native == std::endian::big;
  switch (header.format) {
    case PlyFormat::ascii: decode_ascii(context, data); break;
    case PlyFormat::binary_little_endian:
      if constexpr (kNativeBig) decode_binary<true>(context, data);
      else decode_binary<false>(context, data);
      break;
    case PlyFormat::binary_big_endian:
      if constexpr (kNativeBig) decode_binary<false>(context, data);
      else decode_binary<true>(context, data);
      break;
  }
  finish_colors(plan.roles, data.points, source);
  if (plan.wide_positions) {
    if (frame != nullptr) {
      for (const Vec3d& w : world) frame->bounds.widen(w);
      data.points.origin = frame->origin;
    } else {
      data.points.origin = choose_origin(world);
    }
    data.points.positions = positions_relative_to(world, data.points.origin, source);
  }
  return data;
}

}  // namespace

PlyData read_ply_bytes(std::span<const std::byte> bytes, const std::string& source) {
  return decode_ply(bytes, source, nullptr);
}

PlyData read_ply(const std::string& path) {
  const FileView file(path);
  return read_ply_bytes(file.bytes(), path);
}

}  // namespace pointvis

// ---- for the chunked reader (ply_layout.h) -------------------------------------------------------
// Added for streaming (point_stream.cpp): the header parser and property roles above, exposed so
// that a file decoded in chunks holds exactly what read_ply reads. Nothing above changed for it.

namespace pointvis {

PlyData read_ply_bytes_in_frame(std::span<const std::byte> bytes, const std::string& source, ChunkFrame& frame) {
  return decode_ply(bytes, source, &frame);
}

PlyVertexLayout ply_vertex_layout(std::span<const std::byte> header_bytes, const std::string& source) {
  const PlyHeader header = parse_header(header_bytes, source);
  const Plan plan = make_plan(header, source);
  PlyVertexLayout layout;
  layout.format = header.format;
  layout.payload_offset = header.payload_offset;
  layout.payload_first_line = header.payload_first_line;
  for (int e = 0; e < plan.vertex_element; ++e) {
    const PlyElement& before = header.elements[static_cast<size_t>(e)];
    layout.records_before = before.count > std::numeric_limits<std::uint64_t>::max() - layout.records_before
                                ? std::numeric_limits<std::uint64_t>::max()
                                : layout.records_before + before.count;
    const std::uint64_t size = before.min_record_size();
    constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
    if (before.has_lists()) layout.fixed_before = false;
    else if (size > 0 && (before.count > kMax / size || layout.bytes_before > kMax - before.count * size))
      layout.bytes_before = kMax;  // more than any file holds: the reader reports it truncated
    else layout.bytes_before += before.count * size;
  }
  const PlyElement& vertex = header.elements[static_cast<size_t>(plan.vertex_element)];
  layout.vertex_count = vertex.count;
  layout.has_lists = vertex.has_lists();
  layout.record_size = vertex.min_record_size();
  layout.property_count = vertex.properties.size();
  std::vector<size_t> offsets(vertex.properties.size());
  for (size_t p = 0, at = 0; p < vertex.properties.size(); at += size_of(vertex.properties[p].type), ++p) {
    offsets[p] = at;
    layout.property_types.push_back(vertex.properties[p].type);
    layout.property_names.push_back(vertex.properties[p].name);
  }
  auto field = [&](int p) {
    const auto k = static_cast<size_t>(p);
    return PlyVertexLayout::Field{vertex.properties[k].type, offsets[k], k};
  };
  for (size_t a = 0; a < 3; ++a) layout.position[a] = field(plan.roles.position[a]);
  layout.has_normals = plan.roles.normal[0] >= 0;
  if (layout.has_normals)
    for (size_t a = 0; a < 3; ++a) layout.normal[a] = field(plan.roles.normal[a]);
  return layout;
}

}  // namespace pointvis
