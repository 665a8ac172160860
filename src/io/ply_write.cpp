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

#include "core/huge_array.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "binary_types.h"
#include "ply_layout.h"
#include "pointvis/point_cloud.h"
#include "text_scan.h"
#include "write_checks.h"

namespace pointvis {
namespace {

using std::size_t;

using binary::size_of;
using binary::store;
using binary::with_type;

// What the vertex element is made of; mesh and cloud writers share it.
struct VertexArrays {
  std::span<const Vec3f> positions;
  Vec3d origin;  ///< non-zero: positions are written as world coordinates origin + position, in double
  std::span<const Vec3f> normals;
  std::span<const Rgb8> colors;
  std::span<const ScalarAttribute> extra;
  std::span<const std::uint8_t> visible;
};

// World coordinates in double (PointCloud::origin): a float cannot hold them.
bool wide(const VertexArrays& v) { return !(v.origin == Vec3d{}); }

// Names the reader gives a meaning to: an extra attribute under one of them would not read back
// as itself.
constexpr std::string_view kReserved[] = {"x",   "y",     "z",     "nx",          "ny",            "nz",
                                          "red", "green", "blue",  "alpha",       "diffuse_red",   "diffuse_green",
                                          "diffuse_blue",  "diffuse_alpha"};

void check_vertex_arrays(const VertexArrays& v) {
  const size_t n = v.positions.size();
  write_checks::check_lengths(n, v.normals.size(), v.colors.size());
  if (!v.visible.empty() && v.visible.size() != n)
    throw_bad_argument(std::to_string(v.visible.size()) + " visible flags for " + std::to_string(n) +
                       " points; expected one per point or none");
  std::vector<std::string_view> reserved(std::begin(kReserved), std::end(kReserved));
  if (!v.visible.empty()) reserved.push_back("visible");
  write_checks::check_extras(v.extra, n, {"a PLY property name", reserved});
}

std::string header_text(const PlyWriteOptions& options, const VertexArrays& v, size_t face_count, bool with_faces) {
  std::string h = ply_header_start(options.format);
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
  h += wide(v) ? "property double x\nproperty double y\nproperty double z\n"
                : "property float x\nproperty float y\nproperty float z\n";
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
  size_t bytes = wide(v) ? 3 * sizeof(double) : 3 * sizeof(float);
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
  if (wide(v)) {
    for (size_t i = 0; i < n; ++i) {
      const Vec3d world = v.origin + to_double(v.positions[i]);
      store<double, kSwap>(base + i * stride, world.x);
      store<double, kSwap>(base + i * stride + 8, world.y);
      store<double, kSwap>(base + i * stride + 16, world.z);
    }
    at += 3 * sizeof(double);
  } else {
    if (!kSwap && stride == sizeof(Vec3f)) {
      if (n > 0) std::memcpy(base, v.positions.data(), n * sizeof(Vec3f));
    } else {
      fill_vec3_column<kSwap>(base, stride, v.positions);
    }
    at += sizeof(Vec3f);
  }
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

using text::append_number;


void append_ascii(std::string& out, const VertexArrays& v, std::span<const std::array<std::uint32_t, 3>> triangles) {
  const size_t n = v.positions.size();
  auto append_vec3 = [&](Vec3f p) { text::append_triple(out, p.x, p.y, p.z); };
  for (size_t i = 0; i < n; ++i) {
    if (wide(v)) {
      const Vec3d world = v.origin + to_double(v.positions[i]);
      text::append_triple(out, world.x, world.y, world.z);
    } else {
      append_vec3(v.positions[i]);
    }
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
  // fill_binary writes every byte after the header, so the buffer is not cleared first; and a
  // HugeArray, as a fresh 25 MB vector (a million points with normals) cost more in page faults
  // than filling it (core/huge_array.h).
  detail::HugeArray<std::byte> bytes;
  bytes.resize_for_overwrite(header.size() + v.positions.size() * vertex_record_size(v) + triangles.size() * face_record);
  std::memcpy(bytes.data(), header.data(), header.size());
  const bool swap = (options.format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big);
  if (swap) fill_binary<true>(bytes.data() + header.size(), v, triangles);
  else fill_binary<false>(bytes.data() + header.size(), v, triangles);
  write_file_atomic(path, std::span<const std::byte>(bytes.data(), bytes.size()));
}

}  // namespace

void write_ply(const std::string& path, const PointCloud& cloud, const PlyWriteOptions& options) {
  const VertexArrays v{cloud.positions, cloud.origin, cloud.normals, cloud.colors, cloud.extra, options.visible};
  write_vertices_and_faces(path, v, {}, false, options);
}

void write_ply_mesh(const std::string& path, const Mesh& mesh, const PlyWriteOptions& options) {
  const size_t n = mesh.positions.size();
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    for (std::uint32_t index : mesh.triangles[f])
      if (index >= n || index > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max()))
        throw_bad_argument("triangle " + std::to_string(f) + " has vertex index " + std::to_string(index) +
                           "; expected an index below the vertex count " + std::to_string(n));
  const VertexArrays v{mesh.positions, {}, mesh.normals, mesh.colors, {}, options.visible};
  write_vertices_and_faces(path, v, mesh.triangles, true, options);
}

}  // namespace pointvis
