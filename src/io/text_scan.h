// Internal (src/io): the one text-scanning layer of every text reader (XYZ/TXT/CSV columns, PTS, OBJ,
// PCD and PLY headers and ascii data, COLMAP text, Open3D trajectory logs).
//
// Lines, tokens, numbers and the locations and wording of their errors are defined once here, so a
// file is split the same way whichever reader opens it:
// - a line ends at "\n", "\r\n" or a lone "\r" (old Mac files); the last line may lack an ending;
// - blanks are space, tab, CR, FF and VT;
// - numbers are read with std::from_chars: no locale ('.' is the decimal point), a leading '+' is
//   accepted (many writers emit one), a value too small for the type reads as the nearest
//   subnormal or zero, one too large is out of range;
// - an error names the file, the 1-based line and, where a token is at fault, its 1-based column,
//   and shows at most 40 characters of the token with non-printable bytes replaced.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

#include "binary_types.h"
#include "core/name_table.h"
#include "pointvis/error.h"

namespace pointvis::text {

constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s);
inline std::string_view as_text(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

/// Text from a file made safe for a message: at most `shown` characters (then "..."), bytes outside
/// printable ASCII shown as '?', so a message never carries a NUL, an escape or a megabyte.
std::string printable(std::string_view text, std::size_t shown);
/// A token for a message: printable(token, 40) in single quotes.
std::string quoted(std::string_view token);
/// A number for a message as printf's %g writes it: "1e+300", not 300 digits.
std::string number_text(double value);

/// file:line, or file:line:column when `column` (1-based) is known.
ErrorLocation at_line(const std::string& source, std::int64_t line, std::int64_t column = -1);
/// The 1-based column of `token`, a view into `line`.
inline std::int64_t column_of(std::string_view line, std::string_view token) {
  return static_cast<std::int64_t>(token.data() - line.data()) + 1;
}

/// One line of a text: its bytes without the line ending, the same without leading and trailing
/// blanks, its 1-based number and where it starts.
struct Line {
  std::string_view text;
  std::string_view content;
  std::int64_t number = 0;
  std::size_t offset = 0;
};

/// file:line:column of `token`, a view into line.text.
ErrorLocation at_token(const std::string& source, const Line& line, std::string_view token);

/// The lines of `text` from byte `start`; `lines_before` lines precede it (for the numbering).
class LineReader {
 public:
  explicit LineReader(std::string_view text, std::size_t start = 0, std::int64_t lines_before = 0)
      : text_(text), pos_(start), number_(lines_before) {}
  bool next(Line& line);
  /// The next line with content (blank lines skipped), after checking that it holds no NUL byte.
  bool next_with_content(Line& line, const std::string& source);
  /// The byte after the last line read (and its ending): where binary data after a header starts.
  std::size_t position() const { return pos_; }
  std::int64_t number() const { return number_; }
  std::size_t remaining_bytes() const { return pos_ >= text_.size() ? 0 : text_.size() - pos_; }

 private:
  std::string_view text_;
  std::size_t pos_;
  std::int64_t number_;
};

/// A line to skip in the point formats: blank, or a comment starting with '#' or '//'.
bool is_blank_or_comment(std::string_view trimmed_line);

/// Throws "contains a NUL byte; expected text" naming the line when `line` holds one.
void check_no_nul(std::string_view line, const std::string& source, std::int64_t line_number);

/// The blank-separated tokens of `line`, one at a time (no allocation).
class Tokens {
 public:
  explicit Tokens(std::string_view line) : rest_(line) {}
  bool next(std::string_view& token);
  /// What is left after the last token read, blanks removed from both ends.
  std::string_view rest() const { return trim(rest_); }

 private:
  std::string_view rest_;
};

/// Splits `line` into its blank-separated tokens (cleared first).
void split_blanks(std::string_view line, std::vector<std::string_view>& tokens);

/// Splits one line of a point table into `tokens` (cleared first). Separators: runs of blanks, or
/// one comma, or one semicolon, with blanks around them allowed, and one kind on a line: a line
/// that separates with both commas and semicolons, or with both commas and bare blanks, is an
/// error saying that decimal commas ("1,5") are not read, since "1,5;2,5;3,5" or "1,5 2,5 3,5"
/// would otherwise read as six numbers. An empty field (two separators in a row, or one at either
/// end) is an error naming the column.
void split_columns(std::string_view line, std::vector<std::string_view>& tokens, const std::string& source,
                   std::int64_t line_number);

// ---- numbers --------------------------------------------------------------------------------------

enum class NumberStatus { ok, not_a_number, out_of_range };

template <class T>
struct Parsed {
  T value{};
  NumberStatus status = NumberStatus::not_a_number;
  bool ok() const { return status == NumberStatus::ok; }
};

/// True when `number`, a token std::from_chars matched but found out of range, is below 1 in
/// magnitude (an underflow: it reads as zero) rather than above (an overflow). Decided from the
/// digits: the decimal exponent of the first non-zero digit plus the written exponent.
bool underflows(std::string_view number);

/// A decimal or "nan"/"inf" spelling, as the nearest float / double. Underflow is ok (the nearest
/// subnormal or zero); overflow is out_of_range.
Parsed<float> parse_float(std::string_view token);
Parsed<double> parse_double(std::string_view token);

/// The number a token of binary type T holds: parse_float, parse_double or parse_integer<T>.
template <class T>
Parsed<T> parse_number(std::string_view token);

/// An integer of type Int ('+' accepted); out_of_range when it does not fit Int.
template <class Int>
Parsed<Int> parse_integer(std::string_view token) {
  static_assert(std::is_integral_v<Int>);
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  Parsed<Int> out;
  const char* last = token.data() + token.size();
  const auto [end, ec] = std::from_chars(token.data(), last, out.value);
  if (end != last || (ec != std::errc() && ec != std::errc::result_out_of_range) || token.empty())
    out.status = NumberStatus::not_a_number;
  else
    out.status = ec == std::errc() ? NumberStatus::ok : NumberStatus::out_of_range;
  return out;
}

template <class T>
Parsed<T> parse_number(std::string_view token) {
  if constexpr (std::is_same_v<T, float>) return parse_float(token);
  else if constexpr (std::is_same_v<T, double>) return parse_double(token);
  else return parse_integer<T>(token);
}

/// A token as a value of `type` (parse_number), widened to double; nullopt when it is not one.
std::optional<double> parse_value(std::string_view token, binary::Type type);

// ---- writing numbers --------------------------------------------------------------------------------

/// Appends `value` as std::to_chars writes it: for floats and doubles the shortest text that reads
/// back as the same value, for integers the integer.
template <class T>
void append_number(std::string& out, T value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

/// lookup (core/name_table.h: keywords of a header, such as format names and types), or
/// Error(bad_input) at `where`: "unknown <what> 'name'; expected <names_of(table)>".
template <class Name, class T, std::size_t N>
T keyword(std::string_view name, const std::pair<Name, T> (&table)[N], const ErrorLocation& where, const char* what) {
  if (const std::optional<T> value = lookup(name, table)) return *value;
  throw_bad_input(where, std::string("unknown ") + what + " " + quoted(name) + "; expected " + names_of(table));
}

/// Appends point i's position as "x y z": for a cloud with an origin the world coordinate
/// (PointCloud::origin + position) in double, with the digits that read back as the same double;
/// otherwise the float, shortest.
void append_position(std::string& out, const PointCloud& cloud, std::size_t i);

/// Appends "x y z": the three numbers as append_number writes them, blank-separated.
template <class T>
void append_triple(std::string& out, T x, T y, T z) {
  append_number(out, x);
  out += ' ';
  append_number(out, y);
  out += ' ';
  append_number(out, z);
}

}  // namespace pointvis::text
