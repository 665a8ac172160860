// LAS writer (include/pointvis/scan_io.h): LAS 1.2-1.4, point formats 0-3 and 6-8, no VLRs.
// Field offsets from las_fields.h, the reader's table; the tests check both against an
// independent encoder.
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
#include "binary_types.h"
#include "las_fields.h"
#include "text_scan.h"
#include "write_checks.h"

namespace pointvis {
namespace {

using std::size_t;

using las::kRgbOffset;
using las::kStandardLength;

using binary::store_le;

void store_text(std::byte* p, size_t width, std::string_view text) {
  std::memcpy(p, text.data(), std::min(width, text.size()));
}

const ScalarAttribute* find_extra(const PointCloud& cloud, std::string_view name) {
  for (const ScalarAttribute& a : cloud.extra)
    if (a.name == name) return &a;
  return nullptr;
}

// The extra `name` (empty when the cloud has none) as numbers for which `fits` holds, or an error
// naming the first that does not.
std::vector<double> extra_values(const PointCloud& cloud, std::string_view name, double low, double high,
                                 bool whole) {
  const ScalarAttribute* a = find_extra(cloud, name);
  if (a == nullptr) return {};
  if (a->values.size() != cloud.size())
    throw_bad_argument("extra attribute '" + a->name + "' has " + std::to_string(a->values.size()) + " values for " +
                       std::to_string(cloud.size()) + " points; expected one per point");
  for (size_t i = 0; i < a->values.size(); ++i) {
    const double v = a->values[i];
    if (!(v >= low && v <= high && (!whole || v == std::trunc(v))))
      throw_bad_argument("LAS " + a->name + " of point " + std::to_string(i) + " is " + text::number_text(v) +
                         "; expected " + (whole ? "an integer " : "a number ") + text::number_text(low) + ".." +
                         text::number_text(high));
  }
  return a->values;
}

}  // namespace

std::vector<std::byte> encode_las(const PointCloud& cloud, const LasWriteOptions& options) {
  const size_t n = cloud.size();
  write_checks::check_lengths(n, cloud.normals.size(), cloud.colors.size());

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
  const Vec3d offset_vec = options.offset.value_or(cloud.origin);
  const double offset[3] = {offset_vec.x, offset_vec.y, offset_vec.z};
  const double origin[3] = {cloud.origin.x, cloud.origin.y, cloud.origin.z};
  for (size_t k = 0; k < 3; ++k) {
    if (!(scale[k] > 0) || !std::isfinite(scale[k]))
      throw_bad_argument("LAS scale " + text::number_text(scale[k]) + "; expected a finite number > 0");
    if (!std::isfinite(offset[k]) || !std::isfinite(origin[k]))
      throw_bad_argument("LAS offset and origin must be finite");
  }
  // Every field las_fields.h names that the cloud has as an extra is written; the others are 0,
  // except that every point is return 1 of 1.
  struct Written {
    const las::BitField* bits;
    std::vector<double> values;
    std::uint32_t fallback;
  };
  std::vector<Written> fields;
  for (const las::Field& f : las::kFields) {
    const las::BitField& b = las::bit_field(f, format);
    if (b.offset < 0) continue;
    const bool is_return = std::string_view(f.name) == "return_number" || std::string_view(f.name) == "number_of_returns";
    fields.push_back({&b, extra_values(cloud, f.name, 0, (1u << b.bits) - 1, true), is_return ? 1u : 0u});
  }
  const bool extended = las::is_extended(format);
  const std::vector<double> scan_angle = extra_values(cloud, las::kScanAngle, extended ? -180 : -128, extended ? 180 : 127, false);
  const int gps_at = las::gps_time_offset(format), nir_at = las::nir_offset(format);
  const std::vector<double> gps_time = gps_at >= 0 ? extra_values(cloud, las::kGpsTime, -1e300, 1e300, false) : std::vector<double>{};
  const std::vector<double> nir = nir_at >= 0 ? extra_values(cloud, las::kNir, 0, 65535, true) : std::vector<double>{};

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
      if (!std::isfinite(p[k]))
        throw_bad_argument("point " + std::to_string(i) + " coordinate " + "xyz"[k] +
                           " is NaN or infinite, which LAS cannot store; expected finite positions (write PLY or PCD "
                           "to keep unusable points)");
      const double steps = std::round((origin_minus_offset[k] + static_cast<double>(p[k])) / scale[k]);
      if (!(steps >= std::numeric_limits<std::int32_t>::min() && steps <= std::numeric_limits<std::int32_t>::max()))
        throw_bad_argument("point " + std::to_string(i) + " coordinate " + "xyz"[k] + " = " +
                           text::number_text(origin[k] + static_cast<double>(p[k])) + " is " +
                           text::number_text(steps) + " steps of " + text::number_text(scale[k]) + " from the offset " +
                           text::number_text(offset[k]) +
                           "; expected it to fit a 32-bit integer (choose a larger scale or a closer offset)");
      const auto v = static_cast<std::int32_t>(steps);
      store_le(r + 4 * k, v);
      lo[k] = i == 0 ? v : std::min(lo[k], v);
      hi[k] = i == 0 ? v : std::max(hi[k], v);
    }
    for (const Written& w : fields)
      las::write_bits(r, *w.bits, w.values.empty() ? w.fallback : static_cast<std::uint32_t>(w.values[i]));
    if (!scan_angle.empty()) {
      if (extended)
        store_le(r + 18, static_cast<std::int16_t>(std::lround(scan_angle[i] / las::kExtendedScanAngleStep)));
      else
        store_le(r + 16, static_cast<std::int8_t>(std::lround(scan_angle[i])));
    }
    if (!gps_time.empty()) store_le(r + gps_at, gps_time[i]);
    if (!nir.empty()) store_le(r + nir_at, static_cast<std::uint16_t>(nir[i]));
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
