// LAS reader (include/pointvis/scan_io.h), written from the ASPRS LAS 1.4 R15 specification; no
// LAS library is packaged for Debian 12.
//
// The whole file is in memory. The header is decoded field by field at the offsets the
// specification gives; the point count times the record length is checked against the bytes after
// the point data offset before anything is allocated, so every later record read is in bounds.
// Points are decoded in two passes over the records: the first finds the integer extremes (for the
// origin, see LasData) and the largest colour channel (for the 8- or 16-bit decision), the second
// fills the arrays.
#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/prefault.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "binary_types.h"
#include "las_fields.h"
#include "text_scan.h"
#include "las_layout.h"

namespace pointvis {
namespace {

using std::size_t;

using las::kFormatCount;
using las::kRgbOffset;
using las::kStandardLength;

constexpr size_t kLegacyHeaderSize = 227;  // LAS 1.0-1.2
constexpr size_t kHeaderSize13 = 235;      // + start of waveform data
constexpr size_t kHeaderSize14 = 375;      // + EVLRs and 64-bit counts
constexpr size_t kVlrHeaderSize = 54;

constexpr const char* kLazMessage =
    "compressed LAS (LAZ) is not supported; decompress it with laszip first (laszip -i in.laz -o out.las)";

using binary::load_le;

ErrorLocation at_byte(const std::string& source, size_t byte) {
  ErrorLocation where;
  where.file = source;
  where.byte_offset = static_cast<std::int64_t>(byte);
  return where;
}

ErrorLocation at_point(const std::string& source, std::uint64_t point, size_t byte) {
  ErrorLocation where = at_byte(source, byte);
  where.element_name = "point";
  where.element = static_cast<std::int64_t>(point);
  return where;
}

// A fixed-width header text field: up to the first NUL, trailing blanks dropped, non-printable
// bytes replaced so that the string is safe to print.
std::string header_text(std::span<const std::byte> field) {
  std::string s;
  for (std::byte b : field) {
    const auto c = static_cast<unsigned char>(b);
    if (c == 0) break;
    s += (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

bool is_laszip_vlr(std::span<const std::byte> user_id) {
  return header_text(user_id) == "laszip encoded";
}

constexpr const char* kAxisNames[3] = {"x", "y", "z"};

LasHeaderInfo parse_header(std::span<const std::byte> bytes, const std::string& source) {
  const std::byte* b = bytes.data();
  if (bytes.size() < 4 || std::memcmp(b, "LASF", 4) != 0)
    throw_bad_input(at_byte(source, 0), bytes.empty() ? "the file is empty; expected a LAS file starting with 'LASF'"
                                                      : "does not start with the LAS signature 'LASF'");
  if (bytes.size() < kLegacyHeaderSize)
    throw_bad_input(at_byte(source, bytes.size()), "truncated header: the file has " + std::to_string(bytes.size()) +
                                                       " bytes; expected a LAS header of at least 227");

  LasHeaderInfo h;
  // Compression first: a LAZ file is otherwise a valid LAS header, and its own message is the
  // useful one whatever else is odd about it.
  const auto raw_format = load_le<std::uint8_t>(b + 104);
  if ((raw_format & 0xC0) != 0) throw_bad_input(at_byte(source, 104), kLazMessage);

  h.version_major = load_le<std::uint8_t>(b + 24);
  h.version_minor = load_le<std::uint8_t>(b + 25);
  if (h.version_major != 1 || h.version_minor > 4)
    throw_bad_input(at_byte(source, 24), "LAS version " + std::to_string(h.version_major) + "." +
                                             std::to_string(h.version_minor) + "; expected 1.0 to 1.4");
  h.system_identifier = header_text(bytes.subspan(26, 32));
  h.generating_software = header_text(bytes.subspan(58, 32));

  const auto header_size = load_le<std::uint16_t>(b + 94);
  const size_t needed = h.version_minor >= 4 ? kHeaderSize14 : h.version_minor == 3 ? kHeaderSize13 : kLegacyHeaderSize;
  if (header_size < needed)
    throw_bad_input(at_byte(source, 94), "header size " + std::to_string(header_size) + " for LAS 1." +
                                             std::to_string(h.version_minor) + "; expected at least " +
                                             std::to_string(needed));
  if (header_size > bytes.size())
    throw_bad_input(at_byte(source, bytes.size()), "truncated header: the header size is " +
                                                       std::to_string(header_size) + " bytes but the file has " +
                                                       std::to_string(bytes.size()));

  h.offset_to_point_data = load_le<std::uint32_t>(b + 96);
  if (h.offset_to_point_data < header_size)
    throw_bad_input(at_byte(source, 96), "offset to point data " + std::to_string(h.offset_to_point_data) +
                                             " lies inside the " + std::to_string(header_size) +
                                             "-byte header; expected at least the header size");
  if (h.offset_to_point_data > bytes.size())
    throw_bad_input(at_byte(source, 96), "truncated: the point data starts at byte " +
                                             std::to_string(h.offset_to_point_data) + " but the file has " +
                                             std::to_string(bytes.size()) + " bytes");
  h.vlr_count = load_le<std::uint32_t>(b + 100);

  h.point_format = raw_format;
  if (h.point_format >= kFormatCount)
    throw_bad_input(at_byte(source, 104), "point data format " + std::to_string(h.point_format) +
                                              "; expected 0 to 10");
  h.point_record_length = load_le<std::uint16_t>(b + 105);
  const std::uint16_t standard = kStandardLength[h.point_format];
  if (h.point_record_length < standard)
    throw_bad_input(at_byte(source, 105), "point record length " + std::to_string(h.point_record_length) +
                                              " for point format " + std::to_string(h.point_format) +
                                              "; expected at least " + std::to_string(standard));
  h.extra_bytes_per_point = static_cast<std::uint16_t>(h.point_record_length - standard);

  const std::uint64_t legacy_count = load_le<std::uint32_t>(b + 107);
  h.point_count = legacy_count;
  if (h.version_minor >= 4) {
    const auto count64 = load_le<std::uint64_t>(b + 247);
    if (count64 != 0) {
      if (legacy_count != 0 && legacy_count != count64)
        throw_bad_input(at_byte(source, 247), "the 64-bit point count " + std::to_string(count64) +
                                                  " differs from the legacy count " + std::to_string(legacy_count) +
                                                  " at byte 107; expected equal counts or a legacy count of 0");
      h.point_count = count64;
    }
  }

  double* scale[3] = {&h.scale.x, &h.scale.y, &h.scale.z};
  double* offset[3] = {&h.offset.x, &h.offset.y, &h.offset.z};
  double* lo[3] = {&h.bounds_min.x, &h.bounds_min.y, &h.bounds_min.z};
  double* hi[3] = {&h.bounds_max.x, &h.bounds_max.y, &h.bounds_max.z};
  for (size_t k = 0; k < 3; ++k) {
    const size_t scale_at = 131 + 8 * k;
    const size_t offset_at = 155 + 8 * k;
    *scale[k] = load_le<double>(b + scale_at);
    *offset[k] = load_le<double>(b + offset_at);
    *hi[k] = load_le<double>(b + 179 + 16 * k);
    *lo[k] = load_le<double>(b + 187 + 16 * k);
    // Any int32 times the scale, plus the offset, must be finite, and the extent of the int32 range
    // must fit a float: then no point can overflow (and nothing per point needs checking).
    const double s = std::fabs(*scale[k]);
    if (!(s > 0) || !std::isfinite(s) || !std::isfinite(s * 4294967296.0) ||
        s * 4294967296.0 > static_cast<double>(std::numeric_limits<float>::max()))
      throw_bad_input(at_byte(source, scale_at), std::string(kAxisNames[k]) + " scale factor " +
                                                     text::number_text(*scale[k]) +
                                                     "; expected a finite, non-zero number (such as 0.001)");
    if (!std::isfinite(*offset[k]) || !std::isfinite(std::fabs(*offset[k]) + s * 2147483648.0))
      throw_bad_input(at_byte(source, offset_at), std::string(kAxisNames[k]) + " offset " +
                                                      text::number_text(*offset[k]) + "; expected a finite number");
  }

  // VLRs sit between the header and the point data; they are skipped, but the LASzip one marks a
  // compressed file whose format byte was cleared.
  size_t at = header_size;
  for (std::uint32_t k = 0; k < h.vlr_count; ++k) {
    if (at + kVlrHeaderSize > h.offset_to_point_data)
      throw_bad_input(at_byte(source, at), "variable length record " + std::to_string(k) + " of " +
                                               std::to_string(h.vlr_count) + " does not fit before the point data at byte " +
                                               std::to_string(h.offset_to_point_data) +
                                               "; expected the header's VLR count to match the records");
    if (is_laszip_vlr(bytes.subspan(at + 2, 16))) throw_bad_input(at_byte(source, at), kLazMessage);
    const size_t record_length = load_le<std::uint16_t>(b + at + 20);
    if (at + kVlrHeaderSize + record_length > h.offset_to_point_data)
      throw_bad_input(at_byte(source, at), "variable length record " + std::to_string(k) + " claims " +
                                               std::to_string(record_length) + " bytes, past the point data at byte " +
                                               std::to_string(h.offset_to_point_data) + "; expected it to end before");
    at += kVlrHeaderSize + record_length;
  }
  return h;
}

// Per axis: 0 where floats keep the file's resolution, else floor of the smallest coordinate
// (LasData documents the rule).
double origin_for_axis(double lowest, double highest, double scale) {
  const double magnitude = std::max(std::fabs(lowest), std::fabs(highest));
  if (magnitude * 0x1p-24 <= std::fabs(scale) / 2) return 0;
  return std::floor(lowest);
}

}  // namespace

LasData read_las_bytes(std::span<const std::byte> bytes, const std::string& source) {
  LasData data;
  data.header = parse_header(bytes, source);
  const LasHeaderInfo& h = data.header;

  const size_t start = h.offset_to_point_data;
  const size_t stride = h.point_record_length;
  const size_t available = bytes.size() - start;
  const std::uint64_t complete = available / stride;
  if (h.point_count > complete) {
    // The multiplication cannot overflow when it is printed: complete * stride <= available.
    throw_bad_input(at_point(source, complete, start + complete * stride),
                    "truncated: the header claims " + std::to_string(h.point_count) + " points of " +
                        std::to_string(stride) + " bytes from byte " + std::to_string(start) + ", but only " +
                        std::to_string(available) + " bytes follow (" + std::to_string(complete) +
                        " complete records); expected the file to hold every record");
  }
  // Whole records beyond the declared count, before the waveform data (LAS 1.3) or the extended
  // VLRs (LAS 1.4) that may follow the points: a header whose count is too small would otherwise
  // drop points silently.
  size_t records_end = bytes.size();
  for (const auto& [minor, at] : {std::pair<int, size_t>{3, 227}, {4, 235}})
    if (h.version_minor >= minor) {
      const auto begins = load_le<std::uint64_t>(bytes.data() + at);
      if (begins >= start && begins < records_end) records_end = static_cast<size_t>(begins);
    }
  const std::uint64_t present = (records_end - start) / stride;
  if (present > h.point_count)
    throw_bad_input(at_point(source, h.point_count, start + h.point_count * stride),
                    "the header declares " + std::to_string(h.point_count) + " points but " + std::to_string(present) +
                        " whole records of " + std::to_string(stride) + " bytes follow the point data offset; "
                        "expected the header's count to match (the file may have been cut or appended to)");
  const size_t n = static_cast<size_t>(h.point_count);
  const std::byte* records = bytes.data() + start;
  const int rgb_offset = kRgbOffset[h.point_format];

  // Pass 1: integer extremes per axis and the largest colour channel.
  std::int32_t lo[3] = {std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max(),
                        std::numeric_limits<std::int32_t>::max()};
  std::int32_t hi[3] = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min(),
                        std::numeric_limits<std::int32_t>::min()};
  std::uint16_t brightest = 0;
  for (size_t i = 0; i < n; ++i) {
    const std::byte* r = records + i * stride;
    for (size_t k = 0; k < 3; ++k) {
      const auto v = load_le<std::int32_t>(r + 4 * k);
      lo[k] = std::min(lo[k], v);
      hi[k] = std::max(hi[k], v);
    }
    if (rgb_offset >= 0)
      for (size_t c = 0; c < 3; ++c)
        brightest = std::max(brightest, load_le<std::uint16_t>(r + rgb_offset + 2 * c));
  }

  const double scale[3] = {h.scale.x, h.scale.y, h.scale.z};
  const double offset[3] = {h.offset.x, h.offset.y, h.offset.z};
  double origin[3] = {0, 0, 0};
  if (n > 0) {
    for (size_t k = 0; k < 3; ++k) {
      const double a = lo[k] * scale[k] + offset[k];
      const double b = hi[k] * scale[k] + offset[k];
      origin[k] = origin_for_axis(std::min(a, b), std::max(a, b), scale[k]);
    }
  }
  data.points.origin = {origin[0], origin[1], origin[2]};
  // The offset minus the origin, once: each coordinate is then integer * scale + shift, in double.
  const double shift[3] = {offset[0] - origin[0], offset[1] - origin[1], offset[2] - origin[2]};

  // Pass 2: the arrays.
  PointCloud& cloud = data.points;
  detail::resize_huge_prefaulted(cloud.positions, n);
  if (rgb_offset >= 0) detail::resize_huge_prefaulted(cloud.colors, n);
  const bool sixteen_bit = brightest > 255;
  const auto channel = [sixteen_bit](std::uint16_t v) {
    return static_cast<std::uint8_t>(sixteen_bit ? (static_cast<std::uint32_t>(v) + 128u) / 257u : v);
  };
  for (size_t i = 0; i < n; ++i) {
    const std::byte* r = records + i * stride;
    cloud.positions[i] = {static_cast<float>(load_le<std::int32_t>(r) * scale[0] + shift[0]),
                          static_cast<float>(load_le<std::int32_t>(r + 4) * scale[1] + shift[1]),
                          static_cast<float>(load_le<std::int32_t>(r + 8) * scale[2] + shift[2])};
    if (rgb_offset >= 0)
      cloud.colors[i] = {channel(load_le<std::uint16_t>(r + rgb_offset)),
                         channel(load_le<std::uint16_t>(r + rgb_offset + 2)),
                         channel(load_le<std::uint16_t>(r + rgb_offset + 4))};
  }
  // Every other field of the record's format becomes an extra (las_fields.h), field by field.
  const int format = h.point_format;
  const auto add_extra = [&](const char* name, ScalarType type, auto&& value_of) {
    ScalarAttribute a{name, type, std::vector<double>(n)};
    for (size_t i = 0; i < n; ++i) a.values[i] = value_of(records + i * stride);
    cloud.extra.push_back(std::move(a));
  };
  for (const las::Field& f : las::kFields) {
    const las::BitField& b = las::bit_field(f, format);
    if (b.offset >= 0) add_extra(f.name, f.type, [&](const std::byte* r) { return las::read_bits(r, b); });
  }
  add_extra(las::kScanAngle, ScalarType::float32, [&](const std::byte* r) {
    return las::is_extended(format) ? static_cast<float>(load_le<std::int16_t>(r + 18) * las::kExtendedScanAngleStep)
                                    : static_cast<float>(load_le<std::int8_t>(r + 16));
  });
  if (const int at = las::gps_time_offset(format); at >= 0)
    add_extra(las::kGpsTime, ScalarType::float64, [at](const std::byte* r) { return load_le<double>(r + at); });
  if (const int at = las::nir_offset(format); at >= 0)
    add_extra(las::kNir, ScalarType::uint16, [at](const std::byte* r) { return double(load_le<std::uint16_t>(r + at)); });
  return data;
}

LasData read_las(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".laz") throw_bad_input(in_file(path), kLazMessage);
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_las_bytes(bytes, path);
}

}  // namespace pointvis

// ---- for the chunked reader (las_layout.h) -------------------------------------------------------
// Added for streaming (point_stream.cpp): the header parser and origin rule above, exposed so that
// a file decoded in chunks is checked and positioned as read_las does it. Nothing above changed.
namespace pointvis {

LasHeaderInfo parse_las_header(std::span<const std::byte> head, const std::string& source) {
  return parse_header(head, source);
}

double las_origin_for_axis(double lowest, double highest, double scale) { return origin_for_axis(lowest, highest, scale); }

void throw_laz_unsupported(const std::string& path) { throw_bad_input(in_file(path), kLazMessage); }

}  // namespace pointvis
