// Internal (src/io): the LAS point record layouts (ASPRS LAS 1.4 R15, section 2.6), defined once for
// the reader and the writer: record lengths, where RGB sits, and every per-point field that becomes
// an extra (PointCloud::extra) with the byte, bits and type it has in each family of formats
// (0-5, "legacy", and 6-10, "extended").
#pragma once

#include <cstddef>
#include <cstdint>

#include "binary_types.h"
#include "pointvis/point_cloud.h"

namespace pointvis::las {

constexpr std::size_t kFormatCount = 11;
constexpr std::uint16_t kStandardLength[kFormatCount] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
constexpr int kRgbOffset[kFormatCount] = {-1, -1, 20, 28, -1, 28, -1, 30, 30, -1, 30};

constexpr bool is_extended(int format) { return format >= 6; }

/// An unsigned bit field of a record: `bits` bits from bit `shift` of the little-endian value at
/// byte `offset`; offset -1 when the family has no such field.
struct BitField {
  int offset = -1;
  int shift = 0;
  int bits = 0;
};

struct Field {
  const char* name;
  ScalarType type;
  BitField legacy, extended;
};

/// In this order in PointCloud::extra, then scan_angle, gps_time and nir (below).
constexpr Field kFields[] = {
    {"intensity", ScalarType::uint16, {12, 0, 16}, {12, 0, 16}},
    {"return_number", ScalarType::uint8, {14, 0, 3}, {14, 0, 4}},
    {"number_of_returns", ScalarType::uint8, {14, 3, 3}, {14, 4, 4}},
    {"scan_direction_flag", ScalarType::uint8, {14, 6, 1}, {15, 6, 1}},
    {"edge_of_flight_line", ScalarType::uint8, {14, 7, 1}, {15, 7, 1}},
    {"classification", ScalarType::uint8, {15, 0, 5}, {16, 0, 8}},
    // Bit 0 synthetic, 1 key-point, 2 withheld, 3 overlap (formats 6-10 only).
    {"classification_flags", ScalarType::uint8, {15, 5, 3}, {15, 0, 4}},
    {"scanner_channel", ScalarType::uint8, {}, {15, 4, 2}},
    {"user_data", ScalarType::uint8, {17, 0, 8}, {17, 0, 8}},
    {"point_source_id", ScalarType::uint16, {18, 0, 16}, {20, 0, 16}},
};

/// Scan angle: an int8 of whole degrees at byte 16 (formats 0-5), an int16 of 0.006 degrees at
/// byte 18 (6-10); the extra "scan_angle" holds degrees (float32).
constexpr const char* kScanAngle = "scan_angle";
constexpr double kExtendedScanAngleStep = 0.006;
/// GPS time (float64), where the format has it: byte 20 of formats 1, 3, 4, 5; byte 22 of 6-10.
constexpr const char* kGpsTime = "gps_time";
constexpr int gps_time_offset(int format) {
  return is_extended(format) ? 22 : (format == 1 || format == 3 || format == 4 || format == 5) ? 20 : -1;
}
/// Near infrared (uint16) of formats 8 and 10, at byte 36.
constexpr const char* kNir = "nir";
constexpr int nir_offset(int format) { return format == 8 || format == 10 ? 36 : -1; }

constexpr const BitField& bit_field(const Field& f, int format) { return is_extended(format) ? f.extended : f.legacy; }

inline std::uint32_t read_bits(const std::byte* record, const BitField& b) {
  const std::uint32_t v = b.bits > 8 ? binary::load_le<std::uint16_t>(record + b.offset)
                                     : binary::load_le<std::uint8_t>(record + b.offset);
  return (v >> b.shift) & ((1u << b.bits) - 1u);
}

/// ORs `value` (at most bits wide) into its place; the record starts zeroed.
inline void write_bits(std::byte* record, const BitField& b, std::uint32_t value) {
  if (b.bits > 8) {
    binary::store_le(record + b.offset, static_cast<std::uint16_t>(value));
  } else {
    const auto old = binary::load_le<std::uint8_t>(record + b.offset);
    binary::store_le(record + b.offset, static_cast<std::uint8_t>(old | (value << b.shift)));
  }
}

}  // namespace pointvis::las
