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

namespace pointvis {
namespace {

using std::size_t;

struct PcdType {
  char type;
  size_t size;
};

PcdType pcd_type(ScalarType t) {
  switch (t) {
    case ScalarType::int8: return {'I', 1};
    case ScalarType::uint8: return {'U', 1};
    case ScalarType::int16: return {'I', 2};
    case ScalarType::uint16: return {'U', 2};
    case ScalarType::int32: return {'I', 4};
    case ScalarType::uint32: return {'U', 4};
    case ScalarType::float32: return {'F', 4};
    case ScalarType::float64: return {'F', 8};
  }
  return {'F', 8};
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

template <class T>
void append_le(std::vector<std::byte>& out, T value) {
  auto raw = std::bit_cast<std::array<std::byte, sizeof(T)>>(value);
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  out.insert(out.end(), raw.begin(), raw.end());
}

template <class T>
void append_text(std::string& out, T value) {
  char buffer[64];
  // Shortest form that reads back as the same value (floats), or the integer.
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

bool is_reserved(std::string_view name) {
  static constexpr std::string_view kReserved[] = {"x", "y", "z", "normal_x", "normal_y", "normal_z", "rgb", "rgba", "_"};
  return std::find(std::begin(kReserved), std::end(kReserved), name) != std::end(kReserved);
}

void check_cloud(const PointCloud& cloud) {
  const size_t n = cloud.size();
  if (!cloud.normals.empty() && cloud.normals.size() != n)
    throw_bad_argument(std::to_string(cloud.normals.size()) + " normals for " + std::to_string(n) +
                       " points; expected one per point or none");
  if (!cloud.colors.empty() && cloud.colors.size() != n)
    throw_bad_argument(std::to_string(cloud.colors.size()) + " colors for " + std::to_string(n) +
                       " points; expected one per point or none");
  for (size_t i = 0; i < n; ++i)
    if (!is_finite(cloud.positions[i]))
      throw_bad_argument("point " + std::to_string(i) + " has a coordinate that is not finite; expected finite positions");
  for (size_t k = 0; k < cloud.extra.size(); ++k) {
    const ScalarAttribute& a = cloud.extra[k];
    if (a.values.size() != n)
      throw_bad_argument("extra attribute '" + a.name + "' has " + std::to_string(a.values.size()) + " values for " +
                         std::to_string(n) + " points; expected one per point");
    const bool printable = !a.name.empty() && std::all_of(a.name.begin(), a.name.end(), [](char c) {
      return static_cast<unsigned char>(c) > 0x20 && static_cast<unsigned char>(c) < 0x7F;
    });
    if (!printable)
      throw_bad_argument("extra attribute name '" + a.name + "' is not a PCD field name; expected printable characters "
                         "without spaces");
    if (is_reserved(a.name)) throw_bad_argument("extra attribute name '" + a.name + "' is reserved for a standard field");
    for (size_t j = 0; j < k; ++j)
      if (cloud.extra[j].name == a.name)
        throw_bad_argument("two extra attributes are named '" + a.name + "'; expected unique names");
    with_type(a.type, [&]<class T>() {
      for (size_t i = 0; i < n; ++i) {
        const double v = a.values[i];
        bool fits = true;
        if constexpr (std::is_integral_v<T>)
          fits = v == std::trunc(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
                 v <= static_cast<double>(std::numeric_limits<T>::max());
        else if constexpr (std::is_same_v<T, float>)
          fits = !std::isfinite(v) || std::fabs(v) <= static_cast<double>(FLT_MAX);
        if (!fits)
          throw_bad_argument("extra attribute '" + a.name + "' value " + std::to_string(v) + " at point " +
                             std::to_string(i) + " does not fit its type; expected a representable value");
      }
    });
  }
}

std::uint32_t packed_rgb(Rgb8 c) {
  return (static_cast<std::uint32_t>(c.r) << 16) | (static_cast<std::uint32_t>(c.g) << 8) | c.b;
}

}  // namespace

void write_pcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding) {
  check_cloud(cloud);
  const size_t n = cloud.size();
  std::string fields = "x y z", sizes = "4 4 4", types = "F F F", counts = "1 1 1";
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
      const Vec3f p = cloud.positions[i];
      append_text(out, p.x);
      out += ' ';
      append_text(out, p.y);
      out += ' ';
      append_text(out, p.z);
      if (cloud.has_normals()) {
        const Vec3f nrm = cloud.normals[i];
        for (float v : {nrm.x, nrm.y, nrm.z}) {
          out += ' ';
          append_text(out, v);
        }
      }
      if (cloud.has_colors()) {
        out += ' ';
        append_text(out, packed_rgb(cloud.colors[i]));
      }
      for (const ScalarAttribute& a : cloud.extra) {
        out += ' ';
        with_type(a.type, [&]<class T>() { append_text(out, static_cast<T>(a.values[i])); });
      }
      out += '\n';
    }
    write_file_atomic(path, out);
    return;
  }

  std::vector<std::byte> out(reinterpret_cast<const std::byte*>(header.data()),
                             reinterpret_cast<const std::byte*>(header.data()) + header.size());
  for (size_t i = 0; i < n; ++i) {
    const Vec3f p = cloud.positions[i];
    append_le(out, p.x);
    append_le(out, p.y);
    append_le(out, p.z);
    if (cloud.has_normals()) {
      append_le(out, cloud.normals[i].x);
      append_le(out, cloud.normals[i].y);
      append_le(out, cloud.normals[i].z);
    }
    if (cloud.has_colors()) append_le(out, packed_rgb(cloud.colors[i]));
    for (const ScalarAttribute& a : cloud.extra)
      with_type(a.type, [&]<class T>() { append_le(out, static_cast<T>(a.values[i])); });
  }
  write_file_atomic(path, out);
}

}  // namespace pointvis
