// PLY writer (include/pointvis/io.h). The whole file is built in memory and handed to
// write_file_atomic, so a failure never leaves a partial file (STYLE.md habit 11).
//
// Binary records are filled column by column (the layout is fixed), ascii records line by line
// with std::to_chars, whose shortest representation reads back to the identical value.
#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/point_cloud.h"

namespace pointvis {
namespace {

using std::size_t;

constexpr size_t size_of(ScalarType t) {
  switch (t) {
    case ScalarType::int8:
    case ScalarType::uint8: return 1;
    case ScalarType::int16:
    case ScalarType::uint16: return 2;
    case ScalarType::int32:
    case ScalarType::uint32:
    case ScalarType::float32: return 4;
    case ScalarType::float64: return 8;
  }
  return 0;
}

// The original PLY names: every reader knows them.
const char* ply_type_name(ScalarType t) {
  switch (t) {
    case ScalarType::int8: return "char";
    case ScalarType::uint8: return "uchar";
    case ScalarType::int16: return "short";
    case ScalarType::uint16: return "ushort";
    case ScalarType::int32: return "int";
    case ScalarType::uint32: return "uint";
    case ScalarType::float32: return "float";
    case ScalarType::float64: return "double";
  }
  return "?";
}

template <class F>
decltype(auto) with_type(ScalarType t, F&& f) {
  switch (t) {
    case ScalarType::int8: return f.template operator()<std::int8_t>();
    case ScalarType::uint8: return f.template operator()<std::uint8_t>();
    case ScalarType::int16: return f.template operator()<std::int16_t>();
    case ScalarType::uint16: return f.template operator()<std::uint16_t>();
    case ScalarType::int32: return f.template operator()<std::int32_t>();
    case ScalarType::uint32: return f.template operator()<std::uint32_t>();
    case ScalarType::float32: return f.template operator()<float>();
    case ScalarType::float64: break;
  }
  return f.template operator()<double>();
}

template <size_t N>
struct UnsignedOfSize;
template <>
struct UnsignedOfSize<1> {
  using type = std::uint8_t;
};
template <>
struct UnsignedOfSize<2> {
  using type = std::uint16_t;
};
template <>
struct UnsignedOfSize<4> {
  using type = std::uint32_t;
};
template <>
struct UnsignedOfSize<8> {
  using type = std::uint64_t;
};

template <class T, bool kSwap>
void store(std::byte* p, T value) {
  using U = typename UnsignedOfSize<sizeof(T)>::type;
  U bits = std::bit_cast<U>(value);
  if constexpr (kSwap && sizeof(U) == 2) bits = __builtin_bswap16(bits);
  if constexpr (kSwap && sizeof(U) == 4) bits = __builtin_bswap32(bits);
  if constexpr (kSwap && sizeof(U) == 8) bits = __builtin_bswap64(bits);
  std::memcpy(p, &bits, sizeof bits);
}

// What the vertex element is made of; mesh and cloud writers share it.
struct VertexArrays {
  std::span<const Vec3f> positions;
  std::span<const Vec3f> normals;
  std::span<const Rgb8> colors;
  std::span<const ScalarAttribute> extra;
  std::span<const std::uint8_t> visible;
};

// Names the reader gives a meaning to: an extra attribute under one of them would not read back
// as itself.
bool is_reserved_name(std::string_view name) {
  static constexpr std::string_view kReserved[] = {"x",
                                                   "y",
                                                   "z",
                                                   "nx",
                                                   "ny",
                                                   "nz",
                                                   "red",
                                                   "green",
                                                   "blue",
                                                   "alpha",
                                                   "diffuse_red",
                                                   "diffuse_green",
                                                   "diffuse_blue",
                                                   "diffuse_alpha"};
  return std::find(std::begin(kReserved), std::end(kReserved), name) != std::end(kReserved);
}

bool is_valid_name(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u > 0x20 && u < 0x7F;
  });
}

void check_extra_values(const ScalarAttribute& attribute) {
  with_type(attribute.type, [&]<class T>() {
    for (size_t i = 0; i < attribute.values.size(); ++i) {
      const double v = attribute.values[i];
      bool representable = true;
      if constexpr (std::is_integral_v<T>) {
        representable = v == std::trunc(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
                        v <= static_cast<double>(std::numeric_limits<T>::max());
      } else if constexpr (std::is_same_v<T, float>) {
        representable = !std::isfinite(v) || std::fabs(v) <= static_cast<double>(FLT_MAX);
      }
      if (!representable)
        throw_bad_argument("extra attribute '" + attribute.name + "' value " + std::to_string(v) + " at point " +
                           std::to_string(i) + " cannot be stored as " + ply_type_name(attribute.type) +
                           "; expected a value of that type");
    }
  });
}

void check_vertex_arrays(const VertexArrays& v) {
  const size_t n = v.positions.size();
  auto mismatch = [&](const char* what, size_t count) {
    throw_bad_argument(std::to_string(count) + " " + what + " for " + std::to_string(n) +
                       " points; expected one per point or none");
  };
  if (!v.normals.empty() && v.normals.size() != n) mismatch("normals", v.normals.size());
  if (!v.colors.empty() && v.colors.size() != n) mismatch("colors", v.colors.size());
  if (!v.visible.empty() && v.visible.size() != n) mismatch("visible flags", v.visible.size());
  const auto named = [&](std::string_view name) {
    return std::count_if(v.extra.begin(), v.extra.end(), [&](const ScalarAttribute& a) { return a.name == name; });
  };
  for (const ScalarAttribute& a : v.extra) {
    if (a.values.size() != n)
      throw_bad_argument("extra attribute '" + a.name + "' has " + std::to_string(a.values.size()) + " values for " +
                         std::to_string(n) + " points; expected one per point");
    if (!is_valid_name(a.name))
      throw_bad_argument("extra attribute name '" + a.name +
                         "' is not a PLY property name; expected printable "
                         "characters without spaces");
    if (is_reserved_name(a.name) || (a.name == "visible" && !v.visible.empty()))
      throw_bad_argument("extra attribute name '" + a.name + "' is reserved for a standard property");
    if (named(a.name) > 1) throw_bad_argument("two extra attributes are named '" + a.name + "'; expected unique names");
    check_extra_values(a);
  }
  // r, g, b together would read back as colours.
  if (named("r") > 0 && named("g") > 0 && named("b") > 0)
    throw_bad_argument("extra attributes 'r', 'g', 'b' together would read back as colors; rename one");
}

std::string header_text(const PlyWriteOptions& options, const VertexArrays& v, size_t face_count, bool with_faces) {
  std::string h = "ply\nformat ";
  h += options.format == PlyFormat::ascii                  ? "ascii"
       : options.format == PlyFormat::binary_little_endian ? "binary_little_endian"
                                                           : "binary_big_endian";
  h += " 1.0\n";
  // One comment line per line of the comment: a newline inside it would end the header line.
  std::string_view comment = options.comment;
  while (!comment.empty()) {
    const size_t end = std::min(comment.find('\n'), comment.size());
    std::string_view line = comment.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    h += "comment ";
    h += line;
    h += '\n';
    comment.remove_prefix(std::min(end + 1, comment.size()));
  }
  h += "element vertex " + std::to_string(v.positions.size()) + "\n";
  h += "property float x\nproperty float y\nproperty float z\n";
  if (!v.normals.empty()) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (!v.colors.empty()) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const ScalarAttribute& a : v.extra) h += std::string("property ") + ply_type_name(a.type) + " " + a.name + "\n";
  if (!v.visible.empty()) h += "property uchar visible\n";
  if (with_faces) {
    h += "element face " + std::to_string(face_count) + "\n";
    h += "property list uchar int vertex_indices\n";
  }
  h += "end_header\n";
  return h;
}

size_t vertex_record_size(const VertexArrays& v) {
  size_t bytes = 3 * sizeof(float);
  if (!v.normals.empty()) bytes += 3 * sizeof(float);
  if (!v.colors.empty()) bytes += 3;
  for (const ScalarAttribute& a : v.extra) bytes += size_of(a.type);
  if (!v.visible.empty()) bytes += 1;
  return bytes;
}

template <bool kSwap>
void fill_vec3_column(std::byte* first, size_t stride, std::span<const Vec3f> values) {
  if constexpr (!kSwap) {
    for (size_t i = 0; i < values.size(); ++i) std::memcpy(first + i * stride, &values[i], sizeof(Vec3f));
  } else {
    for (size_t i = 0; i < values.size(); ++i) {
      std::byte* at = first + i * stride;
      store<float, true>(at, values[i].x);
      store<float, true>(at + 4, values[i].y);
      store<float, true>(at + 8, values[i].z);
    }
  }
}

template <bool kSwap>
void fill_binary(std::byte* base, const VertexArrays& v, std::span<const std::array<std::uint32_t, 3>> triangles) {
  const size_t n = v.positions.size();
  const size_t stride = vertex_record_size(v);
  size_t at = 0;
  if (!kSwap && stride == sizeof(Vec3f)) {
    if (n > 0) std::memcpy(base, v.positions.data(), n * sizeof(Vec3f));
  } else {
    fill_vec3_column<kSwap>(base, stride, v.positions);
  }
  at += sizeof(Vec3f);
  if (!v.normals.empty()) {
    fill_vec3_column<kSwap>(base + at, stride, v.normals);
    at += sizeof(Vec3f);
  }
  if (!v.colors.empty()) {
    for (size_t i = 0; i < n; ++i) std::memcpy(base + at + i * stride, &v.colors[i], sizeof(Rgb8));
    at += sizeof(Rgb8);
  }
  for (const ScalarAttribute& a : v.extra) {
    with_type(a.type, [&]<class T>() {
      for (size_t i = 0; i < n; ++i) store<T, kSwap>(base + at + i * stride, static_cast<T>(a.values[i]));
    });
    at += size_of(a.type);
  }
  if (!v.visible.empty()) {
    for (size_t i = 0; i < n; ++i) base[at + i * stride] = static_cast<std::byte>(v.visible[i]);
    at += 1;
  }
  std::byte* face = base + n * stride;
  for (const auto& t : triangles) {
    face[0] = std::byte{3};
    for (size_t k = 0; k < 3; ++k) store<std::int32_t, kSwap>(face + 1 + 4 * k, static_cast<std::int32_t>(t[k]));
    face += 1 + 3 * sizeof(std::int32_t);
  }
}

template <class T>
void append_number(std::string& out, T value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

void append_ascii(std::string& out, const VertexArrays& v, std::span<const std::array<std::uint32_t, 3>> triangles) {
  const size_t n = v.positions.size();
  auto append_vec3 = [&](Vec3f p) {
    append_number(out, p.x);
    out += ' ';
    append_number(out, p.y);
    out += ' ';
    append_number(out, p.z);
  };
  for (size_t i = 0; i < n; ++i) {
    append_vec3(v.positions[i]);
    if (!v.normals.empty()) {
      out += ' ';
      append_vec3(v.normals[i]);
    }
    if (!v.colors.empty()) {
      for (std::uint8_t channel : {v.colors[i].r, v.colors[i].g, v.colors[i].b}) {
        out += ' ';
        append_number(out, static_cast<unsigned>(channel));
      }
    }
    for (const ScalarAttribute& a : v.extra) {
      out += ' ';
      const double value = a.values[i];
      if (a.type == ScalarType::float64) append_number(out, value);
      else if (a.type == ScalarType::float32) append_number(out, static_cast<float>(value));
      else append_number(out, static_cast<std::int64_t>(value));
    }
    if (!v.visible.empty()) {
      out += ' ';
      append_number(out, static_cast<unsigned>(v.visible[i]));
    }
    out += '\n';
  }
  for (const auto& t : triangles) {
    out += '3';
    for (std::uint32_t index : t) {
      out += ' ';
      append_number(out, index);
    }
    out += '\n';
  }
}

void write_vertices_and_faces(const std::string& path, const VertexArrays& v,
                              std::span<const std::array<std::uint32_t, 3>> triangles, bool with_faces,
                              const PlyWriteOptions& options) {
  check_vertex_arrays(v);
  const std::string header = header_text(options, v, triangles.size(), with_faces);
  if (options.format == PlyFormat::ascii) {
    std::string text = header;
    text.reserve(header.size() + v.positions.size() * 48 + triangles.size() * 24);
    append_ascii(text, v, triangles);
    write_file_atomic(path, text);
    return;
  }
  const size_t face_record = 1 + 3 * sizeof(std::int32_t);
  std::vector<std::byte> bytes(header.size() + v.positions.size() * vertex_record_size(v) +
                               triangles.size() * face_record);
  std::memcpy(bytes.data(), header.data(), header.size());
  const bool swap = (options.format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big);
  if (swap) fill_binary<true>(bytes.data() + header.size(), v, triangles);
  else fill_binary<false>(bytes.data() + header.size(), v, triangles);
  write_file_atomic(path, bytes);
}

}  // namespace

void write_ply(const std::string& path, const PointCloud& cloud, const PlyWriteOptions& options) {
  const VertexArrays v{cloud.positions, cloud.normals, cloud.colors, cloud.extra, options.visible};
  write_vertices_and_faces(path, v, {}, false, options);
}

void write_ply_mesh(const std::string& path, const Mesh& mesh, const PlyWriteOptions& options) {
  const size_t n = mesh.positions.size();
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    for (std::uint32_t index : mesh.triangles[f])
      if (index >= n || index > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max()))
        throw_bad_argument("triangle " + std::to_string(f) + " has vertex index " + std::to_string(index) +
                           "; expected an index below the vertex count " + std::to_string(n));
  const VertexArrays v{mesh.positions, mesh.normals, mesh.colors, {}, options.visible};
  write_vertices_and_faces(path, v, mesh.triangles, true, options);
}

}  // namespace pointvis
