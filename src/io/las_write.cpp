// LAS writer (include/pointvis/scan_io.h): LAS 1.2-1.4, point formats 0-3 and 6-8, no VLRs.
// Field offsets as in the ASPRS LAS 1.4 R15 specification (the reader, src/io/las_read.cpp, keeps
// its own table; the tests check the two against a third, independent encoder).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"

namespace pointvis {
namespace {

using std::size_t;

constexpr std::uint16_t kStandardLength[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
constexpr int kRgbOffset[11] = {-1, -1, 20, 28, -1, 28, -1, 30, 30, -1, 30};

template <class T>
void store_le(std::byte* p, T value) {
  auto raw = std::bit_cast<std::array<std::byte, sizeof(T)>>(value);
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  std::memcpy(p, raw.data(), sizeof(T));
}

void store_text(std::byte* p, size_t width, std::string_view text) {
  std::memcpy(p, text.data(), std::min(width, text.size()));
}

const ScalarAttribute* find_extra(const PointCloud& cloud, std::string_view name) {
  for (const ScalarAttribute& a : cloud.extra)
    if (a.name == name) return &a;
  return nullptr;
}

// The extra `name` as integers in [0, max], or an error naming the first bad value.
std::vector<std::uint16_t> integer_extra(const PointCloud& cloud, std::string_view name, unsigned max) {
  std::vector<std::uint16_t> out;
  const ScalarAttribute* a = find_extra(cloud, name);
  if (a == nullptr) return out;
  if (a->values.size() != cloud.size())
    throw_bad_argument("extra attribute '" + a->name + "' has " + std::to_string(a->values.size()) + " values for " +
                       std::to_string(cloud.size()) + " points; expected one per point");
  out.resize(a->values.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const double v = a->values[i];
    if (!(v >= 0 && v <= max && v == std::trunc(v)))
      throw_bad_argument("LAS " + a->name + " of point " + std::to_string(i) + " is " + std::to_string(v) +
                         "; expected an integer 0.." + std::to_string(max));
    out[i] = static_cast<std::uint16_t>(v);
  }
  return out;
}

}  // namespace

std::vector<std::byte> encode_las(const PointCloud& cloud, const LasWriteOptions& options) {
  const size_t n = cloud.size();
  if (!cloud.normals.empty() && cloud.normals.size() != n)
    throw_bad_argument(std::to_string(cloud.normals.size()) + " normals for " + std::to_string(n) +
                       " points; expected one per point or none");
  if (!cloud.colors.empty() && cloud.colors.size() != n)
    throw_bad_argument(std::to_string(cloud.colors.size()) + " colors for " + std::to_string(n) +
                       " points; expected one per point or none");

  const int format = options.point_format >= 0 ? options.point_format : (cloud.has_colors() ? 2 : 0);
  if (format > 8 || format == 4 || format == 5)
    throw_bad_argument("LAS point format " + std::to_string(format) +
                       " cannot be written; expected 0, 1, 2, 3, 6, 7 or 8");
  const int minor = options.version_minor >= 0 ? options.version_minor : (format >= 6 ? 4 : 2);
  if (minor < 2 || minor > 4) throw_bad_argument("LAS version 1." + std::to_string(minor) + "; expected 1.2, 1.3 or 1.4");
  if (format >= 6 && minor < 4)
    throw_bad_argument("LAS point format " + std::to_string(format) + " needs LAS 1.4; version 1." +
                       std::to_string(minor) + " was asked for");
  const int rgb_offset = kRgbOffset[format];
  if (rgb_offset >= 0 && !cloud.has_colors())
    throw_bad_argument("LAS point format " + std::to_string(format) +
                       " stores RGB but the cloud has no colours; expected format 0, 1 or 6, or a coloured cloud");
  if (minor < 4 && n > std::numeric_limits<std::uint32_t>::max())
    throw_bad_argument(std::to_string(n) + " points do not fit the 32-bit count of LAS 1." + std::to_string(minor) +
                       "; expected LAS 1.4");

  const double scale[3] = {options.scale.x, options.scale.y, options.scale.z};
  const Vec3d offset_vec = options.offset.value_or(options.origin);
  const double offset[3] = {offset_vec.x, offset_vec.y, offset_vec.z};
  const double origin[3] = {options.origin.x, options.origin.y, options.origin.z};
  for (size_t k = 0; k < 3; ++k) {
    if (!(scale[k] > 0) || !std::isfinite(scale[k]))
      throw_bad_argument("LAS scale " + std::to_string(scale[k]) + "; expected a finite number > 0");
    if (!std::isfinite(offset[k]) || !std::isfinite(origin[k]))
      throw_bad_argument("LAS offset and origin must be finite");
  }
  const std::vector<std::uint16_t> intensity = integer_extra(cloud, "intensity", 65535);
  const std::vector<std::uint16_t> classification = integer_extra(cloud, "classification", format >= 6 ? 255 : 31);

  const size_t header_size = minor >= 4 ? 375 : minor == 3 ? 235 : 227;
  const size_t record_length = kStandardLength[format];
  std::vector<std::byte> out(header_size + n * record_length);

  std::int32_t lo[3] = {0, 0, 0};
  std::int32_t hi[3] = {0, 0, 0};
  const double origin_minus_offset[3] = {origin[0] - offset[0], origin[1] - offset[1], origin[2] - offset[2]};
  for (size_t i = 0; i < n; ++i) {
    std::byte* r = out.data() + header_size + i * record_length;
    const float p[3] = {cloud.positions[i].x, cloud.positions[i].y, cloud.positions[i].z};
    for (size_t k = 0; k < 3; ++k) {
      const double steps = std::round((origin_minus_offset[k] + static_cast<double>(p[k])) / scale[k]);
      if (!(steps >= std::numeric_limits<std::int32_t>::min() && steps <= std::numeric_limits<std::int32_t>::max()))
        throw_bad_argument("point " + std::to_string(i) + " coordinate " + "xyz"[k] + " = " +
                           std::to_string(origin[k] + static_cast<double>(p[k])) + " is " + std::to_string(steps) +
                           " steps of " + std::to_string(scale[k]) + " from the offset " + std::to_string(offset[k]) +
                           "; expected it to fit a 32-bit integer (choose a larger scale or a closer offset)");
      const auto v = static_cast<std::int32_t>(steps);
      store_le(r + 4 * k, v);
      lo[k] = i == 0 ? v : std::min(lo[k], v);
      hi[k] = i == 0 ? v : std::max(hi[k], v);
    }
    if (!intensity.empty()) store_le(r + 12, intensity[i]);
    const auto class_value = static_cast<std::uint8_t>(classification.empty() ? 0 : classification[i]);
    if (format < 6) {
      store_le(r + 14, std::uint8_t{0x09});  // return 1 (bits 0-2) of 1 (bits 3-5)
      store_le(r + 15, class_value);
    } else {
      store_le(r + 14, std::uint8_t{0x11});  // return 1 (bits 0-3) of 1 (bits 4-7)
      store_le(r + 16, class_value);
    }
    if (rgb_offset >= 0) {
      // 8-bit channels spread over the full 16-bit range (the specification's convention).
      const Rgb8 c = cloud.colors[i];
      store_le(r + rgb_offset, static_cast<std::uint16_t>(c.r * 257));
      store_le(r + rgb_offset + 2, static_cast<std::uint16_t>(c.g * 257));
      store_le(r + rgb_offset + 4, static_cast<std::uint16_t>(c.b * 257));
    }
  }

  std::byte* h = out.data();
  store_text(h, 4, "LASF");
  // Global encoding bit 4: coordinate system as WKT, which the specification requires for 6-10.
  store_le(h + 6, static_cast<std::uint16_t>(format >= 6 ? 0x10 : 0));
  store_le(h + 24, std::uint8_t{1});
  store_le(h + 25, static_cast<std::uint8_t>(minor));
  store_text(h + 26, 32, "pointvis");
  store_text(h + 58, 32, "pointvis");
  store_le(h + 94, static_cast<std::uint16_t>(header_size));
  store_le(h + 96, static_cast<std::uint32_t>(header_size));
  store_le(h + 100, std::uint32_t{0});
  store_le(h + 104, static_cast<std::uint8_t>(format));
  store_le(h + 105, static_cast<std::uint16_t>(record_length));
  // Legacy counts: 0 for formats 6-10 (spec) and for counts beyond 32 bits.
  const bool legacy_counts = format < 6 && n <= std::numeric_limits<std::uint32_t>::max();
  const auto legacy = static_cast<std::uint32_t>(legacy_counts ? n : 0);
  store_le(h + 107, legacy);
  store_le(h + 111, legacy);  // every point is a first return
  for (size_t k = 0; k < 3; ++k) {
    store_le(h + 131 + 8 * k, scale[k]);
    store_le(h + 155 + 8 * k, offset[k]);
    store_le(h + 179 + 16 * k, n > 0 ? hi[k] * scale[k] + offset[k] : 0.0);
    store_le(h + 187 + 16 * k, n > 0 ? lo[k] * scale[k] + offset[k] : 0.0);
  }
  if (minor >= 4) {
    store_le(h + 247, static_cast<std::uint64_t>(n));
    store_le(h + 255, static_cast<std::uint64_t>(n));
  }
  return out;
}

void write_las(const std::string& path, const PointCloud& cloud, const LasWriteOptions& options) {
  const std::vector<std::byte> bytes = encode_las(cloud, options);
  write_file_atomic(path, bytes);
}

}  // namespace pointvis
