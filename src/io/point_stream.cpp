// Chunked point readers (include/pointvis/point_stream.h).
//
// The rules of the whole-file readers are not restated here: a chunk of PLY records is handed to
// read_ply_bytes behind a header that declares just those records (the same properties, types and
// encoding), and a chunk of XYZ lines to read_text_columns_bytes behind the file's own first lines,
// so that values, checks and messages are
// theirs; an error they report about the chunk is moved back to the file's own vertex index, line
// and byte offset. The PLY and LAS headers are parsed by ply_read.cpp's and las_read.cpp's own
// parsers (ply_layout.h, las_layout.h). LAS records are simple enough to decode here, with
// read_las's arithmetic (integer * scale + (offset - origin), in double, then rounded to float).
#include "pointvis/point_stream.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <utility>

#include "chunk_frame.h"
#include "core/name_table.h"
#include "las_layout.h"
#include "ply_layout.h"
#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "read_file.h"

namespace pointvis {
namespace {

constexpr std::size_t kHeaderProbe = 64 * 1024;          // bytes read at a time to find a PLY header's end
constexpr std::size_t kMaxPlyHeader = 64 * 1024 * 1024;  // no real header comes near this
constexpr std::size_t kTextBlock = 4 * 1024 * 1024;      // text read at a time
constexpr std::size_t kLasHeaderProbe = 375;             // a LAS 1.4 header

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string_view as_text(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

// An error a whole-file reader gave about a piece of the file, told about the file: its element
// index, line and byte offset moved by the piece's place (unknown fields stay unknown).
struct Shift {
  std::int64_t element = 0, line = 0, byte = 0;
};
[[noreturn]] void rethrow_shifted(const Error& e, const Shift& shift, const std::string& message) {
  ErrorLocation where = e.where();
  if (where.element >= 0) where.element += shift.element;
  if (where.line >= 0) where.line += shift.line;
  if (where.byte_offset >= 0) where.byte_offset += shift.byte;
  throw Error(e.kind(), std::move(where), message);
}

template <class T>
T load_le(const std::byte* p) {
  std::array<std::byte, sizeof(T)> raw;
  std::memcpy(raw.data(), p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  return std::bit_cast<T>(raw);
}

// XYZ text's blanks (xyz.cpp): a '\r' ends a line there, it is not a blank.
constexpr bool is_xyz_blank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }

bool is_xyz_data_line(std::string_view line) {
  std::size_t first = 0;
  while (first < line.size() && is_xyz_blank(line[first])) ++first;
  if (first == line.size()) return false;
  const std::string_view content = line.substr(first);
  return !(content[0] == '#' || content.starts_with("//"));
}

}  // namespace

const char* point_file_format_name(PointFileFormat format) {
  static constexpr std::pair<const char*, PointFileFormat> kNames[] = {{"binary PLY", PointFileFormat::ply_binary},
                                                                       {"ascii PLY", PointFileFormat::ply_ascii},
                                                                       {"LAS", PointFileFormat::las},
                                                                       {"XYZ text", PointFileFormat::xyz}};
  return name_of(format, kNames);
}

void CoordinateBounds::widen(const Vec3d& w) {
  if (std::isfinite(w.x)) lo.x = std::min(lo.x, w.x), hi.x = std::max(hi.x, w.x);
  if (std::isfinite(w.y)) lo.y = std::min(lo.y, w.y), hi.y = std::max(hi.y, w.y);
  if (std::isfinite(w.z)) lo.z = std::min(lo.z, w.z), hi.z = std::max(hi.z, w.z);
}

Vec3d origin_for_bounds(const PointFileInfo& info, const CoordinateBounds& b) {
  if (info.format != PointFileFormat::las) {
    // choose_origin looks at each axis's smallest and largest finite coordinate only.
    const Vec3d corners[2] = {b.lo, b.hi};
    return choose_origin(corners);
  }
  const double lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
  const double scale[3] = {info.las_scale.x, info.las_scale.y, info.las_scale.z};
  double origin[3] = {0, 0, 0};
  for (std::size_t k = 0; k < 3; ++k)
    if (lo[k] <= hi[k]) origin[k] = las_origin_for_axis(lo[k], hi[k], scale[k]);
  return {origin[0], origin[1], origin[2]};
}

// ---- the reader's state ----------------------------------------------------------------------------

struct PointChunkReader::State {
  PointFileInfo info;
  ReadFile file;
  PlyVertexLayout ply;
  Vec3d las_shift{};  // offset - origin, per axis
  CoordinateBounds bounds;
  std::vector<std::byte> buffer;  // binary: synthetic header + records
  std::uint64_t next_point = 0, end_point = 0;

  // Text: the bytes [text_begin, text_end) of `text` are the file from text_pos - (text_end - text_begin).
  std::vector<char> text;
  std::size_t text_begin = 0, text_end = 0;
  std::uint64_t text_pos = 0;  // file offset of the next byte to read into `text`
  bool text_eof = false;
  std::int64_t line = 1;        // line number of the line at text_begin
  bool ply_skipped = false;     // ascii PLY: the lines of the elements before 'vertex' are behind us
  // XYZ: the file's lines up to and including its first data line (a header, comments): they
  // decide the columns, so every block is parsed behind them, as read_xyz parses the whole file.
  std::string xyz_prefix;
  std::int64_t xyz_prefix_lines = 0;

  explicit State(const std::string& path) : file(path) {}

  void reset_text(std::uint64_t start, std::int64_t first_line) {
    text_begin = text_end = 0;
    text_pos = start;
    text_eof = false;
    line = first_line;
  }
  // More bytes after text_end; false at the end of the file.
  bool read_more() {
    if (text_eof) return false;
    if (text_begin > 0) {
      std::memmove(text.data(), text.data() + text_begin, text_end - text_begin);
      text_end -= text_begin;
      text_begin = 0;
    }
    if (text.size() - text_end < kTextBlock / 2) text.resize(std::max(kTextBlock, 2 * text.size()));
    const std::size_t got =
        file.read_at(text_pos, std::as_writable_bytes(std::span<char>(text.data() + text_end, text.size() - text_end)));
    text_pos += got;
    text_end += got;
    if (got == 0) text_eof = true;
    return got > 0;
  }
};

namespace {

using State = PointChunkReader::State;

// ---- opening ----------------------------------------------------------------------------------------

void open_ply(State& s) {
  // The header is whatever comes before the first line whose first word is end_header, inclusive.
  std::vector<std::byte> head;
  std::size_t scanned = 0, header_end = 0;
  bool checked_magic = false;
  while (header_end == 0 && head.size() < kMaxPlyHeader) {
    const std::size_t old = head.size();
    head.resize(old + kHeaderProbe);
    const std::size_t got = s.file.read_at(old, std::span<std::byte>(head).subspan(old));
    head.resize(old + got);
    if (!checked_magic && head.size() >= 4) {
      checked_magic = true;
      if (as_text(head).substr(0, 3) != "ply") break;  // the parser below names the problem
    }
    const std::string_view text = as_text(head);
    while (header_end == 0) {
      const std::size_t eol = text.find('\n', scanned);
      if (eol == std::string_view::npos) break;
      std::string_view line = text.substr(scanned, eol - scanned);
      const std::size_t first = line.find_first_not_of(" \t\r");
      if (first != std::string_view::npos) {
        line.remove_prefix(first);
        const std::size_t stop = line.find_first_of(" \t\r");
        if (line.substr(0, stop) == "end_header") header_end = eol + 1;
      }
      scanned = eol + 1;
    }
    if (got == 0) break;
  }
  if (header_end != 0) head.resize(header_end);
  s.ply = ply_vertex_layout(head, s.info.path);  // the parser's own errors for a bad or missing header
  const PlyVertexLayout& p = s.ply;
  s.info.point_count = p.vertex_count;
  s.info.has_normals = p.has_normals;
  auto refuse = [&](const std::string& why) {
    throw_bad_input(in_file(s.info.path), why + "; the chunked reader needs records it can find without reading the "
                                                "file before them (convert the file with pointvis or read it whole)");
  };
  if (p.has_lists) refuse("the vertex element has a list property");
  if (p.format == PlyFormat::ascii) {
    s.info.format = PointFileFormat::ply_ascii;
    s.info.data_offset = p.payload_offset;
    return;
  }
  s.info.format = PointFileFormat::ply_binary;
  if (!p.fixed_before) refuse("an element with a list property comes before the vertex element");
  const std::uint64_t size = s.info.file_size;
  if (p.bytes_before > size || p.payload_offset > size - p.bytes_before) {
    ErrorLocation where = in_file(s.info.path);
    where.byte_offset = static_cast<std::int64_t>(size);
    throw_bad_input(where, "truncated: the elements before 'vertex' need " +
                               (p.bytes_before == std::numeric_limits<std::uint64_t>::max()
                                    ? std::string("more bytes than any file holds")
                                    : std::to_string(p.bytes_before) + " bytes from byte " + std::to_string(p.payload_offset)) +
                               " but the file ends at byte " + std::to_string(size) + "; expected the complete payload");
  }
  s.info.data_offset = p.payload_offset + p.bytes_before;
  s.info.record_size = static_cast<std::uint32_t>(p.record_size);
  const std::uint64_t available = size - s.info.data_offset;
  if (p.record_size > 0 && p.vertex_count > available / p.record_size) {
    // read_ply's message for a vertex element the file cannot hold.
    const std::uint64_t first_missing = available / p.record_size;
    ErrorLocation where = in_file(s.info.path);
    where.element_name = "vertex";
    where.element = static_cast<std::int64_t>(first_missing);
    where.byte_offset = static_cast<std::int64_t>(s.info.data_offset + first_missing * p.record_size);
    throw_bad_input(where, "truncated: vertex " + std::to_string(first_missing) + " of the " +
                               std::to_string(p.vertex_count) + " the header declares needs " +
                               std::to_string(p.record_size) + " bytes from byte " +
                               std::to_string(s.info.data_offset + first_missing * p.record_size) +
                               " but the file ends at byte " + std::to_string(size) + "; expected the complete payload");
  }
}

void open_las(State& s) {
  std::vector<std::byte> head(std::min<std::uint64_t>(s.info.file_size, kLasHeaderProbe));
  s.file.read_exactly(0, head);
  if (head.size() >= 100) {
    const std::uint64_t data_start = load_le<std::uint32_t>(head.data() + 96);
    const std::uint64_t wanted = std::min(s.info.file_size, std::max<std::uint64_t>(head.size(), data_start));
    if (wanted > head.size()) {
      const std::size_t old = head.size();
      head.resize(wanted);
      s.file.read_exactly(old, std::span<std::byte>(head).subspan(old));
    }
  }
  const LasHeaderInfo h = parse_las_header(head, s.info.path);
  const std::uint64_t start = h.offset_to_point_data, stride = h.point_record_length;
  const std::uint64_t available = s.info.file_size - start;
  const std::uint64_t complete = available / stride;
  if (h.point_count > complete) {
    // read_las's message for a file that cannot hold its points.
    ErrorLocation where = in_file(s.info.path);
    where.byte_offset = static_cast<std::int64_t>(start + complete * stride);
    where.element_name = "point";
    where.element = static_cast<std::int64_t>(complete);
    throw_bad_input(where, "truncated: the header claims " + std::to_string(h.point_count) + " points of " +
                               std::to_string(stride) + " bytes from byte " + std::to_string(start) + ", but only " +
                               std::to_string(available) + " bytes follow (" + std::to_string(complete) +
                               " complete records); expected the file to hold every record");
  }
  s.info.format = PointFileFormat::las;
  s.info.point_count = h.point_count;
  s.info.data_offset = start;
  s.info.record_size = h.point_record_length;
  s.info.las_scale = h.scale;
  s.info.las_offset = h.offset;
  s.info.las_bounds_min = h.bounds_min;
  s.info.las_bounds_max = h.bounds_max;
  // LasData::origin's rule on the header's bounds; point_stream.h says why and what checks it.
  s.info.origin = {las_origin_for_axis(h.bounds_min.x, h.bounds_max.x, h.scale.x),
                   las_origin_for_axis(h.bounds_min.y, h.bounds_max.y, h.scale.y),
                   las_origin_for_axis(h.bounds_min.z, h.bounds_max.z, h.scale.z)};
}

// The lines of the text at [text_begin, text_end) that end before `limit` lines or at the file's end.
// XYZ: a line ends at "\n", "\r\n" or a lone "\r". Returns the end of the line starting at `from`
// (the index of its terminator, or text_end at the end of the file) and sets `next` to the start of
// the following line, or returns npos when more bytes are needed to tell.
std::size_t xyz_line_end(const State& s, std::size_t from, std::size_t& next) {
  const char* begin = s.text.data();
  for (std::size_t i = from; i < s.text_end; ++i) {
    const char c = begin[i];
    if (c == '\n') {
      next = i + 1;
      return i;
    }
    if (c == '\r') {
      if (i + 1 < s.text_end) {
        next = begin[i + 1] == '\n' ? i + 2 : i + 1;
        return i;
      }
      if (s.text_eof) {
        next = i + 1;
        return i;
      }
      return std::string_view::npos;  // a '\n' may follow in bytes not read yet
    }
  }
  if (s.text_eof) {
    next = s.text_end;
    return s.text_end;
  }
  return std::string_view::npos;
}

// Finds the XYZ file's first lines up to its first point (read_xyz's rules decide which line that
// is: line 1 may be a header naming the columns), what the points hold, and the origin every chunk
// is made relative to (read_xyz picks one from the coordinates when they are too large for floats;
// here the first point's decides, as no reader of chunks sees every point first).
void open_xyz(State& s) {
  s.info.format = PointFileFormat::xyz;
  s.info.count_known = false;
  s.reset_text(0, 1);
  std::size_t at = 0;
  std::int64_t line = 1;
  for (;;) {
    std::size_t next = 0;
    const std::size_t end = xyz_line_end(s, at, next);
    if (end == std::string_view::npos) {
      s.read_more();  // text_begin stays 0 here, so `at` keeps pointing at the same byte
      continue;
    }
    if (at >= s.text_end) break;  // the end of the file and no data line: an empty cloud
    s.xyz_prefix.append(s.text.data() + at, end - at);
    s.xyz_prefix += '\n';
    if (is_xyz_data_line(std::string_view(s.text.data() + at, end - at))) {
      const PointCloud first =
          read_text_columns_bytes(std::as_bytes(std::span<const char>(s.xyz_prefix)), s.info.path);
      if (first.size() == 1) {
        s.info.has_normals = first.has_normals();
        s.info.origin = first.origin;
        s.xyz_prefix_lines = line;
        s.info.data_offset = at;  // text_begin is 0 and the text started at byte 0
        break;
      }
    }
    at = next;
    ++line;
  }
  if (s.xyz_prefix_lines == 0) {  // no point at all: the blocks start at the end
    s.xyz_prefix.clear();
    s.info.data_offset = s.info.file_size;
  }
}

// ---- chunks -----------------------------------------------------------------------------------------

std::string synthetic_ply_header(const PlyVertexLayout& p, std::uint64_t count) {
  std::string h = ply_header_start(p.format) + "element vertex " + std::to_string(count) + "\n";
  for (std::size_t k = 0; k < p.property_types.size(); ++k)
    (((h += "property ") += ply_type_name(p.property_types[k])) += ' ') += p.property_names[k] + "\n";
  h += "end_header\n";
  return h;
}

// A piece of the file through read_ply_bytes, in the file's frame (chunk_frame.h).
PlyData read_ply_in_frame(State& s, std::span<const std::byte> bytes) {
  ChunkFrame frame{s.info.origin, s.bounds};
  PlyData data = read_ply_bytes_in_frame(bytes, s.info.path, frame);
  s.bounds = frame.bounds;
  return data;
}

void take_ply(PlyData&& data, PointChunk& chunk) {
  chunk.positions = std::move(data.points.positions);
  chunk.normals = std::move(data.points.normals);
}

// The general path: the records behind a header of their own, through read_ply_bytes.
void decode_binary_ply(State& s, PointChunk& chunk, std::uint64_t count) {
  const std::string header = synthetic_ply_header(s.ply, count);
  const std::size_t stride = s.ply.record_size;
  s.buffer.resize(header.size() + static_cast<std::size_t>(count) * stride);
  std::memcpy(s.buffer.data(), header.data(), header.size());
  const std::uint64_t at = s.info.data_offset + s.next_point * stride;
  s.file.read_exactly(at, std::span<std::byte>(s.buffer).subspan(header.size()));
  try {
    take_ply(read_ply_in_frame(s, s.buffer), chunk);
  } catch (const Error& e) {
    rethrow_shifted(e, {static_cast<std::int64_t>(s.next_point), 0, static_cast<std::int64_t>(at) - static_cast<std::int64_t>(header.size())},
                    e.message());
  }
}

// x y z (and nx ny nz) as three adjacent float32 in this machine's byte order: then a record's
// floats are its bytes, which is what read_ply's own fast path copies too.
bool packed_floats(const PlyVertexLayout& p, const std::array<PlyVertexLayout::Field, 3>& f) {
  const bool native = (p.format == PlyFormat::binary_little_endian) == (std::endian::native == std::endian::little);
  return native && f[0].type == ScalarType::float32 && f[1].type == ScalarType::float32 &&
         f[2].type == ScalarType::float32 && f[1].offset == f[0].offset + 4 && f[2].offset == f[0].offset + 8;
}

// Whether any value would fail read_ply's checks (non-finite coordinate; non-finite or zero
// normal): IEEE bit tests, branch-free, over a chunk just read.
bool any_suspect(const std::vector<Vec3f>& positions, const std::vector<Vec3f>& normals) {
  constexpr std::uint32_t kExponent = 0x7f800000u, kMagnitude = 0x7fffffffu;
  auto non_finite = [](std::uint32_t bits) { return (bits & kExponent) == kExponent; };
  bool suspect = false;
  // The tests into locals first, then a bitwise or: no branch per value (clang warns on `|`
  // between calls).
  for (const Vec3f& p : positions) {
    const bool bad_x = non_finite(std::bit_cast<std::uint32_t>(p.x)), bad_y = non_finite(std::bit_cast<std::uint32_t>(p.y)),
               bad_z = non_finite(std::bit_cast<std::uint32_t>(p.z));
    suspect |= bad_x | bad_y | bad_z;
  }
  for (const Vec3f& n : normals) {
    const std::uint32_t x = std::bit_cast<std::uint32_t>(n.x), y = std::bit_cast<std::uint32_t>(n.y),
                        z = std::bit_cast<std::uint32_t>(n.z);
    const bool bad_x = non_finite(x), bad_y = non_finite(y), bad_z = non_finite(z), zero = ((x | y | z) & kMagnitude) == 0;
    suspect |= bad_x | bad_y | bad_z | zero;
  }
  return suspect;
}

void next_binary_ply(State& s, PointChunk& chunk, std::uint64_t count) {
  const PlyVertexLayout& p = s.ply;
  if (!packed_floats(p, p.position) || (p.has_normals && !packed_floats(p, p.normal))) return decode_binary_ply(s, chunk, count);
  // The common layouts, straight into the chunk's own arrays (kept from chunk to chunk, so nothing
  // is allocated or zero-filled per chunk); a chunk with a suspect value goes the general way,
  // which reports it in read_ply's words.
  const std::size_t n = static_cast<std::size_t>(count), stride = p.record_size;
  const std::uint64_t at = s.info.data_offset + s.next_point * stride;
  chunk.positions.resize(n);
  chunk.normals.resize(p.has_normals ? n : 0);
  if (stride == sizeof(Vec3f) && p.position[0].offset == 0) {
    s.file.read_exactly(at, std::as_writable_bytes(std::span<Vec3f>(chunk.positions)));
  } else {
    s.buffer.resize(n * stride);
    s.file.read_exactly(at, s.buffer);
    const std::byte* r = s.buffer.data();
    for (std::size_t i = 0; i < n; ++i, r += stride) {
      std::memcpy(&chunk.positions[i], r + p.position[0].offset, sizeof(Vec3f));
      if (p.has_normals) std::memcpy(&chunk.normals[i], r + p.normal[0].offset, sizeof(Vec3f));
    }
  }
  if (any_suspect(chunk.positions, chunk.normals)) decode_binary_ply(s, chunk, count);
}

void next_ascii_ply(State& s, PointChunk& chunk, std::uint64_t count) {
  // Ascii PLY lines end at '\n' (read_ply's LineReader); every record is one line.
  auto next_line_end = [&](std::size_t from) -> std::size_t {
    for (;;) {
      // memchr on an empty range still needs a valid pointer, which an empty buffer's data() is not.
      const char* found = s.text_end > from
                              ? static_cast<const char*>(std::memchr(s.text.data() + from, '\n', s.text_end - from))
                              : nullptr;
      if (found != nullptr) return static_cast<std::size_t>(found - s.text.data());
      const std::size_t begin_before = s.text_begin;
      if (!s.read_more()) return s.text_end > from ? s.text_end : std::string_view::npos;
      from -= begin_before - s.text_begin;  // read_more moved the bytes to the front
    }
  };
  if (!s.ply_skipped) {
    s.reset_text(s.ply.payload_offset, s.ply.payload_first_line);
    for (std::uint64_t k = 0; k < s.ply.records_before; ++k) {
      const std::size_t end = next_line_end(s.text_begin);
      if (end == std::string_view::npos) {
        ErrorLocation where = in_file(s.info.path);
        where.line = s.line;
        throw_bad_input(where, "the file ends in the elements before 'vertex'; expected the records the header declares");
      }
      s.text_begin = std::min(end + 1, s.text_end);
      ++s.line;
    }
    s.ply_skipped = true;
  }
  // `end` is an index into s.text; next_line_end moves the unread bytes to the front when it reads
  // more, and returns indices in the new place.
  std::size_t end = s.text_begin;
  std::uint64_t lines = 0;
  for (; lines < count; ++lines) {
    const std::size_t found = next_line_end(end);
    if (found == std::string_view::npos) break;
    end = std::min(found + 1, s.text_end);
  }
  if (lines < count) {
    const std::uint64_t have = s.next_point + lines;
    ErrorLocation where = in_file(s.info.path);
    where.line = s.line + static_cast<std::int64_t>(lines);
    where.element_name = "vertex";
    where.element = static_cast<std::int64_t>(have);
    throw_bad_input(where, "the file ends after " + std::to_string(have) + " of the " + std::to_string(s.ply.vertex_count) +
                               " vertex records the header declares; expected one record per line");
  }
  const std::string header = synthetic_ply_header(s.ply, count);
  std::string bytes = header;
  bytes.append(s.text.data() + s.text_begin, end - s.text_begin);
  const std::int64_t header_lines = static_cast<std::int64_t>(std::count(header.begin(), header.end(), '\n'));
  try {
    take_ply(read_ply_in_frame(s, std::as_bytes(std::span<const char>(bytes))), chunk);
  } catch (const Error& e) {
    rethrow_shifted(e, {static_cast<std::int64_t>(s.next_point), s.line - (header_lines + 1), 0}, e.message());
  }
  s.text_begin = end;
  s.line += static_cast<std::int64_t>(lines);
}

void next_las(State& s, PointChunk& chunk, std::uint64_t count) {
  const std::size_t stride = s.info.record_size;
  s.buffer.resize(static_cast<std::size_t>(count) * stride);
  s.file.read_exactly(s.info.data_offset + s.next_point * stride, s.buffer);
  chunk.positions.resize(static_cast<std::size_t>(count));
  chunk.normals.clear();
  const double scale[3] = {s.info.las_scale.x, s.info.las_scale.y, s.info.las_scale.z};
  const double shift[3] = {s.las_shift.x, s.las_shift.y, s.las_shift.z};
  std::int32_t lo[3] = {std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max(),
                        std::numeric_limits<std::int32_t>::max()};
  std::int32_t hi[3] = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min(),
                        std::numeric_limits<std::int32_t>::min()};
  const std::byte* records = s.buffer.data();
  for (std::size_t i = 0; i < count; ++i) {
    const std::byte* r = records + i * stride;
    std::int32_t v[3];
    for (std::size_t k = 0; k < 3; ++k) {
      v[k] = load_le<std::int32_t>(r + 4 * k);
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
    chunk.positions[i] = {static_cast<float>(v[0] * scale[0] + shift[0]), static_cast<float>(v[1] * scale[1] + shift[1]),
                          static_cast<float>(v[2] * scale[2] + shift[2])};
  }
  if (count == 0) return;
  // The world coordinates of the extreme integers (read_las's arithmetic, integer * scale + offset):
  // their min and max are the points' (the map is monotonic), which decide read_las's origin.
  const double offset[3] = {s.info.las_offset.x, s.info.las_offset.y, s.info.las_offset.z};
  double a[3], c[3];
  for (std::size_t k = 0; k < 3; ++k) {
    a[k] = static_cast<double>(lo[k]) * scale[k] + offset[k];
    c[k] = static_cast<double>(hi[k]) * scale[k] + offset[k];
  }
  s.bounds.widen({std::min(a[0], c[0]), std::min(a[1], c[1]), std::min(a[2], c[2])});
  s.bounds.widen({std::max(a[0], c[0]), std::max(a[1], c[1]), std::max(a[2], c[2])});
}

// Up to `count` data lines; false when the file has none left.
bool next_xyz(State& s, PointChunk& chunk, std::uint64_t count) {
  std::size_t at = s.text_begin;
  std::uint64_t found = 0;
  std::int64_t lines = 0, block_lines = 0;
  std::size_t block_end = s.text_begin;
  while (found < count) {
    std::size_t next = 0;
    const std::size_t end = xyz_line_end(s, at, next);
    if (end == std::string_view::npos) {
      const std::size_t begin_before = s.text_begin;
      s.read_more();
      at -= begin_before - s.text_begin;
      block_end -= begin_before - s.text_begin;
      continue;
    }
    if (at >= s.text_end) break;  // the end of the file
    if (is_xyz_data_line(std::string_view(s.text.data() + at, end - at))) {
      ++found;
      block_end = next;
      block_lines = lines + 1;
    }
    at = next;
    ++lines;
  }
  if (found == 0) {
    chunk.positions.clear();
    chunk.normals.clear();
    return false;
  }
  // The block, behind the file's first lines, so that read_text_columns_bytes reads it with the
  // columns they decide, as read_xyz would. The blocks start at the prefix's own data line, so its
  // point comes twice: the prefix's copy is dropped.
  std::string bytes = s.xyz_prefix;
  bytes.append(s.text.data() + s.text_begin, block_end - s.text_begin);
  try {
    ChunkFrame frame{s.info.origin, s.bounds};
    PointCloud cloud =
        read_text_columns_bytes_in_frame(std::as_bytes(std::span<const char>(bytes)), s.info.path, {}, frame);
    s.bounds = frame.bounds;
    if (s.xyz_prefix_lines > 0) {
      cloud.positions.erase(cloud.positions.begin());
      if (cloud.has_normals()) cloud.normals.erase(cloud.normals.begin());
    }
    chunk.positions = std::move(cloud.positions);
    chunk.normals = std::move(cloud.normals);
  } catch (const Error& e) {
    rethrow_shifted(e, {0, s.line - s.xyz_prefix_lines - 1, 0}, e.message());
  }
  s.line += block_lines;  // up to the last data line taken (comment lines after it come next time)
  s.text_begin = block_end;
  return true;
}

}  // namespace

// ---- the public reader --------------------------------------------------------------------------------

PointChunkReader::PointChunkReader(const std::string& path, const PointReadOptions& options)
    : state_(std::make_unique<State>(path)) {
  State& s = *state_;
  s.info.path = path;
  s.info.file_size = s.file.size();
  const std::string ext = lower_extension(path);
  if (ext == ".ply") open_ply(s);
  else if (ext == ".las") open_las(s);
  else if (ext == ".laz") throw_laz_unsupported(path);
  else if (ext == ".xyz") open_xyz(s);
  else
    throw_bad_input(in_file(path), (ext.empty() ? std::string("no file extension") : "unsupported extension '" + ext + "'") +
                                       " for reading in chunks; expected .ply, .las or .xyz");
  if (options.origin) s.info.origin = *options.origin;
  if (s.info.format == PointFileFormat::las) {
    s.las_shift = {s.info.las_offset.x - s.info.origin.x, s.info.las_offset.y - s.info.origin.y,
                   s.info.las_offset.z - s.info.origin.z};
  }
  select(0);
}

PointChunkReader::~PointChunkReader() = default;
PointChunkReader::PointChunkReader(PointChunkReader&&) noexcept = default;
PointChunkReader& PointChunkReader::operator=(PointChunkReader&&) noexcept = default;

const PointFileInfo& PointChunkReader::info() const { return state_->info; }
const CoordinateBounds& PointChunkReader::coordinate_bounds() const { return state_->bounds; }

void PointChunkReader::select(std::uint64_t first, std::uint64_t end) {
  State& s = *state_;
  const bool text = s.info.record_size == 0;
  if (text && first != 0)
    throw_bad_argument(s.info.path + ": a " + point_file_format_name(s.info.format) +
                       " file is read from its first point; only fixed-size records (binary PLY, LAS) can start at point " +
                       std::to_string(first));
  const std::uint64_t count = s.info.count_known ? s.info.point_count : std::numeric_limits<std::uint64_t>::max();
  s.next_point = std::min(first, count);
  s.end_point = std::max(s.next_point, std::min(end, count));
  if (text) {
    s.ply_skipped = false;
    if (s.info.format == PointFileFormat::xyz)
      s.reset_text(s.info.data_offset, std::max<std::int64_t>(s.xyz_prefix_lines, 1));
    else
      s.reset_text(0, 1);
  }
}

bool PointChunkReader::next(PointChunk& chunk, std::size_t max_points) {
  State& s = *state_;
  if (max_points == 0) throw_bad_argument("PointChunkReader::next: max_points must be at least 1");
  chunk.first = s.next_point;
  const std::uint64_t count = std::min<std::uint64_t>(max_points, s.end_point - s.next_point);
  if (count == 0) {
    chunk.positions.clear();
    chunk.normals.clear();
    return false;
  }
  switch (s.info.format) {
    case PointFileFormat::ply_binary: next_binary_ply(s, chunk, count); break;
    case PointFileFormat::ply_ascii: next_ascii_ply(s, chunk, count); break;
    case PointFileFormat::las: next_las(s, chunk, count); break;
    case PointFileFormat::xyz:
      if (!next_xyz(s, chunk, count)) {
        s.end_point = s.next_point;
        return false;
      }
      break;
  }
  s.next_point += chunk.size();
  if (s.info.record_size > 0) {
    // The chunk after the next one, read ahead by the system while this one is processed and the
    // next one read: the reads of a file on disk then overlap instead of each waiting in turn.
    const std::uint64_t ahead = s.next_point + count;
    if (ahead < s.end_point)
      s.file.will_need(s.info.data_offset + ahead * s.info.record_size,
                       std::min<std::uint64_t>(count, s.end_point - ahead) * s.info.record_size);
  }
  return true;
}

std::uint64_t count_points(const PointFileInfo& info) {
  if (info.count_known) return info.point_count;
  // XYZ text: data lines, with read_xyz's line ends and comment rules.
  ReadFile file(info.path);
  std::vector<char> block(kTextBlock);
  std::uint64_t offset = info.data_offset, count = 0;  // from the first point: a header is no point
  bool in_line = false, data = false, after_cr = false, slash = false;
  for (;;) {
    const std::size_t got = file.read_at(offset, std::as_writable_bytes(std::span<char>(block)));
    if (got == 0) break;
    offset += got;
    for (std::size_t i = 0; i < got; ++i) {
      const char c = block[i];
      if (after_cr) {
        after_cr = false;
        if (c == '\n') continue;  // the second byte of "\r\n"
      }
      if (c == '\n' || c == '\r') {
        count += data ? 1 : 0;
        in_line = data = slash = false;
        after_cr = c == '\r';
        continue;
      }
      if (in_line) {
        if (slash) {
          data = c != '/';
          slash = false;
          in_line = true;
        }
        continue;
      }
      if (is_xyz_blank(c)) continue;
      // The line's first non-blank byte decides: '#' and "//" start a comment.
      in_line = true;
      if (c == '#') data = false;
      else if (c == '/') {
        slash = true;
        data = true;  // a lone '/' is a (malformed) data line
      } else
        data = true;
    }
  }
  count += data ? 1 : 0;
  return count;
}

PointFileInfo inspect_point_file(const std::string& path) { return PointChunkReader(path).info(); }

}  // namespace pointvis
