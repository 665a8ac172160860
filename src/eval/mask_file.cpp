// Mask files: one "0" or "1" per line, the exchange format with external operators (Open3D's HPR
// driver in bench/accuracy) and the output of `pointvis visible --mask`.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/io.h"

namespace pointvis {

std::vector<std::uint8_t> read_mask_file(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  std::vector<std::uint8_t> mask;
  mask.reserve(bytes.size() / 2);
  std::size_t pos = 0;
  std::int64_t line = 0;
  std::int64_t blank_run_start = -1;  // first line of the current run of blank lines
  while (pos < bytes.size()) {
    ++line;
    const std::size_t begin = pos;
    while (pos < bytes.size() && bytes[pos] != std::byte{'\n'}) ++pos;
    std::size_t end = pos;
    if (pos < bytes.size()) ++pos;  // the newline
    std::size_t first = begin;
    while (first < end && (bytes[first] == std::byte{' '} || bytes[first] == std::byte{'\t'})) ++first;
    while (end > first && (bytes[end - 1] == std::byte{' '} || bytes[end - 1] == std::byte{'\t'} ||
                           bytes[end - 1] == std::byte{'\r'}))
      --end;
    if (first == end) {
      if (blank_run_start < 0) blank_run_start = line;
      continue;
    }
    ErrorLocation where = in_file(path);
    where.line = line;
    where.byte_offset = static_cast<std::int64_t>(first);
    if (blank_run_start >= 0) {
      where.line = blank_run_start;
      where.byte_offset = -1;
      throw_bad_input(where, "blank line before the mask ends; expected one 0 or 1 per point on every line");
    }
    const auto c = static_cast<char>(bytes[first]);
    if (end - first != 1 || (c != '0' && c != '1')) {
      std::string message = "'";
      for (std::size_t k = first; k < std::min(end, first + 20); ++k) message += static_cast<char>(bytes[k]);
      message += "' is not a mask value; expected 0 or 1";
      throw_bad_input(where, message);
    }
    mask.push_back(c == '1' ? 1 : 0);
  }
  return mask;
}

void write_mask_file(const std::string& path, std::span<const std::uint8_t> mask) {
  std::string text;
  text.reserve(2 * mask.size());
  for (std::uint8_t v : mask) text += v ? "1\n" : "0\n";
  write_file_atomic(path, text);
}

std::string pack_mask_bits(std::span<const std::uint8_t> mask) {
  const std::size_t n = mask.size();
  std::string bytes((n + 7) / 8, '\0');
  for (std::size_t i = 0; i < n; ++i)
    if (mask[i]) bytes[i / 8] = static_cast<char>(static_cast<unsigned char>(bytes[i / 8]) | (1u << (i % 8)));
  return bytes;
}

std::vector<std::uint8_t> unpack_mask_bits(std::span<const std::byte> bytes, std::size_t points, const std::string& source) {
  if (bytes.size() != (points + 7) / 8)
    throw_bad_input(in_file(source), "holds " + std::to_string(bytes.size()) + " bytes; a bit mask of " +
                                         std::to_string(points) + " points is " + std::to_string((points + 7) / 8));
  std::vector<std::uint8_t> mask(points);
  for (std::size_t i = 0; i < points; ++i) mask[i] = (std::to_integer<unsigned>(bytes[i / 8]) >> (i % 8)) & 1u;
  return mask;
}

}  // namespace pointvis
