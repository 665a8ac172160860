// PCD writer (include/pointvis/scan_io.h): v0.7, unorganized (HEIGHT 1), ascii or binary.
// Colours follow PCL's PointXYZRGB: field "rgb" of TYPE F whose 4 bytes are 0x00RRGGBB; in ascii
// the packed value is written as an integer, as recent PCL does.
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "binary_types.h"
#include "text_scan.h"
#include "write_checks.h"

namespace pointvis {
namespace {

using std::size_t;

struct PcdType {
  char type;
  size_t size;
};

// TYPE and SIZE as PCD spells them.
PcdType pcd_type(ScalarType t) {
  const binary::Type type = binary::type_of(t);
  return {binary::is_float(type) ? 'F' : binary::is_signed_integer(type) ? 'I' : 'U', binary::size_of(type)};
}


// Names read_pcd gives a meaning to (in any case): an extra under one of them would not read back
// as itself.
constexpr std::string_view kReserved[] = {"x", "y", "z", "normal_x", "normal_y", "normal_z", "rgb", "rgba",
                                          "red", "green", "blue", "_"};

void check_cloud(const PointCloud& cloud) {
  write_checks::check_lengths(cloud.size(), cloud.normals.size(), cloud.colors.size());
  write_checks::check_extras(cloud.extra, cloud.size(), {"a PCD field name", kReserved, true});
}

std::uint32_t packed_rgb(Rgb8 c) {
  return (static_cast<std::uint32_t>(c.r) << 16) | (static_cast<std::uint32_t>(c.g) << 8) | c.b;
}

}  // namespace

void write_pcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding) {
  check_cloud(cloud);
  const size_t n = cloud.size();
  // World coordinates (PointCloud::origin) need doubles: F 8, which read_pcd reads back with the
  // same origin; otherwise floats, as PCL writes them. NaN positions are written as they are.
  const bool wide = !(cloud.origin == Vec3d{});
  std::string fields = "x y z", sizes = wide ? "8 8 8" : "4 4 4", types = "F F F", counts = "1 1 1";
  if (cloud.has_normals()) {
    fields += " normal_x normal_y normal_z";
    sizes += " 4 4 4";
    types += " F F F";
    counts += " 1 1 1";
  }
  if (cloud.has_colors()) {
    fields += " rgb";
    sizes += " 4";
    types += " F";
    counts += " 1";
  }
  for (const ScalarAttribute& a : cloud.extra) {
    const PcdType t = pcd_type(a.type);
    fields.append(" ").append(a.name);
    sizes.append(" ").append(std::to_string(t.size));
    types.append(" ").push_back(t.type);
    counts.append(" 1");
  }
  std::string header = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes +
                       "\nTYPE " + types + "\nCOUNT " + counts + "\nWIDTH " + std::to_string(n) +
                       "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA " +
                       (encoding == PcdEncoding::binary ? "binary" : "ascii") + "\n";

  if (encoding == PcdEncoding::ascii) {
    std::string out = std::move(header);
    out.reserve(out.size() + n * 40);
    for (size_t i = 0; i < n; ++i) {
      text::append_position(out, cloud, i);
      if (cloud.has_normals()) {
        const Vec3f nrm = cloud.normals[i];
        out += ' ';
        text::append_triple(out, nrm.x, nrm.y, nrm.z);
      }
      if (cloud.has_colors()) {
        out += ' ';
        text::append_number(out, packed_rgb(cloud.colors[i]));
      }
      for (const ScalarAttribute& a : cloud.extra) {
        out += ' ';
        binary::with_type(a.type, [&]<class T>() { text::append_number(out, static_cast<T>(a.values[i])); });
      }
      out += '\n';
    }
    write_file_atomic(path, out);
    return;
  }

  std::vector<std::byte> out(reinterpret_cast<const std::byte*>(header.data()),
                             reinterpret_cast<const std::byte*>(header.data()) + header.size());
  for (size_t i = 0; i < n; ++i) {
    if (wide) {
      const Vec3d p = cloud.origin + to_double(cloud.positions[i]);
      binary::append_le(out, p.x);
      binary::append_le(out, p.y);
      binary::append_le(out, p.z);
    } else {
      const Vec3f p = cloud.positions[i];
      binary::append_le(out, p.x);
      binary::append_le(out, p.y);
      binary::append_le(out, p.z);
    }
    if (cloud.has_normals()) {
      binary::append_le(out, cloud.normals[i].x);
      binary::append_le(out, cloud.normals[i].y);
      binary::append_le(out, cloud.normals[i].z);
    }
    if (cloud.has_colors()) binary::append_le(out, packed_rgb(cloud.colors[i]));
    for (const ScalarAttribute& a : cloud.extra)
      binary::with_type(a.type, [&]<class T>() { binary::append_le(out, static_cast<T>(a.values[i])); });
  }
  write_file_atomic(path, out);
}

}  // namespace pointvis
