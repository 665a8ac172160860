#include "pointvis/error.h"

#include <utility>

namespace pointvis {
namespace {

// "file:line:column: vertex 17 (byte 1234)"; each part only when known.
std::string format_location(const ErrorLocation& w) {
  std::string s = w.file;
  if (w.line >= 0) s.append(":").append(std::to_string(w.line));
  if (w.line >= 0 && w.column >= 0) s.append(":").append(std::to_string(w.column));
  std::string detail;
  if (w.element >= 0)
    detail.append(w.element_name.empty() ? "element" : w.element_name).append(" ").append(std::to_string(w.element));
  if (w.byte_offset >= 0) {
    if (!detail.empty()) detail.append(" ");
    detail.append("(byte ").append(std::to_string(w.byte_offset)).append(")");
  }
  if (!detail.empty()) {
    if (!s.empty()) s.append(": ");
    s.append(detail);
  }
  return s;
}

std::string full_message(const ErrorLocation& w, const std::string& message) {
  auto where = format_location(w);
  return where.empty() ? message : where + ": " + message;
}

}  // namespace

Error::Error(ErrorKind kind, ErrorLocation where, const std::string& message)
    : std::runtime_error(full_message(where, message)), kind_(kind), where_(std::move(where)), message_(message) {}

void throw_bad_input(ErrorLocation where, const std::string& message) {
  throw Error(ErrorKind::bad_input, std::move(where), message);
}

void throw_bad_argument(const std::string& message) { throw Error(ErrorKind::bad_argument, {}, message); }

void throw_write_failed(const std::string& file, const std::string& message) {
  ErrorLocation w;
  w.file = file;
  throw Error(ErrorKind::write_failed, std::move(w), message);
}

}  // namespace pointvis
