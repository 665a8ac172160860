// Internal (src/io): reading JSON camera files through nlohmann-json, safely on untrusted input.
//
// - Parsing is depth-limited (kMaxJsonDepth) through nlohmann's parser callback: a 70,000-level
//   nesting fails at level 65 with a message instead of exhausting the stack later.
// - Every failure, nlohmann's own included (a number like 1e400 that overflows a double), is
//   Error(bad_input) naming the file and, where known, the byte offset, with at most 200
//   printable characters of nlohmann's wording.
// - Messages describe a value (describe()) instead of dumping it: a value from the file is never
//   put whole into a message.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pointvis/error.h"

namespace pointvis::json_fields {

using nlohmann::json;

inline constexpr int kMaxJsonDepth = 64;

/// Parses `text`; throws Error(bad_input) naming `source`.
json parse(std::string_view text, const std::string& source);
/// read_file_bytes(path), then parse.
json parse_file(const std::string& path);

/// "an object", "a list of 3 values", "the string 'abc'", "the number 1e+300", "true", "null".
std::string describe(const json& value);

/// Where a value is: the file, and the entry of a list ("camera 3", "frame 12") when inside one.
struct Where {
  explicit Where(std::string source_, std::int64_t element_ = -1, std::string element_name_ = {})
      : source(std::move(source_)), element(element_), element_name(std::move(element_name_)) {}
  std::string source;
  std::int64_t element;
  std::string element_name;
  ErrorLocation location() const;
};
[[noreturn]] void fail(const Where& where, const std::string& message);

/// The names of `object` that are not in `valid`: the first one is an error naming it and the
/// nearest valid name ("did you mean ...?"), and listing them all.
void check_keys(const json& object, std::span<const std::string_view> valid, const Where& where);
/// The name in `valid` nearest to `name` (ignoring case and '_'; a prefix counts as near), or ""
/// when none is near enough to suggest.
std::string_view nearest_name(std::string_view name, std::span<const std::string_view> valid);

/// object[key] as a finite number; errors name the key.
double number(const json& object, std::string_view key, const Where& where);
/// object[key] as a whole number in [low, high].
long long whole_number(const json& object, std::string_view key, long long low, long long high, const Where& where);
/// object[key] as a string.
std::string string(const json& object, std::string_view key, const Where& where);
/// object[key] as `rows` x `cols` finite numbers, row-major, given either flat (rows * cols
/// numbers) or nested (a list of `rows` lists of `cols`). `column_major` reads a flat list column by
/// column (Eigen's and Open3D's order).
std::vector<double> matrix(const json& object, std::string_view key, std::size_t rows, std::size_t cols,
                           const Where& where, bool column_major = false);
/// The row count of object[key] when it holds a rows x cols matrix for one of `row_counts`, flat or
/// nested (as matrix() reads it); 0 when it holds none of them.
std::size_t matrix_rows(const json& object, std::string_view key, std::size_t cols,
                        std::initializer_list<std::size_t> row_counts);

}  // namespace pointvis::json_fields
