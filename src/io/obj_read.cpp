// Wavefront OBJ meshes through tinyobjloader (format notes in include/pointvis/io.h).
//
// tinyobjloader is lenient where we must not be: a coordinate it cannot parse ("nan", "abc")
// silently becomes 0, "1e999" becomes infinity, face indices go through atoi (undefined on
// overflow) and out-of-range indices are only a warning. So a first pass over the text checks
// every `v`, `vn` and `f` line with line numbers, and tinyobjloader then parses only those lines,
// known to be well formed. Polygons are fan-triangulated here rather than by tinyobjloader, like
// PLY faces, and only after every index has been checked. Texture coordinates, groups, materials,
// lines, points, smoothing groups and tags are not read.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "text_scan.h"

namespace pointvis {
namespace {

// tinyobjloader stores a face's corner count in an unsigned char.
constexpr std::size_t kMaxFaceCorners = 255;


[[noreturn]] void fail_at_line(const std::string& path, std::int64_t line, const std::string& message) {
  throw_bad_input(text::at_line(path, line), message);
}

// tinyobjloader reads doubles; below 2^128 - 2^103 a double rounds to a finite float.
constexpr double kFloatRoundsToInfinity = 0x1.ffffffp127;

/// A finite number that fits a float; what tinyobjloader will then read from the same token.
double checked_real(std::string_view token, const std::string& what, const std::string& path, std::int64_t line) {
  const text::Parsed<double> v = text::parse_double(token);
  if (!v.ok() || !std::isfinite(v.value) || !(std::fabs(v.value) < kFloatRoundsToInfinity))
    fail_at_line(path, line, what + " is " + text::quoted(token) + "; expected a finite number");
  return v.value;
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`: non-zero integers that fit an int.
void check_face_corner(std::string_view corner, std::size_t index, const std::string& path, std::int64_t line) {
  std::size_t field = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = corner.find('/', start);
    const std::string_view part = corner.substr(start, slash == std::string_view::npos ? corner.size() - start
                                                                                          : slash - start);
    // Only the texture coordinate may be left out, as in `v//vn`.
    const bool may_be_empty = field == 1 && slash != std::string_view::npos;
    if (!(part.empty() && may_be_empty)) {
      const text::Parsed<int> value = text::parse_integer<int>(part);
      if (!value.ok() || value.value == 0)
        fail_at_line(path, line, "face corner " + std::to_string(index + 1) + " is " + text::quoted(corner) +
                                     "; expected v, v/vt, v//vn or v/vt/vn with non-zero integer indices");
    }
    if (slash == std::string_view::npos) break;
    start = slash + 1;
    if (++field > 2)
      fail_at_line(path, line, "face corner " + std::to_string(index + 1) + " is " + text::quoted(corner) +
                                   "; expected at most three indices v/vt/vn");
  }
}

/// What the first pass learned: the line of each face, in file order, for later messages, and
/// the text to hand to tinyobjloader: only the checked `v`, `vn` and `f` lines, every other line
/// left empty so that line numbers stay. tinyobjloader's parsers for what we do not use are not
/// safe on untrusted input (`t` tag lines allocate up to 3 x 8192 values each, `l`, `p` and `vw`
/// go through atoi and unchecked float-to-int casts), and materials would open other files.
struct ObjScan {
  std::vector<std::int64_t> face_lines;
  std::string checked_text;
};

// Every statement of the OBJ specification (Wavefront, appendix B1), read or not: a line starting
// with anything else is not OBJ, and a file of such lines is an error rather than an empty mesh.
bool is_obj_keyword(std::string_view k) {
  static constexpr std::string_view kKeywords[] = {
      "v",     "vt",    "vn",      "vp",      "f",         "l",         "p",       "g",      "o",       "s",
      "mg",    "usemtl", "mtllib", "deg",     "bmat",      "step",      "cstype",  "curv",   "curv2",   "surf",
      "parm",  "trim",  "hole",    "scrv",    "sp",        "end",       "con",     "lod",    "ctech",   "stech",
      "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj", "maplib", "usemap", "call", "csh", "vw", "t"};
  return std::find(std::begin(kKeywords), std::end(kKeywords), k) != std::end(kKeywords);
}

ObjScan scan_obj_text(std::string_view text, const std::string& path) {
  ObjScan scan;
  scan.checked_text.reserve(text.size());
  std::int64_t vertex_count = 0;
  std::vector<std::string_view> tokens;
  // Lines end at "\n", "\r\n" or a lone "\r", as tinyobjloader splits them.
  text::LineReader lines(text);
  text::Line line;
  while (lines.next(line)) {
    const std::int64_t line_number = line.number;
    text::split_blanks(line.text, tokens);
    const bool keep = !tokens.empty() && (tokens[0] == "v" || tokens[0] == "vn" || tokens[0] == "f");
    if (!tokens.empty() && tokens[0][0] != '#') {
      text::check_no_nul(line.text, path, line_number);
      if (!is_obj_keyword(tokens[0]))
        throw_bad_input(text::at_token(path, line, tokens[0]),
                        "unknown statement " + text::quoted(tokens[0]) +
                            "; expected an OBJ statement (v, vn, vt, f, g, o, usemtl, ...) or a '#' comment");
    }
    const std::span<const std::string_view> args = tokens.empty() ? std::span<const std::string_view>()
                                                                   : std::span(tokens).subspan(1);
    if (keep && tokens[0] == "v") {
      const std::string vertex = "vertex " + std::to_string(vertex_count + 1);
      if (args.size() != 3 && args.size() != 4 && args.size() != 6)
        fail_at_line(path, line_number, vertex + " has " + std::to_string(args.size()) +
                                            " numbers; expected x y z, x y z w, or x y z r g b");
      static constexpr const char* kNames[6] = {"x", "y", "z", "r", "g", "b"};
      for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string name = args.size() == 4 && i == 3 ? "w" : kNames[i];
        const double value = checked_real(args[i], vertex + " " + name, path, line_number);
        if (i >= 3 && args.size() == 6 && !(value >= 0 && value <= 1))
          fail_at_line(path, line_number, vertex + " colour " + name + " is " + text::quoted(args[i]) +
                                              "; expected a number in [0, 1]");
      }
      ++vertex_count;
    } else if (keep && tokens[0] == "vn") {
      if (args.size() != 3)
        fail_at_line(path, line_number, "normal has " + std::to_string(args.size()) + " numbers; expected vn nx ny nz");
      static constexpr const char* kNames[3] = {"nx", "ny", "nz"};
      for (std::size_t i = 0; i < 3; ++i) checked_real(args[i], std::string("normal ") + kNames[i], path, line_number);
    } else if (keep) {  // f
      if (args.size() < 3)
        fail_at_line(path, line_number, "face has " + std::to_string(args.size()) + " corners; expected at least 3");
      if (args.size() > kMaxFaceCorners)
        fail_at_line(path, line_number, "face has " + std::to_string(args.size()) + " corners; at most " +
                                            std::to_string(kMaxFaceCorners) + " are supported");
      for (std::size_t i = 0; i < args.size(); ++i) check_face_corner(args[i], i, path, line_number);
      scan.face_lines.push_back(line_number);
    }
    if (keep) scan.checked_text.append(line.content);
    scan.checked_text += '\n';
  }
  return scan;
}

bool fits_float(Vec3d v) {
  return std::fabs(v.x) < kFloatRoundsToInfinity && std::fabs(v.y) < kFloatRoundsToInfinity &&
         std::fabs(v.z) < kFloatRoundsToInfinity;
}

std::uint8_t channel_from_unit(double c) {
  return static_cast<std::uint8_t>(std::lround(std::fmin(std::fmax(c, 0.0), 1.0) * 255.0));
}

}  // namespace

Mesh read_obj(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_obj_bytes(bytes, path);
}

Mesh read_obj_bytes(std::span<const std::byte> bytes, const std::string& path) {
  ObjScan scan = scan_obj_text(text::as_text(bytes), path);

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warning;
  std::string error;
  std::istringstream stream(std::move(scan.checked_text));
  const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warning, &error, &stream, nullptr,
                                   /*triangulate=*/false, /*default_vcols_fallback=*/false);
  if (!ok) {
    while (!error.empty() && (error.back() == '\n' || error.back() == '.')) error.pop_back();
    ErrorLocation where;
    where.file = path;
    throw_bad_input(where, "tinyobjloader: " + (error.empty() ? std::string("cannot parse the file") : error));
  }

  const std::size_t vertex_count = attrib.vertices.size() / 3;
  const std::size_t normal_count = attrib.normals.size() / 3;
  Mesh mesh;
  mesh.positions.reserve(vertex_count);
  for (std::size_t i = 0; i < vertex_count; ++i) {
    const Vec3d p{attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]};
    // The first pass checked the text; this guards the cast against tinyobjloader rounding a
    // value at the very edge of the float range differently.
    if (!fits_float(p)) {
      ErrorLocation where;
      where.file = path;
      where.element = static_cast<std::int64_t>(i);
      where.element_name = "vertex";
      throw_bad_input(where, "position is not finite as a float; expected finite coordinates");
    }
    mesh.positions.push_back(to_float(p));
  }
  // tinyobjloader keeps colours only when every vertex line had them.
  if (attrib.colors.size() == attrib.vertices.size() && vertex_count > 0) {
    mesh.colors.reserve(vertex_count);
    for (std::size_t i = 0; i < vertex_count; ++i)
      mesh.colors.push_back({channel_from_unit(attrib.colors[3 * i]), channel_from_unit(attrib.colors[3 * i + 1]),
                             channel_from_unit(attrib.colors[3 * i + 2])});
  }

  // Normals per vertex only when every vertex gets exactly one consistent normal; face-varying
  // normals (a cube's sharp corners) do not fit one-per-vertex and are left to the caller.
  constexpr int kNoNormal = -1;
  std::vector<int> normal_of_vertex(vertex_count, kNoNormal);
  bool normals_per_vertex = normal_count > 0;
  auto same_normal = [&](int a, int b) {
    for (int k = 0; k < 3; ++k)
      if (attrib.normals[3 * static_cast<std::size_t>(a) + static_cast<std::size_t>(k)] !=
          attrib.normals[3 * static_cast<std::size_t>(b) + static_cast<std::size_t>(k)])
        return false;
    return true;
  };

  std::size_t face = 0;
  for (const tinyobj::shape_t& shape : shapes) {
    std::size_t offset = 0;
    for (const unsigned char corners : shape.mesh.num_face_vertices) {
      ErrorLocation where;
      where.file = path;
      where.element = static_cast<std::int64_t>(face);
      where.element_name = "face";
      if (face < scan.face_lines.size()) where.line = scan.face_lines[face];
      if (offset + corners > shape.mesh.indices.size())
        throw_bad_input(where, "tinyobjloader returned fewer face indices than corners");
      for (std::size_t k = 0; k < corners; ++k) {
        const tinyobj::index_t& index = shape.mesh.indices[offset + k];
        if (index.vertex_index < 0 || static_cast<std::size_t>(index.vertex_index) >= vertex_count)
          throw_bad_input(where, "corner " + std::to_string(k + 1) + " refers to vertex " +
                                     std::to_string(static_cast<std::int64_t>(index.vertex_index) + 1) +
                                     "; expected 1.." + std::to_string(vertex_count));
        if (index.normal_index != kNoNormal && (index.normal_index < 0 ||
                                                static_cast<std::size_t>(index.normal_index) >= normal_count))
          throw_bad_input(where, "corner " + std::to_string(k + 1) + " refers to normal " +
                                     std::to_string(static_cast<std::int64_t>(index.normal_index) + 1) +
                                     "; expected 1.." + std::to_string(normal_count));
        if (!normals_per_vertex) continue;
        int& assigned = normal_of_vertex[static_cast<std::size_t>(index.vertex_index)];
        if (index.normal_index == kNoNormal)
          normals_per_vertex = false;
        else if (assigned == kNoNormal)
          assigned = index.normal_index;
        else if (assigned != index.normal_index && !same_normal(assigned, index.normal_index))
          normals_per_vertex = false;
      }
      const auto corner_vertex = [&](std::size_t k) {
        return static_cast<std::uint32_t>(shape.mesh.indices[offset + k].vertex_index);
      };
      for (std::size_t k = 1; k + 1 < corners; ++k)
        mesh.triangles.push_back({corner_vertex(0), corner_vertex(k), corner_vertex(k + 1)});
      offset += corners;
      ++face;
    }
  }

  if (normals_per_vertex) {
    mesh.normals.reserve(vertex_count);
    for (std::size_t i = 0; i < vertex_count && normals_per_vertex; ++i) {
      // A vertex on no face has no normal; a zero-length one is no direction.
      if (normal_of_vertex[i] == kNoNormal) {
        normals_per_vertex = false;
        break;
      }
      const std::size_t n = 3 * static_cast<std::size_t>(normal_of_vertex[i]);
      const Vec3d wide{attrib.normals[n], attrib.normals[n + 1], attrib.normals[n + 2]};
      const Vec3f normal = fits_float(wide) ? to_float(wide) : Vec3f{};
      if (normal.x == 0 && normal.y == 0 && normal.z == 0) normals_per_vertex = false;
      mesh.normals.push_back(normal);
    }
    if (!normals_per_vertex) mesh.normals.clear();
  }
  return mesh;
}

}  // namespace pointvis
