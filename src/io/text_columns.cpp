// Point tables in text: delimited columns with a spec or detected (XYZ/TXT/CSV: read_text_columns,
// and read_xyz, which is the same parser) and Leica PTS (include/pointvis/scan_io.h, io.h).
//
// Lines, separators and numbers come from the shared scanner (text_scan.h). A line is split once
// into a reused token array; each column then has a role fixed before the first data line, so the
// per-value work is one parse and one store.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "text_scan.h"

namespace pointvis {
namespace {

using std::size_t;
using text::at_line;

bool is_number(std::string_view token) { return text::parse_double(token).ok(); }

bool all_numbers(std::span<const std::string_view> tokens) { return std::all_of(tokens.begin(), tokens.end(), is_number); }

// ---- column roles -----------------------------------------------------------------------------

enum class Role : std::uint8_t { x, y, z, nx, ny, nz, r, g, b, intensity, skip, extra };

struct Column {
  Role role = Role::skip;
  std::string name;        ///< as the spec or header gives it (for messages and extras)
  size_t extra_index = 0;  ///< Role::extra and Role::intensity: index into PointCloud::extra
};

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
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

const char* role_label(Role r) {
  static constexpr const char* kLabels[] = {"x", "y", "z", "nx", "ny", "nz", "r", "g", "b", "intensity", "_", "extra"};
  return kLabels[static_cast<size_t>(r)];
}

/// Turns roles into columns: checks (or, for `lenient`, repairs) the x y z / normal / colour triples.
/// Lenient (header names): an incomplete triple becomes extras of the names; strict (a spec): error.
struct Layout {
  std::vector<Column> columns;
  bool normals = false, colors = false;
};

Layout make_layout(std::vector<Column> columns, bool lenient, const std::string& what) {
  std::array<size_t, 12> count{};
  for (const Column& c : columns) ++count[static_cast<size_t>(c.role)];
  for (Role r : {Role::x, Role::y, Role::z, Role::nx, Role::ny, Role::nz, Role::r, Role::g, Role::b, Role::intensity})
    if (count[static_cast<size_t>(r)] > 1) {
      const auto at = std::find_if(columns.begin(), columns.end(), [r](const Column& c) { return c.role == r; });
      throw_bad_argument(what + " names " + text::quoted(at->name) + " twice; expected each name once");
    }
  for (Role r : {Role::x, Role::y, Role::z})
    if (count[static_cast<size_t>(r)] == 0)
      throw_bad_argument(what + " has no " + role_label(r) + " column; expected x, y and z");
  Layout layout;
  const auto triple = [&](Role a, Role b, Role c, const char* names) {
    const size_t present = count[static_cast<size_t>(a)] + count[static_cast<size_t>(b)] + count[static_cast<size_t>(c)];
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

Layout layout_from_spec(std::span<const std::string> names, const std::string& what) {
  std::vector<Column> columns;
  columns.reserve(names.size());
  for (const std::string& name : names) {
    const std::optional<Role> role = spec_role(name);
    if (!role)
      throw_bad_argument(what + ": unknown column name " + text::quoted(name) +
                         "; expected x y z nx ny nz r g b i, or _ to skip a column");
    columns.push_back({*role, name, 0});
  }
  return make_layout(std::move(columns), false, what);
}

Layout layout_from_header(std::span<const std::string_view> names, const std::string& source, std::int64_t line,
                          std::string_view text) {
  std::vector<Column> columns;
  columns.reserve(names.size());
  // Each name once (a repeated "x" would silently become an extra that no writer can write back):
  // found in one pass, so a header of 100,000 columns takes linear time.
  std::unordered_map<std::string, size_t> first_column;
  for (size_t k = 0; k < names.size(); ++k) {
    const std::string_view raw = names[k];
    Column c;
    c.name = std::string(raw.starts_with("//") ? raw.substr(2) : raw);
    c.role = header_role(raw).value_or(Role::extra);
    const std::string key = c.role == Role::extra ? c.name : role_label(c.role);
    const auto [at, fresh] = first_column.emplace(key, k);
    if (!fresh)
      throw_bad_input(at_line(source, line, text::column_of(text, raw)),
                      "the header names " + text::quoted(c.name) + " in column " + std::to_string(k + 1) + " and " +
                          text::quoted(columns[at->second].name) + " in column " + std::to_string(at->second + 1) +
                          "; expected each column named once");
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
  return layout_from_spec(parse_text_columns(kLayouts[count]).names, "the column spec");
}

// ---- values -----------------------------------------------------------------------------------

struct ValueContext {
  const std::string& source;
  std::int64_t line;
  std::string_view text;  ///< the line, for the column of a token
  size_t column;          ///< 0-based
  std::string_view name;
};

[[noreturn]] void fail_value(const ValueContext& ctx, std::string_view token, const std::string& problem) {
  throw_bad_input(at_line(ctx.source, ctx.line, text::column_of(ctx.text, token)),
                  "column " + std::to_string(ctx.column + 1) + " (" + std::string(ctx.name) + ") " + problem);
}

// A normal component or an extra: any number a float holds, "nan" and "inf" included; a finite
// number beyond the float range is an error.
float parse_real(std::string_view token, const ValueContext& ctx) {
  const text::Parsed<float> v = text::parse_float(token);
  if (v.status == text::NumberStatus::out_of_range)
    fail_value(ctx, token, text::quoted(token) + " does not fit a 32-bit float; expected a smaller number");
  if (!v.ok()) fail_value(ctx, token, text::quoted(token) + " is not a number");
  return v.value;
}

// A coordinate: the float nearest to the text (straight to float, so that write_xyz's shortest
// text reads back as the same float) and, beyond kLocalCoordinateLimit, the double too, for an
// origin (PointCloud::origin). "nan" and "inf" are kept: an unusable point keeps its slot.
float parse_coordinate(std::string_view token, const ValueContext& ctx, double& wide) {
  const float value = parse_real(token, ctx);
  wide = value;
  if (std::fabs(value) > kLocalCoordinateLimit) wide = text::parse_double(token).value;
  return value;
}

// A colour channel in [0, 255]; whether the file's colours are in [0, 1] is decided once every
// value is known (PointAppender::finish).
double parse_channel(std::string_view token, const ValueContext& ctx) {
  const text::Parsed<double> v = text::parse_double(token);
  if (!v.ok() || !(v.value >= 0 && v.value <= 255))
    fail_value(ctx, token, text::quoted(token) + " is not a colour; expected a number 0..255 (or 0..1 for every colour)");
  return v.value;
}

// Written as a real number ("1.0", "5e-1"), not an integer: then colours of at most 1 are unit
// colours (Open3D's convention), while integer colours 0 and 1 are dark bytes.
bool written_as_real(std::string_view token) { return token.find_first_of(".eE") != std::string_view::npos; }

/// Appends one point from `tokens` (exactly one per column) to `cloud`.
class PointAppender {
 public:
  PointAppender(Layout layout, PointCloud& cloud) : layout_(std::move(layout)), cloud_(cloud) {
    for (Column& c : layout_.columns) {
      if (c.role == Role::intensity) {
        c.extra_index = cloud_.extra.size();
        cloud_.extra.push_back({"intensity", ScalarType::float32, {}});
      } else if (c.role == Role::extra) {
        c.extra_index = cloud_.extra.size();
        cloud_.extra.push_back({c.name, ScalarType::float32, {}});
      }
    }
  }
  size_t column_count() const { return layout_.columns.size(); }
  void reserve(size_t n) {
    cloud_.positions.reserve(n);
    world_.reserve(n);
    if (layout_.normals) cloud_.normals.reserve(n);
    if (layout_.colors) channels_.reserve(3 * n);
    for (ScalarAttribute& a : cloud_.extra) a.values.reserve(n);
  }
  void append(std::span<const std::string_view> tokens, const std::string& source, const text::Line& line) {
    Vec3f p, nrm;
    Vec3d world;
    double rgb[3] = {0, 0, 0};
    for (size_t k = 0; k < tokens.size(); ++k) {
      const Column& c = layout_.columns[k];
      const ValueContext ctx{source, line.number, line.text, k,
                             c.role == Role::extra ? std::string_view(c.name) : role_label(c.role)};
      switch (c.role) {
        case Role::x: p.x = parse_coordinate(tokens[k], ctx, world.x); break;
        case Role::y: p.y = parse_coordinate(tokens[k], ctx, world.y); break;
        case Role::z: p.z = parse_coordinate(tokens[k], ctx, world.z); break;
        case Role::nx: nrm.x = parse_real(tokens[k], ctx); break;
        case Role::ny: nrm.y = parse_real(tokens[k], ctx); break;
        case Role::nz: nrm.z = parse_real(tokens[k], ctx); break;
        case Role::r:
        case Role::g:
        case Role::b:
          rgb[static_cast<size_t>(c.role) - static_cast<size_t>(Role::r)] = parse_channel(tokens[k], ctx);
          real_colors_ = real_colors_ || written_as_real(tokens[k]);
          break;
        case Role::intensity:
        case Role::extra: cloud_.extra[c.extra_index].values.push_back(parse_real(tokens[k], ctx)); break;
        case Role::skip: break;
      }
    }
    // A zero or non-finite normal is "no normal for this point" (PointCloud).
    if (layout_.normals) cloud_.normals.push_back(is_usable_normal(nrm) ? nrm : Vec3f{});
    if (layout_.colors) channels_.insert(channels_.end(), rgb, rgb + 3);
    cloud_.positions.push_back(p);
    world_.push_back(world);
  }
  /// The colours, once every value is known: in [0, 1] when every one is and some are written as
  /// real numbers, else 0..255 (every value was checked to be in 0..255 when read).
  void finish(const std::string& source) {
    // Coordinates too large for a float's millimetre are kept relative to an origin, from their
    // doubles (those within kLocalCoordinateLimit differ from their float by at most 0.5 mm).
    cloud_.origin = choose_origin(world_);
    if (!(cloud_.origin == Vec3d{})) {
      // Only the shifted axes change: the others keep the float nearest to their text.
      const std::vector<Vec3f> local = positions_relative_to(world_, cloud_.origin, source);
      for (size_t i = 0; i < local.size(); ++i) {
        if (cloud_.origin.x != 0) cloud_.positions[i].x = local[i].x;
        if (cloud_.origin.y != 0) cloud_.positions[i].y = local[i].y;
        if (cloud_.origin.z != 0) cloud_.positions[i].z = local[i].z;
      }
    }
    world_ = {};
    if (layout_.colors)
      cloud_.colors = colors_from_numbers(channels_, real_colors_ ? ColorRange::automatic : ColorRange::byte, source);
  }

 private:
  Layout layout_;
  PointCloud& cloud_;
  std::vector<double> channels_;
  std::vector<Vec3d> world_;  ///< the coordinates in double, for the origin
  bool real_colors_ = false;
};

// A short line is "0 0 0\n": 6 bytes for 3 columns. The reservation is capped so that a
// pathological file cannot ask for absurd memory up front.
size_t reservation(size_t bytes, size_t columns) {
  return std::min<size_t>(bytes / (2 * std::max<size_t>(columns, 1)), size_t{1} << 24);
}

}  // namespace

// ---- column spec ------------------------------------------------------------------------------

TextColumns parse_text_columns(std::string_view spec) {
  TextColumns out;
  size_t i = 0;
  while (i < spec.size()) {
    while (i < spec.size() && (text::is_blank(spec[i]) || spec[i] == ',')) ++i;
    if (i == spec.size()) break;
    const size_t start = i;
    while (i < spec.size() && !text::is_blank(spec[i]) && spec[i] != ',') ++i;
    out.names.emplace_back(spec.substr(start, i - start));
  }
  layout_from_spec(out.names, "column spec '" + std::string(spec.substr(0, 200)) + "'");
  return out;
}

PointCloud read_text_columns_bytes(std::span<const std::byte> bytes, const std::string& source,
                                   const TextColumns& columns) {
  const std::string_view text = text::as_text(bytes);
  PointCloud cloud;
  std::optional<PointAppender> appender;
  if (!columns.names.empty()) appender.emplace(layout_from_spec(columns.names, "the column spec"), cloud);
  const auto start_with = [&](Layout l, size_t bytes_left) {
    appender.emplace(std::move(l), cloud);
    appender->reserve(reservation(bytes_left, appender->column_count()));
  };
  std::vector<std::string_view> tokens;
  bool first_content = true;
  text::LineReader lines(text);
  text::Line line;
  while (lines.next_with_content(line, source)) {
    const std::int64_t n = line.number;
    const std::string_view content = line.content;
    const bool is_first = first_content;
    first_content = false;
    const bool is_comment = text::is_blank_or_comment(content);
    const std::string_view names = !is_comment ? content : content.substr(content[0] == '#' ? 1 : 2);

    // The header: the first line with skip_header; otherwise line 1 when it holds a non-number,
    // or, in automatic mode, a line-1 comment naming x, y and z (CloudCompare writes "//X,Y,Z,R,G,B").
    bool is_header = is_first && columns.skip_header;
    if (!is_header && n == 1) {
      if (!is_comment) {
        text::split_columns(content, tokens, source, n);
        is_header = !all_numbers(tokens);
      } else if (!appender) {
        try {
          text::split_columns(names, tokens, source, n);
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
        text::split_columns(names, tokens, source, n);
        start_with(layout_from_header(tokens, source, n, line.text), lines.remaining_bytes());
      }
      continue;
    }
    if (is_comment) continue;

    text::split_columns(content, tokens, source, n);
    if (!appender) start_with(layout_from_count(tokens.size(), source, n), lines.remaining_bytes() + content.size());
    if (tokens.size() != appender->column_count())
      throw_bad_input(at_line(source, n), std::to_string(tokens.size()) + " columns; expected " +
                                              std::to_string(appender->column_count()) +
                                              (columns.names.empty() ? " (as the first line)" : " (the column spec)") +
                                              "; use _ in a column spec to skip a column");
    appender->append(tokens, source, line);
  }
  if (appender) appender->finish(source);
  return cloud;
}

PointCloud read_text_columns(const std::string& path, const TextColumns& columns) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_text_columns_bytes(bytes, path, columns);
}

PointCloud read_xyz(const std::string& path) { return read_text_columns(path); }

// ---- PTS --------------------------------------------------------------------------------------

PointCloud read_pts_bytes(std::span<const std::byte> bytes, const std::string& source) {
  const std::string_view text = text::as_text(bytes);
  PointCloud cloud;
  std::optional<PointAppender> appender;
  std::vector<std::string_view> tokens;

  std::uint64_t block_count = 0;  // points the current block declared
  std::uint64_t block_read = 0;   // point lines read in it
  std::int64_t block_line = 0;    // its count line; 0 before the first block
  bool counted = true;            // false: no count line, the whole file is one block
  bool first = true;
  text::LineReader lines(text);
  text::Line line;
  while (lines.next_with_content(line, source)) {
    const std::int64_t n = line.number;
    if (text::is_blank_or_comment(line.content)) continue;
    text::split_columns(line.content, tokens, source, n);
    if (tokens.size() == 1) {
      // A count line: a new block, allowed only where the previous one is complete.
      if (counted && block_read < block_count)
        throw_bad_input(at_line(source, n), "a new point count after " + std::to_string(block_read) + " of the " +
                                                std::to_string(block_count) + " points declared on line " +
                                                std::to_string(block_line) + "; expected the declared number of points");
      if (!counted)
        throw_bad_input(at_line(source, n), "a single value among point lines; expected x y z [intensity] [r g b]");
      const text::Parsed<std::uint64_t> count = text::parse_integer<std::uint64_t>(tokens[0]);
      if (!count.ok())
        throw_bad_input(text::at_token(source, line, tokens[0]),
                        "point count " + text::quoted(tokens[0]) + " is not a non-negative integer");
      block_count = count.value;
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
      appender.emplace(layout_from_spec(parse_text_columns(kLayouts[tokens.size()]).names, "PTS"), cloud);
      // A count is reserved only as far as the bytes left could hold it ("0 0 0\n" per point); a
      // larger one fails at the end of the file, naming the count line.
      const size_t bytes_left = lines.remaining_bytes() + line.text.size() + 1;
      appender->reserve(counted ? static_cast<size_t>(std::min<std::uint64_t>(block_count, bytes_left / 6))
                                : reservation(bytes_left, tokens.size()));
    }
    if (tokens.size() != appender->column_count())
      throw_bad_input(at_line(source, n), std::to_string(tokens.size()) + " columns; expected " +
                                              std::to_string(appender->column_count()) + " as on the first point line");
    appender->append(tokens, source, line);
    ++block_read;
  }
  if (counted && block_read < block_count)
    throw_bad_input(at_line(source, block_line), "the file ends after " + std::to_string(block_read) + " of the " +
                                                     std::to_string(block_count) + " points declared on line " +
                                                     std::to_string(block_line));
  if (appender) appender->finish(source);
  return cloud;
}

PointCloud read_pts(const std::string& path) {
  const std::vector<std::byte> bytes = read_file_bytes(path);
  return read_pts_bytes(bytes, path);
}

}  // namespace pointvis
