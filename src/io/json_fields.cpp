// JSON camera files, safely (src/io/json_fields.h).
#include "json_fields.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "pointvis/io.h"
#include "text_scan.h"

namespace pointvis::json_fields {
namespace {

struct TooDeep {};

// nlohmann's own message, cut short and made printable (its "last read" part quotes the input).
// nlohmann's message without its "[json.exception.out_of_range.406] " tag, which tells a user nothing.
std::string tamed(std::string_view message) {
  if (message.starts_with("[json.exception.")) {
    const auto end = message.find("] ");
    if (end != std::string_view::npos) message.remove_prefix(end + 2);
  }
  return text::printable(message, 200);
}

std::string normalized(std::string_view name) {
  std::string out;
  for (char c : name)
    if (c != '_') out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Edit distance with adjacent transpositions (optimal string alignment): "widht" is one edit
// from "width".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

const json& member(const json& object, std::string_view key, const Where& where) {
  const auto found = object.find(key);
  if (found == object.end()) fail(where, "missing key \"" + std::string(key) + "\"");
  return *found;
}

}  // namespace

ErrorLocation Where::location() const {
  ErrorLocation w;
  w.file = source;
  w.element = element;
  if (element >= 0) w.element_name = element_name;
  return w;
}

void fail(const Where& where, const std::string& message) { throw Error(ErrorKind::bad_input, where.location(), message); }

json parse(std::string_view text, const std::string& source) {
  const json::parser_callback_t limit_depth = [](int depth, json::parse_event_t, json&) {
    if (depth > kMaxJsonDepth) throw TooDeep{};
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), limit_depth);
  } catch (const TooDeep&) {
    throw_bad_input(in_file(source), "JSON nested more than " + std::to_string(kMaxJsonDepth) +
                                         " levels deep; expected a camera file (a few levels)");
  } catch (const json::parse_error& e) {
    ErrorLocation w = in_file(source);
    w.byte_offset = static_cast<std::int64_t>(e.byte);
    throw Error(ErrorKind::bad_input, w, "not valid JSON: " + tamed(e.what()));
  } catch (const json::exception& e) {
    // out_of_range 406: a number too large for a double (1e400).
    throw_bad_input(in_file(source), "not valid JSON for a camera file: " + tamed(e.what()) +
                                         "; expected finite numbers");
  }
}

json parse_file(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return parse(text::as_text(bytes), path);
}

std::string describe(const json& value) {
  switch (value.type()) {
    case json::value_t::object: return "an object";
    case json::value_t::array: return "a list of " + std::to_string(value.size()) + " values";
    case json::value_t::string: return "the string " + text::quoted(value.get_ref<const std::string&>());
    case json::value_t::boolean: return value.get<bool>() ? "true" : "false";
    case json::value_t::null: return "null";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "the number " + text::number_text(value.get<double>());
    case json::value_t::binary:
    case json::value_t::discarded: break;
  }
  return "a value of another kind";
}

std::string_view nearest_name(std::string_view name, std::span<const std::string_view> valid) {
  const std::string wanted = normalized(name);
  if (wanted.empty()) return {};
  std::string_view best;
  std::size_t best_score = static_cast<std::size_t>(-1);
  for (std::string_view candidate : valid) {
    const std::string c = normalized(candidate);
    const std::size_t shorter = std::min(c.size(), wanted.size());
    std::size_t score;
    if (shorter >= 2 && (c.starts_with(wanted) || wanted.starts_with(c))) {
      score = std::max(c.size(), wanted.size()) - shorter;  // a prefix: near whatever the length
    } else {
      const std::size_t d = edit_distance(wanted, c);
      if (d > std::max<std::size_t>(1, wanted.size() / 3)) continue;
      score = 1000 + d;  // after every prefix match
    }
    if (score < best_score) {
      best_score = score;
      best = candidate;
    }
  }
  return best;
}

void check_keys(const json& object, std::span<const std::string_view> valid, const Where& where) {
  for (const auto& [key, value] : object.items()) {
    if (std::find(valid.begin(), valid.end(), key) != valid.end()) continue;
    std::string list;
    for (std::string_view v : valid) list += (list.empty() ? "" : ", ") + std::string(v);
    const std::string_view near = nearest_name(key, valid);
    std::string shown = text::quoted(key);
    shown.front() = shown.back() = '"';
    fail(where, "unknown key " + shown + (near.empty() ? std::string() : "; did you mean \"" + std::string(near) + "\"?") +
                    " (known keys: " + list + ")");
  }
}

double number(const json& object, std::string_view key, const Where& where) {
  const json& v = member(object, key, where);
  if (!v.is_number()) fail(where, "key \"" + std::string(key) + "\" must be a number, got " + describe(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(where, "key \"" + std::string(key) + "\" must be a finite number");
  return d;
}

long long whole_number(const json& object, std::string_view key, long long low, long long high, const Where& where) {
  const json& v = member(object, key, where);
  const double d = v.is_number() ? v.get<double>() : std::nan("");
  if (!v.is_number() || std::floor(d) != d)
    fail(where, "key \"" + std::string(key) + "\" must be a whole number, got " + describe(v));
  if (!(d >= static_cast<double>(low) && d <= static_cast<double>(high)))
    fail(where, "key \"" + std::string(key) + "\" = " + text::number_text(d) + " is out of range; expected " +
                    std::to_string(low) + " to " + std::to_string(high));
  return static_cast<long long>(d);
}

std::string string(const json& object, std::string_view key, const Where& where) {
  const json& v = member(object, key, where);
  if (!v.is_string()) fail(where, "key \"" + std::string(key) + "\" must be a string, got " + describe(v));
  return v.get<std::string>();
}

std::size_t matrix_rows(const json& object, std::string_view key, std::size_t cols,
                        std::initializer_list<std::size_t> row_counts) {
  const auto found = object.find(key);
  if (found == object.end() || !found->is_array()) return 0;
  for (std::size_t rows : row_counts) {
    if (found->size() == rows * cols) return rows;
    if (found->size() == rows && !found->empty() && (*found)[0].is_array()) return rows;
  }
  return 0;
}

std::vector<double> matrix(const json& object, std::string_view key, std::size_t rows, std::size_t cols,
                           const Where& where, bool column_major) {
  const json& v = member(object, key, where);
  const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
  const std::string expected = "; expected a " + shape + " matrix: " + std::to_string(rows * cols) +
                               " numbers, or " + std::to_string(rows) + " lists of " + std::to_string(cols);
  if (!v.is_array()) fail(where, "key \"" + std::string(key) + "\" is " + describe(v) + expected);
  std::vector<double> out(rows * cols);
  const bool nested = v.size() == rows && !v.empty() && v[0].is_array();
  if (!nested && v.size() != rows * cols) fail(where, "key \"" + std::string(key) + "\" is " + describe(v) + expected);
  for (std::size_t r = 0; r < rows; ++r) {
    if (nested && !(v[r].is_array() && v[r].size() == cols))
      fail(where, "key \"" + std::string(key) + "\" row " + std::to_string(r) + " is " + describe(v[r]) + expected);
    for (std::size_t c = 0; c < cols; ++c) {
      const json& e = nested ? v[r][c] : column_major ? v[c * rows + r] : v[r * cols + c];
      if (!e.is_number() || !std::isfinite(e.get<double>()))
        fail(where, "key \"" + std::string(key) + "\" entry (" + std::to_string(r) + ", " + std::to_string(c) + ") is " +
                        describe(e) + "; expected a finite number");
      out[r * cols + c] = e.get<double>();
    }
  }
  return out;
}

}  // namespace pointvis::json_fields
