// Leica PTS and delimited text with a column spec (include/pointvis/scan_io.h).
//
// Both are scanned over the whole file in memory with std::from_chars: no locale, no iostream per
// value, every token checked. A line is split once into a reused token array; each column then has
// a role fixed before the first data line, so the per-value work is one parse and one store.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"

namespace pointvis {
namespace {

using std::size_t;

// ---- lines and tokens -------------------------------------------------------------------------

constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

ErrorLocation at_line(const std::string& source, std::int64_t line) {
  ErrorLocation where;
  where.file = source;
  where.line = line;
  return where;
}

std::string quoted(std::string_view token) {
  constexpr size_t kShown = 40;
  std::string s(token.substr(0, kShown));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  if (token.size() > kShown) s += "...";
  return "'" + s + "'";
}

/// One line at a time; `content` has leading and trailing blanks removed.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& content) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    content = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    size_t first = 0;
    while (first < content.size() && is_blank(content[first])) ++first;
    content.remove_prefix(first);
    while (!content.empty() && is_blank(content.back())) content.remove_suffix(1);
    return true;
  }
  std::int64_t number() const { return number_; }
  size_t remaining_bytes() const { return pos_ >= text_.size() ? 0 : text_.size() - pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  std::int64_t number_ = 0;
};

bool is_skipped(std::string_view content) {
  return content.empty() || content[0] == '#' || content.starts_with("//");
}

/// Splits `line` into `tokens` (cleared first). Separators: runs of blanks, or one comma or
/// semicolon with blanks around it; an empty field (two separators in a row, or one at either end)
/// is an error.
void split(std::string_view line, std::vector<std::string_view>& tokens, const std::string& source,
           std::int64_t line_number) {
  tokens.clear();
  size_t i = 0;
  const size_t n = line.size();
  bool need_value = false;  // after a comma / semicolon
  while (true) {
    while (i < n && is_blank(line[i])) ++i;
    if (i == n) {
      if (need_value)
        throw_bad_input(at_line(source, line_number), "the line ends with a separator; expected a value after it");
      return;
    }
    if (line[i] == ',' || line[i] == ';') {
      if (tokens.empty() || need_value)
        throw_bad_input(at_line(source, line_number), "empty column " + std::to_string(tokens.size() + 1) +
                                                          "; expected a value before the '" + line[i] + "'");
      need_value = true;
      ++i;
      continue;
    }
    const size_t start = i;
    while (i < n && !is_blank(line[i]) && line[i] != ',' && line[i] != ';') ++i;
    tokens.push_back(line.substr(start, i - start));
    need_value = false;
  }
}

std::optional<double> parse_number(std::string_view token) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

bool all_numbers(std::span<const std::string_view> tokens) {
  return std::all_of(tokens.begin(), tokens.end(), [](std::string_view t) { return parse_number(t).has_value(); });
}

// ---- column roles -----------------------------------------------------------------------------

enum class Role : std::uint8_t { x, y, z, nx, ny, nz, r, g, b, intensity, skip, extra };

struct Column {
  Role role = Role::skip;
  std::string name;         ///< as the spec or header gives it (for messages and extras)
  size_t extra_index = 0;   ///< Role::extra and Role::intensity: index into PointCloud::extra
};

std::string lowercase(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::optional<Role> spec_role(std::string_view name) {
  static constexpr std::pair<std::string_view, Role> kNames[] = {
      {"x", Role::x},   {"y", Role::y},   {"z", Role::z}, {"nx", Role::nx}, {"ny", Role::ny},
      {"nz", Role::nz}, {"r", Role::r},   {"g", Role::g}, {"b", Role::b},   {"i", Role::intensity},
      {"_", Role::skip}};
  for (const auto& [text, role] : kNames)
    if (text == name) return role;
  return std::nullopt;
}

// Header names people write, case-insensitive: CloudCompare's "//X", "Nx", "Scalar_Intensity",
// PCL-style "normal_x", spelled-out colours.
std::optional<Role> header_role(std::string_view raw) {
  std::string name = lowercase(raw);
  if (name.starts_with("//")) name.erase(0, 2);
  if (name.starts_with("scalar_")) name.erase(0, 7);
  static constexpr std::pair<std::string_view, Role> kNames[] = {
      {"x", Role::x},          {"y", Role::y},          {"z", Role::z},           {"nx", Role::nx},
      {"ny", Role::ny},        {"nz", Role::nz},        {"normal_x", Role::nx},   {"normal_y", Role::ny},
      {"normal_z", Role::nz},  {"normalx", Role::nx},   {"normaly", Role::ny},    {"normalz", Role::nz},
      {"r", Role::r},          {"g", Role::g},          {"b", Role::b},           {"red", Role::r},
      {"green", Role::g},      {"blue", Role::b},       {"i", Role::intensity},   {"intensity", Role::intensity}};
  for (const auto& [text, role] : kNames)
    if (text == name) return role;
  return std::nullopt;
}

/// Turns roles into columns: checks (or, for `lenient`, repairs) the x y z / normal / colour triples.
/// Lenient (header names): an incomplete triple becomes extras of the names; strict (a spec): error.
struct Layout {
  std::vector<Column> columns;
  bool normals = false, colors = false;
};

Layout make_layout(std::vector<Column> columns, bool lenient, const std::string& what) {
  auto count = [&](Role r) {
    return std::count_if(columns.begin(), columns.end(), [r](const Column& c) { return c.role == r; });
  };
  for (Role r : {Role::x, Role::y, Role::z, Role::nx, Role::ny, Role::nz, Role::r, Role::g, Role::b, Role::intensity}) {
    if (count(r) <= 1) continue;
    const auto at = std::find_if(columns.begin(), columns.end(), [r](const Column& c) { return c.role == r; });
    if (!lenient) throw_bad_argument(what + " names '" + at->name + "' twice; expected each name once");
    // Later duplicates of a role in a header become extras.
    bool first = true;
    for (Column& c : columns)
      if (c.role == r) {
        if (!first) c.role = Role::extra;
        first = false;
      }
  }
  Layout layout;
  for (Role r : {Role::x, Role::y, Role::z})
    if (count(r) == 0)
      throw_bad_argument(what + " has no " + (r == Role::x ? "x" : r == Role::y ? "y" : "z") +
                         " column; expected x, y and z");
  const auto triple = [&](Role a, Role b, Role c, const char* names) {
    const auto present = count(a) + count(b) + count(c);
    if (present == 3) return true;
    if (present == 0) return false;
    if (!lenient) throw_bad_argument(what + " names only some of " + names + "; expected all three or none");
    for (Column& col : columns)
      if (col.role == a || col.role == b || col.role == c) col.role = Role::extra;
    return false;
  };
  layout.normals = triple(Role::nx, Role::ny, Role::nz, "nx, ny, nz");
  layout.colors = triple(Role::r, Role::g, Role::b, "r, g, b");
  layout.columns = std::move(columns);
  return layout;
}

Layout layout_from_header(std::span<const std::string_view> names, const std::string& source, std::int64_t line) {
  std::vector<Column> columns;
  for (std::string_view raw : names) {
    Column c;
    c.name = std::string(raw.starts_with("//") ? raw.substr(2) : raw);
    c.role = header_role(raw).value_or(Role::extra);
    columns.push_back(std::move(c));
  }
  try {
    return make_layout(std::move(columns), true, "the header line");
  } catch (const Error& e) {
    throw_bad_input(at_line(source, line), e.message() + " (or give a column spec)");
  }
}

Layout layout_from_count(size_t count, const std::string& source, std::int64_t line) {
  static constexpr const char* kLayouts[10] = {nullptr, nullptr, nullptr, "x,y,z", "x,y,z,i", nullptr,
                                               "x,y,z,nx,ny,nz", "x,y,z,i,r,g,b", nullptr, "x,y,z,nx,ny,nz,r,g,b"};
  if (count >= std::size(kLayouts) || kLayouts[count] == nullptr)
    throw_bad_input(at_line(source, line),
                    std::to_string(count) + " columns and no header line; expected 3 (x y z), 4 (x y z i), "
                    "6 (x y z nx ny nz), 7 (x y z i r g b) or 9 (x y z nx ny nz r g b), or a column spec");
  const TextColumns spec = parse_text_columns(kLayouts[count]);
  std::vector<Column> columns;
  for (const std::string& name : spec.names) columns.push_back({*spec_role(name), name, 0});
  return make_layout(std::move(columns), false, "the column spec");
}

// ---- values -----------------------------------------------------------------------------------

const char* role_label(Role r) {
  switch (r) {
    case Role::x: return "x";
    case Role::y: return "y";
    case Role::z: return "z";
    case Role::nx: return "nx";
    case Role::ny: return "ny";
    case Role::nz: return "nz";
    case Role::r: return "r";
    case Role::g: return "g";
    case Role::b: return "b";
    case Role::intensity: return "intensity";
    case Role::skip: return "_";
    case Role::extra: return "extra";
  }
  return "?";
}

struct ValueContext {
  const std::string& source;
  std::int64_t line;
  size_t column;      ///< 0-based
  std::string_view name;
};

std::string column_text(const ValueContext& ctx) {
  return "column " + std::to_string(ctx.column + 1) + " (" + std::string(ctx.name) + ") ";
}

float parse_real(std::string_view token, const ValueContext& ctx) {
  const std::optional<double> v = parse_number(token);
  if (!v) throw_bad_input(at_line(ctx.source, ctx.line), column_text(ctx) + quoted(token) + " is not a number");
  if (!std::isfinite(*v))
    throw_bad_input(at_line(ctx.source, ctx.line), column_text(ctx) + "is " + quoted(token) + "; expected a finite number");
  if (std::fabs(*v) > static_cast<double>(std::numeric_limits<float>::max()))
    throw_bad_input(at_line(ctx.source, ctx.line), column_text(ctx) + quoted(token) + " does not fit a 32-bit float");
  return static_cast<float>(*v);
}

// An extra (or intensity) value: any number, NaN included, rounded to float32 like its type.
float parse_scalar(std::string_view token, const ValueContext& ctx) {
  const std::optional<double> v = parse_number(token);
  if (!v) throw_bad_input(at_line(ctx.source, ctx.line), column_text(ctx) + quoted(token) + " is not a number");
  if (std::isfinite(*v) && std::fabs(*v) > static_cast<double>(std::numeric_limits<float>::max()))
    throw_bad_input(at_line(ctx.source, ctx.line), column_text(ctx) + quoted(token) + " does not fit a 32-bit float");
  return static_cast<float>(*v);
}

std::uint8_t parse_channel(std::string_view token, const ValueContext& ctx) {
  const std::optional<double> v = parse_number(token);
  if (!v || !(*v >= 0 && *v <= 255) || *v != std::trunc(*v))
    throw_bad_input(at_line(ctx.source, ctx.line),
                    column_text(ctx) + quoted(token) + " is not a colour; expected an integer 0..255");
  return static_cast<std::uint8_t>(*v);
}

/// Appends one point from `tokens` (exactly one per column) to `cloud`.
class PointAppender {
 public:
  PointAppender(Layout layout, PointCloud& cloud) : layout_(std::move(layout)), cloud_(cloud) {
    for (Column& c : layout_.columns) {
      if (c.role == Role::intensity) {
        c.extra_index = cloud_.extra.size();
        cloud_.extra.push_back({"intensity", ScalarType::float32, {}});
      } else if (c.role == Role::extra) {
        for (const ScalarAttribute& a : cloud_.extra)
          if (a.name == c.name) c.name.append("_").append(std::to_string(&c - layout_.columns.data() + 1));
        c.extra_index = cloud_.extra.size();
        cloud_.extra.push_back({c.name, ScalarType::float32, {}});
      }
    }
  }
  size_t column_count() const { return layout_.columns.size(); }
  void reserve(size_t n) {
    cloud_.positions.reserve(n);
    if (layout_.normals) cloud_.normals.reserve(n);
    if (layout_.colors) cloud_.colors.reserve(n);
    for (ScalarAttribute& a : cloud_.extra) a.values.reserve(n);
  }
  void append(std::span<const std::string_view> tokens, const std::string& source, std::int64_t line) {
    Vec3f p, nrm;
    Rgb8 color;
    for (size_t k = 0; k < tokens.size(); ++k) {
      const Column& c = layout_.columns[k];
      const ValueContext ctx{source, line, k, c.role == Role::extra ? std::string_view(c.name) : role_label(c.role)};
      switch (c.role) {
        case Role::x: p.x = parse_real(tokens[k], ctx); break;
        case Role::y: p.y = parse_real(tokens[k], ctx); break;
        case Role::z: p.z = parse_real(tokens[k], ctx); break;
        case Role::nx: nrm.x = parse_real(tokens[k], ctx); break;
        case Role::ny: nrm.y = parse_real(tokens[k], ctx); break;
        case Role::nz: nrm.z = parse_real(tokens[k], ctx); break;
        case Role::r: color.r = parse_channel(tokens[k], ctx); break;
        case Role::g: color.g = parse_channel(tokens[k], ctx); break;
        case Role::b: color.b = parse_channel(tokens[k], ctx); break;
        case Role::intensity:
        case Role::extra: cloud_.extra[c.extra_index].values.push_back(parse_scalar(tokens[k], ctx)); break;
        case Role::skip: break;
      }
    }
    if (layout_.normals) {
      if (nrm.x == 0 && nrm.y == 0 && nrm.z == 0)
        throw_bad_input(at_line(source, line), "the normal (nx ny nz) is zero; expected a direction");
      cloud_.normals.push_back(nrm);
    }
    if (layout_.colors) cloud_.colors.push_back(color);
    cloud_.positions.push_back(p);
  }

 private:
  Layout layout_;
  PointCloud& cloud_;
};

std::string_view as_text(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

void check_no_nul(std::string_view content, const std::string& source, std::int64_t line) {
  if (content.find('\0') != std::string_view::npos)
    throw_bad_input(at_line(source, line), "contains a NUL byte; expected text");
}

// A short line is "0 0 0\n": 6 bytes for 3 columns. The reservation is capped so that a
// pathological file cannot ask for absurd memory up front.
size_t reservation(size_t bytes, size_t columns) {
  return std::min<size_t>(bytes / (2 * std::max<size_t>(columns, 1)), size_t{1} << 24);
}

}  // namespace

// ---- column spec ------------------------------------------------------------------------------

TextColumns parse_text_columns(std::string_view spec) {
  TextColumns out;
  std::vector<Column> columns;
  size_t i = 0;
  while (i < spec.size()) {
    while (i < spec.size() && (is_blank(spec[i]) || spec[i] == ',')) ++i;
    if (i == spec.size()) break;
    const size_t start = i;
    while (i < spec.size() && !is_blank(spec[i]) && spec[i] != ',') ++i;
    const std::string_view name = spec.substr(start, i - start);
    const std::optional<Role> role = spec_role(name);
    if (!role)
      throw_bad_argument("column spec '" + std::string(spec) + "': unknown column name " + quoted(name) +
                         "; expected x y z nx ny nz r g b i, or _ to skip a column");
    columns.push_back({*role, std::string(name), 0});
    out.names.emplace_back(name);
  }
  make_layout(std::move(columns), false, "column spec '" + std::string(spec) + "'");
  return out;
}

PointCloud read_text_columns_bytes(std::span<const std::byte> bytes, const std::string& source,
                                   const TextColumns& columns) {
  const std::string_view text = as_text(bytes);
  std::optional<Layout> layout;
  if (!columns.names.empty()) {
    std::vector<Column> spec;
    for (const std::string& name : columns.names) {
      const std::optional<Role> role = spec_role(name);
      if (!role)
        throw_bad_argument("column name " + quoted(name) + "; expected x y z nx ny nz r g b i, or _ to skip a column");
      spec.push_back({*role, name, 0});
    }
    layout = make_layout(std::move(spec), false, "the column spec");
  }

  PointCloud cloud;
  std::optional<PointAppender> appender;
  if (layout) appender.emplace(std::move(*layout), cloud);
  const auto start_with = [&](Layout l, size_t bytes_left) {
    appender.emplace(std::move(l), cloud);
    appender->reserve(reservation(bytes_left, appender->column_count()));
  };
  std::vector<std::string_view> tokens;
  bool first_content = true;
  Lines lines(text);
  std::string_view content;
  while (lines.next(content)) {
    const std::int64_t n = lines.number();
    if (content.empty()) continue;
    check_no_nul(content, source, n);
    const bool is_first = first_content;
    first_content = false;
    const bool is_comment = is_skipped(content);
    const std::string_view names = !is_comment ? content : content.substr(content[0] == '#' ? 1 : 2);

    // The header: the first line with skip_header; otherwise line 1 when it holds a non-number,
    // or, in automatic mode, a line-1 comment naming x, y and z (CloudCompare writes "//X,Y,Z,R,G,B").
    bool is_header = is_first && columns.skip_header;
    if (!is_header && n == 1) {
      if (!is_comment) {
        split(content, tokens, source, n);
        is_header = !all_numbers(tokens);
      } else if (!appender) {
        try {
          split(names, tokens, source, n);
        } catch (const Error&) {
          tokens.clear();
        }
        const auto names_axis = [&](Role r) {
          return std::any_of(tokens.begin(), tokens.end(), [r](std::string_view t) { return header_role(t) == r; });
        };
        is_header = names_axis(Role::x) && names_axis(Role::y) && names_axis(Role::z);
      }
    }
    if (is_header) {
      if (!appender) {
        split(names, tokens, source, n);
        start_with(layout_from_header(tokens, source, n), lines.remaining_bytes());
      }
      continue;
    }
    if (is_comment) continue;

    split(content, tokens, source, n);
    if (!appender) start_with(layout_from_count(tokens.size(), source, n), lines.remaining_bytes() + content.size());
    if (tokens.size() != appender->column_count())
      throw_bad_input(at_line(source, n), std::to_string(tokens.size()) + " columns; expected " +
                                              std::to_string(appender->column_count()) +
                                              (columns.names.empty() ? " (as the first line)" : " (the column spec)") +
                                              "; use _ in a column spec to skip a column");
    appender->append(tokens, source, n);
  }
  return cloud;
}

PointCloud read_text_columns(const std::string& path, const TextColumns& columns) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_text_columns_bytes(bytes, path, columns);
}

// ---- PTS --------------------------------------------------------------------------------------

PointCloud read_pts_bytes(std::span<const std::byte> bytes, const std::string& source) {
  const std::string_view text = as_text(bytes);
  PointCloud cloud;
  std::optional<PointAppender> appender;
  std::vector<std::string_view> tokens;

  std::uint64_t block_count = 0;      // points the current block declared
  std::uint64_t block_read = 0;       // point lines read in it
  std::int64_t block_line = 0;        // its count line; 0 before the first block
  bool counted = true;                // false: no count line, the whole file is one block
  bool first = true;
  Lines lines(text);
  std::string_view content;
  while (lines.next(content)) {
    const std::int64_t n = lines.number();
    if (is_skipped(content)) continue;
    check_no_nul(content, source, n);
    split(content, tokens, source, n);
    if (tokens.size() == 1) {
      // A count line: a new block, allowed only where the previous one is complete.
      if (counted && block_read < block_count)
        throw_bad_input(at_line(source, n), "a new point count after " + std::to_string(block_read) + " of the " +
                                                std::to_string(block_count) + " points declared on line " +
                                                std::to_string(block_line) + "; expected the declared number of points");
      if (!counted)
        throw_bad_input(at_line(source, n), "a single value among point lines; expected x y z [intensity] [r g b]");
      std::uint64_t count = 0;
      const auto [end, ec] = std::from_chars(tokens[0].data(), tokens[0].data() + tokens[0].size(), count);
      if (ec != std::errc() || end != tokens[0].data() + tokens[0].size())
        throw_bad_input(at_line(source, n), "point count " + quoted(tokens[0]) + " is not a non-negative integer");
      block_count = count;
      block_read = 0;
      block_line = n;
      first = false;
      continue;
    }
    if (first) {
      // No count line at all: a plain point list, read as one block without a count to check.
      counted = false;
      first = false;
    } else if (counted && block_read == block_count) {
      throw_bad_input(at_line(source, n), "more point lines than the " + std::to_string(block_count) +
                                              " points declared on line " + std::to_string(block_line) +
                                              "; expected a new count line or the end of the file");
    }
    if (!appender) {
      static constexpr const char* kLayouts[8] = {nullptr, nullptr, nullptr, "x y z", "x y z i", nullptr,
                                                  "x y z r g b", "x y z i r g b"};
      if (tokens.size() >= std::size(kLayouts) || kLayouts[tokens.size()] == nullptr)
        throw_bad_input(at_line(source, n), std::to_string(tokens.size()) +
                                                " columns; expected 3 (x y z), 4 (x y z intensity), 6 (x y z r g b) "
                                                "or 7 (x y z intensity r g b)");
      const TextColumns spec = parse_text_columns(kLayouts[tokens.size()]);
      std::vector<Column> roles;
      for (const std::string& name : spec.names) roles.push_back({*spec_role(name), name, 0});
      appender.emplace(make_layout(std::move(roles), false, "PTS"), cloud);
      // A count is reserved only as far as the bytes left could hold it ("0 0 0\n" per point); a
      // larger one fails at the end of the file, naming the count line.
      const size_t bytes_left = lines.remaining_bytes() + content.size() + 1;
      appender->reserve(counted ? static_cast<size_t>(std::min<std::uint64_t>(block_count, bytes_left / 6))
                                : reservation(bytes_left, tokens.size()));
    }
    if (tokens.size() != appender->column_count())
      throw_bad_input(at_line(source, n), std::to_string(tokens.size()) + " columns; expected " +
                                              std::to_string(appender->column_count()) + " as on the first point line");
    appender->append(tokens, source, n);
    ++block_read;
  }
  if (counted && block_read < block_count)
    throw_bad_input(at_line(source, block_line), "the file ends after " + std::to_string(block_read) + " of the " +
                                                     std::to_string(block_count) + " points declared on line " +
                                                     std::to_string(block_line));
  return cloud;
}

PointCloud read_pts(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_pts_bytes(bytes, path);
}

}  // namespace pointvis
