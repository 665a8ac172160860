// Internal: an enum's words as one table of {name, value} rows, read both ways: lookup (the value
// a reader takes a word for), name_of (the word a writer or a report prints for a value) and
// names_of (the "a, b or c" of a message) all read the same rows, so that what is written is what
// is read back. A row's name is a std::string_view, or a C string literal where the caller hands
// out a const char*.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace pointvis {

/// The value `name` stands for in `table`, or nullopt.
template <class Name, class T, std::size_t N>
constexpr std::optional<T> lookup(std::string_view name, const std::pair<Name, T> (&table)[N]) {
  for (const auto& [key, value] : table)
    if (std::string_view(key) == name) return value;
  return std::nullopt;
}

/// The name of `value`: its first row's (rows after it may hold synonyms a reader accepts).
/// `unknown` for a value no row has: an enum variable can hold a number none of its enumerators has.
template <class Name, class T, std::size_t N>
constexpr Name name_of(T value, const std::pair<Name, T> (&table)[N], Name unknown = "?") {
  for (const auto& [key, v] : table)
    if (v == value) return key;
  return unknown;
}

/// "a, b or c": the names of `table`, for "expected ..." in a message.
template <class Name, class T, std::size_t N>
std::string names_of(const std::pair<Name, T> (&table)[N]) {
  std::string out;
  for (std::size_t k = 0; k < N; ++k) out.append(k == 0 ? "" : k + 1 == N ? " or " : ", ").append(table[k].first);
  return out;
}

}  // namespace pointvis
