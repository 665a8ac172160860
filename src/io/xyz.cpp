// XYZ text clouds (format in include/pointvis/io.h). A hand-written scanner over the whole file in
// memory with std::from_chars: no locale, no iostream per value, and every token checked.
//
// Six columns are read as `x y z nx ny nz`: a file does not say whether its last three columns are
// a normal or a colour, and guessing from the values would read the same file differently when one
// line changes. Colours therefore need the nine-column form.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "xyz_bytes.h"

namespace pointvis {
namespace {

constexpr std::size_t kMaxColumns = 9;

struct LineContext {
  const std::string& path;
  std::int64_t line;
};

[[noreturn]] void fail(const LineContext& ctx, const std::string& message) {
  ErrorLocation where;
  where.file = ctx.path;
  where.line = ctx.line;
  throw_bad_input(where, message);
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kShown = 40;
  std::string s(token.substr(0, kShown));
  if (token.size() > kShown) s += "...";
  return "'" + s + "'";
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }

/// Splits one line into at most kMaxColumns + 1 tokens (one more is enough to report "too many").
/// Tokens are separated by blanks and/or one comma; an empty field between two commas is an error.
std::size_t split_columns(std::string_view line, std::string_view (&tokens)[kMaxColumns + 1],
                          const LineContext& ctx) {
  std::size_t count = 0;
  std::size_t i = 0;
  const std::size_t n = line.size();
  bool after_comma = false;
  while (true) {
    while (i < n && is_blank(line[i])) ++i;
    if (i == n) {
      if (after_comma) fail(ctx, "line ends with a comma; expected a number after it");
      return count;
    }
    if (line[i] == ',') {
      if (count == 0 || after_comma) fail(ctx, "empty column before a comma; expected a number");
      after_comma = true;
      ++i;
      continue;
    }
    const std::size_t start = i;
    while (i < n && !is_blank(line[i]) && line[i] != ',') ++i;
    if (count == kMaxColumns + 1) return count;
    tokens[count++] = line.substr(start, i - start);
    after_comma = false;
  }
}

const char* column_name(std::size_t column) {
  static constexpr const char* kNames[kMaxColumns] = {"x", "y", "z", "nx", "ny", "nz", "r", "g", "b"};
  return kNames[column];
}

/// For a token std::from_chars matched but found out of range: true when its magnitude is below 1
/// (an underflow, which reads as zero), false when above (an overflow, an error). Decided from the
/// digits: the decimal exponent of the first non-zero digit plus the written exponent.
bool underflows(std::string_view number) {
  std::size_t i = 0;
  if (i < number.size() && (number[i] == '-' || number[i] == '+')) ++i;
  std::int64_t integer_digits = 0;        // digits before the point
  std::int64_t first_integer = -1;        // index among them of the first non-zero one
  std::int64_t first_fraction = -1;       // 1-based place after the point of the first non-zero one
  std::int64_t fraction_digits = 0;
  bool after_point = false;
  for (; i < number.size() && number[i] != 'e' && number[i] != 'E'; ++i) {
    const char c = number[i];
    if (c == '.') {
      after_point = true;
    } else if (!after_point) {
      if (c != '0' && first_integer < 0) first_integer = integer_digits;
      ++integer_digits;
    } else {
      ++fraction_digits;
      if (c != '0' && first_fraction < 0) first_fraction = fraction_digits;
    }
  }
  if (first_integer < 0 && first_fraction < 0) return true;  // all zeros
  const std::int64_t leading_exponent = first_integer >= 0 ? integer_digits - 1 - first_integer : -first_fraction;
  std::int64_t written = 0;
  bool negative = false;
  if (i < number.size()) {
    ++i;  // 'e'
    if (i < number.size() && (number[i] == '-' || number[i] == '+')) negative = number[i++] == '-';
    // Saturate: an exponent past a billion is far outside every range either way.
    for (; i < number.size(); ++i) written = std::min<std::int64_t>(written * 10 + (number[i] - '0'), 1000000000);
  }
  return leading_exponent + (negative ? -written : written) < 0;
}

// Built only when a message needs it: the parsers run once per value.
std::string column_label(std::size_t column) {
  return std::string("column ") + std::to_string(column + 1) + " (" + column_name(column) + ") ";
}

float parse_real(std::string_view token, std::size_t column, const LineContext& ctx) {
  std::string_view digits = token;
  // from_chars rejects a leading '+', which many writers emit.
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-' && digits[1] != '+') digits.remove_prefix(1);
  const char* first = digits.data();
  const char* last = digits.data() + digits.size();
  // Straight to float: rounding through double first could miss the float that write_xyz's
  // shortest representation names.
  float value = 0;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range && end == last) {
    if (!underflows(digits))
      fail(ctx, column_label(column) + quoted(token) + " does not fit a 32-bit float; expected a finite number");
    // Below the smallest normal float: a subnormal or zero, as the float nearest to it.
    double wide = 0;
    const auto wide_result = std::from_chars(first, last, wide);
    if (wide_result.ec == std::errc() && wide_result.ptr == last) return static_cast<float>(wide);
    return digits[0] == '-' ? -0.0f : 0.0f;
  }
  if (ec != std::errc() || end != last) fail(ctx, column_label(column) + quoted(token) + " is not a number");
  if (!std::isfinite(value)) fail(ctx, column_label(column) + "is " + quoted(token) + "; expected a finite number");
  return value;
}

std::uint8_t parse_channel(std::string_view token, std::size_t column, const LineContext& ctx) {
  int value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size() || value < 0 || value > 255)
    fail(ctx, column_label(column) + quoted(token) + " is not a colour; expected an integer 0..255");
  return static_cast<std::uint8_t>(value);
}

std::string column_layouts() {
  return "3 (x y z), 6 (x y z nx ny nz) or 9 (x y z nx ny nz r g b)";
}

void append_real(std::string& out, float value) {
  char buffer[32];
  // Shortest representation that reads back as the same float.
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

void append_integer(std::string& out, unsigned value) {
  char buffer[16];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

}  // namespace

PointCloud read_xyz(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_xyz_bytes(bytes, path);
}

// Split from read_xyz for the chunked reader (xyz_bytes.h), which hands it whole lines of a file.
PointCloud read_xyz_bytes(std::span<const std::byte> bytes, const std::string& path) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());

  PointCloud cloud;
  std::size_t columns = 0;  // fixed by the first data line
  std::int64_t first_data_line = 0;
  std::string_view tokens[kMaxColumns + 1];

  std::int64_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    // Lines end at "\n", "\r\n" or a lone "\r" (old Mac files): a '\r' taken as a blank would
    // silently join three-column lines into nine-column ones.
    const std::size_t end = std::min(text.find_first_of("\r\n", pos), text.size());
    const std::string_view line = text.substr(pos, end - pos);
    pos = end;
    if (pos < text.size() && text[pos] == '\r') ++pos;
    if (pos < text.size() && text[pos] == '\n') ++pos;
    ++line_number;

    std::size_t first = 0;
    while (first < line.size() && is_blank(line[first])) ++first;
    if (first == line.size()) continue;
    const std::string_view content = line.substr(first);
    if (content[0] == '#' || content.starts_with("//")) continue;

    const LineContext ctx{path, line_number};
    if (content.find('\0') != std::string_view::npos) fail(ctx, "contains a NUL byte; expected text");
    const std::size_t count = split_columns(content, tokens, ctx);
    if (columns == 0) {
      if (count != 3 && count != 6 && count != 9)
        fail(ctx, (count > kMaxColumns ? std::string("more than 9") : std::to_string(count)) +
                      " columns; expected " + column_layouts());
      columns = count;
      first_data_line = line_number;
      // A line is at least "0 0 0\n": an upper bound on the point count, capped so that a
      // pathological file does not reserve absurd memory.
      const std::size_t estimate = std::min<std::size_t>(text.size() / (2 * columns), std::size_t{1} << 24);
      cloud.positions.reserve(estimate);
      if (columns >= 6) cloud.normals.reserve(estimate);
      if (columns == 9) cloud.colors.reserve(estimate);
    } else if (count != columns) {
      fail(ctx, (count > kMaxColumns ? std::string("more than 9") : std::to_string(count)) + " columns but line " +
                    std::to_string(first_data_line) + " has " + std::to_string(columns) +
                    "; expected the same columns on every line");
    }

    cloud.positions.push_back({parse_real(tokens[0], 0, ctx), parse_real(tokens[1], 1, ctx),
                               parse_real(tokens[2], 2, ctx)});
    if (columns >= 6) {
      const Vec3f normal{parse_real(tokens[3], 3, ctx), parse_real(tokens[4], 4, ctx), parse_real(tokens[5], 5, ctx)};
      if (normal.x == 0 && normal.y == 0 && normal.z == 0)
        fail(ctx, "normal (columns 4-6) is zero; expected a direction");
      cloud.normals.push_back(normal);
    }
    if (columns == 9)
      cloud.colors.push_back({parse_channel(tokens[6], 6, ctx), parse_channel(tokens[7], 7, ctx),
                              parse_channel(tokens[8], 8, ctx)});
  }
  return cloud;
}

void write_xyz(const std::string& path, const PointCloud& cloud) {
  validate_point_cloud(view(cloud), path);
  if (cloud.has_colors() && !cloud.has_normals())
    throw_bad_argument(path + ": XYZ text cannot hold colours without normals (6 columns are read as x y z nx ny nz)"
                              "; write PLY instead, or give the cloud normals");
  std::string out;
  out.reserve(cloud.size() * (cloud.has_normals() ? 72 : 36));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f p = cloud.positions[i];
    append_real(out, p.x);
    out += ' ';
    append_real(out, p.y);
    out += ' ';
    append_real(out, p.z);
    if (cloud.has_normals()) {
      const Vec3f n = cloud.normals[i];
      out += ' ';
      append_real(out, n.x);
      out += ' ';
      append_real(out, n.y);
      out += ' ';
      append_real(out, n.z);
    }
    if (cloud.has_colors()) {
      const Rgb8 c = cloud.colors[i];
      out += ' ';
      append_integer(out, c.r);
      out += ' ';
      append_integer(out, c.g);
      out += ' ';
      append_integer(out, c.b);
    }
    out += '\n';
  }
  write_file_atomic(path, out);
}

}  // namespace pointvis
