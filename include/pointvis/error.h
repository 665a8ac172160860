// The one exception type for bad data and bad arguments (STYLE.md habit 5).
// Programmer errors (broken preconditions inside the library) are assertions, not this.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace pointvis {

/// What kind of failure: lets the CLI map errors to distinct exit codes.
enum class ErrorKind {
  bad_input,     ///< a file or array the caller gave is unreadable, malformed or holds invalid values
  bad_argument,  ///< a setting, camera or option is out of range or contradictory
  write_failed,  ///< an output could not be written
};

/// Where in an input the problem is; any field may be unknown (-1 / empty).
struct ErrorLocation {
  std::string file;             ///< path, or a name such as "<camera json>"
  std::int64_t line = -1;       ///< 1-based text line
  std::int64_t column = -1;     ///< 1-based column (byte) within `line`, for text
  std::int64_t element = -1;    ///< 0-based element index (vertex, face, point, view)
  std::string element_name;     ///< "vertex", "face", "point", "camera" ...
  std::int64_t byte_offset = -1;
};

/// Thrown for every bad input, bad argument and failed write. `what()` reads like
/// "dragon.ply: vertex 17 (byte 1234): coordinate y is NaN; expected a finite number", or for text
/// "cloud.xyz:12:7: column 3 (z) 'abc' is not a number".
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, ErrorLocation where, const std::string& message);
  ErrorKind kind() const noexcept { return kind_; }
  const ErrorLocation& where() const noexcept { return where_; }
  /// The message without the location prefix.
  const std::string& message() const noexcept { return message_; }

 private:
  ErrorKind kind_;
  ErrorLocation where_;
  std::string message_;
};

/// A location that names only a file (or source).
inline ErrorLocation in_file(std::string file) {
  ErrorLocation w;
  w.file = std::move(file);
  return w;
}

/// A location that names one element of a file (or source): "cloud.ply: point 17".
inline ErrorLocation at_element(std::string file, std::string element_name, std::int64_t element) {
  ErrorLocation w = in_file(std::move(file));
  w.element = element;
  w.element_name = std::move(element_name);
  return w;
}

/// Shorthands used throughout the library.
[[noreturn]] void throw_bad_input(ErrorLocation where, const std::string& message);
[[noreturn]] void throw_bad_argument(const std::string& message);
[[noreturn]] void throw_write_failed(const std::string& file, const std::string& message);

}  // namespace pointvis
