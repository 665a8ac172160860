// The shared text-scanning layer (src/io/text_scan.h).
#include "text_scan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pointvis::text {

std::string_view trim(std::string_view s) {
  std::size_t first = 0;
  while (first < s.size() && is_blank(s[first])) ++first;
  std::size_t last = s.size();
  while (last > first && is_blank(s[last - 1])) --last;
  return s.substr(first, last - first);
}

std::string printable(std::string_view text, std::size_t shown) {
  std::string s(text.substr(0, shown));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  if (text.size() > shown) s += "...";
  return s;
}

std::string quoted(std::string_view token) {
  std::string out(1, '\'');
  out += printable(token, 40);
  out += '\'';
  return out;
}

std::string number_text(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

ErrorLocation at_line(const std::string& source, std::int64_t line, std::int64_t column) {
  ErrorLocation where;
  where.file = source;
  where.line = line;
  where.column = column;
  return where;
}

bool LineReader::next(Line& line) {
  if (pos_ >= text_.size()) return false;
  std::size_t end = pos_;
  while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
  line.text = text_.substr(pos_, end - pos_);
  line.content = trim(line.text);
  line.offset = pos_;
  line.number = ++number_;
  pos_ = end;
  if (pos_ < text_.size() && text_[pos_] == '\r') ++pos_;
  if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
  return true;
}

bool LineReader::next_with_content(Line& line, const std::string& source) {
  while (next(line))
    if (!line.content.empty()) {
      check_no_nul(line.text, source, line.number);
      return true;
    }
  return false;
}

ErrorLocation at_token(const std::string& source, const Line& line, std::string_view token) {
  return at_line(source, line.number, column_of(line.text, token));
}

bool is_blank_or_comment(std::string_view trimmed_line) {
  return trimmed_line.empty() || trimmed_line[0] == '#' || trimmed_line.starts_with("//");
}

void check_no_nul(std::string_view line, const std::string& source, std::int64_t line_number) {
  const std::size_t nul = line.find('\0');
  if (nul != std::string_view::npos)
    throw_bad_input(at_line(source, line_number, static_cast<std::int64_t>(nul) + 1), "contains a NUL byte; expected text");
}

bool Tokens::next(std::string_view& token) {
  std::size_t start = 0;
  while (start < rest_.size() && is_blank(rest_[start])) ++start;
  if (start == rest_.size()) {
    rest_ = {};
    return false;
  }
  std::size_t end = start;
  while (end < rest_.size() && !is_blank(rest_[end])) ++end;
  token = rest_.substr(start, end - start);
  rest_.remove_prefix(end);
  return true;
}

void split_blanks(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  Tokens t(line);
  std::string_view token;
  while (t.next(token)) tokens.push_back(token);
}

void split_columns(std::string_view line, std::vector<std::string_view>& tokens, const std::string& source,
                   std::int64_t line_number) {
  tokens.clear();
  const std::size_t n = line.size();
  std::size_t i = 0;
  bool need_value = false;  // after a comma / semicolon
  char separator = 0;       // the line's separator kind: ',', ';' or ' ' (blanks alone); 0 until seen
  auto where = [&](std::size_t at) { return at_line(source, line_number, static_cast<std::int64_t>(at) + 1); };
  auto name = [](char kind) { return kind == ' ' ? "blanks" : kind == ',' ? "commas" : "semicolons"; };
  auto use = [&](char kind, std::size_t at) {
    if (separator != 0 && separator != kind)
      throw_bad_input(where(at), std::string("separates columns with both ") + name(separator) + " and " + name(kind) +
                                     "; expected one kind of separator per line (decimal commas such as 1,5 are not "
                                     "read: write 1.5)");
    separator = kind;
  };
  while (true) {
    const std::size_t blanks_from = i;
    while (i < n && is_blank(line[i])) ++i;
    if (i == n) {
      if (need_value) throw_bad_input(where(n), "the line ends with a separator; expected a value after it");
      return;
    }
    if (line[i] == ',' || line[i] == ';') {
      if (tokens.empty() || need_value)
        throw_bad_input(where(i), "empty column " + std::to_string(tokens.size() + 1) + "; expected a value before the '" +
                                      line[i] + "'");
      use(line[i], i);
      need_value = true;
      ++i;
      continue;
    }
    // A token after nothing but blanks since the last one: the blanks were its separator.
    if (!tokens.empty() && !need_value && i > blanks_from) use(' ', blanks_from);
    const std::size_t start = i;
    while (i < n && !is_blank(line[i]) && line[i] != ',' && line[i] != ';') ++i;
    tokens.push_back(line.substr(start, i - start));
    need_value = false;
  }
}

bool underflows(std::string_view number) {
  std::size_t i = 0;
  if (i < number.size() && (number[i] == '-' || number[i] == '+')) ++i;
  std::int64_t integer_digits = 0;   // digits before the point
  std::int64_t first_integer = -1;   // index among them of the first non-zero one
  std::int64_t first_fraction = -1;  // 1-based place after the point of the first non-zero one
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

namespace {

std::string_view without_plus(std::string_view token) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  return token;
}

template <class T, class Wider>
Parsed<T> parse_real(std::string_view token) {
  token = without_plus(token);
  Parsed<T> out;
  const char* first = token.data();
  const char* last = first + token.size();
  const auto [end, ec] = std::from_chars(first, last, out.value);
  if (end != last || token.empty() || (ec != std::errc() && ec != std::errc::result_out_of_range)) return out;
  if (ec == std::errc()) {
    out.status = NumberStatus::ok;
    return out;
  }
  if (!underflows(token)) {
    out.status = NumberStatus::out_of_range;
    return out;
  }
  // Below the smallest normal value: the nearest subnormal, through a wider type where it has one
  // (parsing straight to float elsewhere keeps the float that the shortest text names).
  out.status = NumberStatus::ok;
  out.value = token[0] == '-' ? -T(0) : T(0);
  if constexpr (!std::is_same_v<T, Wider>) {
    Wider wide = 0;
    const auto wide_result = std::from_chars(first, last, wide);
    if (wide_result.ec == std::errc() && wide_result.ptr == last) out.value = static_cast<T>(wide);
  }
  return out;
}

}  // namespace

Parsed<float> parse_float(std::string_view token) { return parse_real<float, double>(token); }
Parsed<double> parse_double(std::string_view token) { return parse_real<double, double>(token); }

std::optional<double> parse_value(std::string_view token, binary::Type type) {
  return binary::with_type(type, [&]<class T>() -> std::optional<double> {
    const Parsed<T> v = parse_number<T>(token);
    return v.ok() ? std::optional<double>(static_cast<double>(v.value)) : std::nullopt;
  });
}

void append_position(std::string& out, const PointCloud& cloud, std::size_t i) {
  if (!(cloud.origin == Vec3d{})) {
    const Vec3d p = cloud.origin + to_double(cloud.positions[i]);
    append_triple(out, p.x, p.y, p.z);
  } else {
    const Vec3f p = cloud.positions[i];
    append_triple(out, p.x, p.y, p.z);
  }
}

}  // namespace pointvis::text
