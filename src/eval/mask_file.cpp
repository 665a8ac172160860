// Mask files: one "0" or "1" per line, the exchange format with external operators (Open3D's HPR
// driver in bench/accuracy) and the output of `pointvis visible --mask`.
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "core/huge_array.h"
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
    // The common line, "0\n" or "1\n" after no blank line, without the general path's trimming.
    if (pos + 1 < bytes.size() && bytes[pos + 1] == std::byte{'\n'} && blank_run_start < 0 &&
        (bytes[pos] == std::byte{'0'} || bytes[pos] == std::byte{'1'})) {
      mask.push_back(bytes[pos] == std::byte{'1'} ? 1 : 0);
      pos += 2;
      continue;
    }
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
    // The error's location is built only for an error: it copies the path.
    auto where = [&] {
      ErrorLocation at = in_file(path);
      at.line = line;
      at.byte_offset = static_cast<std::int64_t>(first);
      return at;
    };
    if (blank_run_start >= 0) {
      ErrorLocation at = where();
      at.line = blank_run_start;
      at.byte_offset = -1;
      throw_bad_input(at, "blank line before the mask ends; expected one 0 or 1 per point on every line");
    }
    const auto c = static_cast<char>(bytes[first]);
    if (end - first != 1 || (c != '0' && c != '1')) {
      std::string message = "'";
      for (std::size_t k = first; k < std::min(end, first + 20); ++k) message += static_cast<char>(bytes[k]);
      message += "' is not a mask value; expected 0 or 1";
      throw_bad_input(where(), message);
    }
    mask.push_back(c == '1' ? 1 : 0);
  }
  return mask;
}

namespace {

// Two bytes per point written by index (a loop the compiler vectorises), not appended.
void fill_mask_text(std::span<const std::uint8_t> mask, char* out) {
  for (std::size_t i = 0; i < mask.size(); ++i) {
    out[2 * i] = static_cast<char>('0' + (mask[i] != 0));
    out[2 * i + 1] = '\n';
  }
}

}  // namespace

void write_mask_file(const std::string& path, std::span<const std::uint8_t> mask) {
  // Into a HugeArray: a fresh 2 MB string costs more in page faults than the loop (huge_array.h).
  detail::HugeArray<char> text;
  text.resize_for_overwrite(2 * mask.size());
  fill_mask_text(mask, text.data());
  write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

std::string mask_file_text(std::span<const std::uint8_t> mask) {
  std::string text(2 * mask.size(), '\0');
  fill_mask_text(mask, text.data());
  return text;
}

std::string pack_mask_bits(std::span<const std::uint8_t> mask) {
  const std::size_t n = mask.size();
  std::string bytes((n + 7) / 8, '\0');
  // Eight points per byte, branch-free: the mask of a view is about half ones, in no pattern.
  // The eight entries are read as one 64-bit word; each nonzero byte sets its top bit (adding 0x7f
  // to its low seven bits carries into it), and one multiplication gathers the eight top bits:
  // bit k of the product's top byte is byte k's (the partial products below it reach bit 55 at
  // most, with no carries).
  const std::size_t whole = n / 8;
  constexpr std::uint64_t kLow7 = 0x7F7F7F7F7F7F7F7FULL, kTop = 0x8080808080808080ULL, kGather = 0x0102040810204080ULL;
  for (std::size_t b = 0; b < whole; ++b) {
    const std::uint8_t* m = mask.data() + 8 * b;
    std::uint64_t word = 0;
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(&word, m, sizeof word);
    } else {
      for (unsigned k = 0; k < 8; ++k) word |= std::uint64_t{m[k]} << (8 * k);
    }
    const std::uint64_t tops = (((word & kLow7) + kLow7) | word) & kTop;
    bytes[b] = static_cast<char>(((tops >> 7) * kGather) >> 56);
  }
  for (std::size_t i = 8 * whole; i < n; ++i)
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
