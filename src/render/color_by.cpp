// Per-point colours and legends from a mask, a property or view counts (color_map.h), and the
// readers of the per-point files the batch writes, so every front end colours the same way.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "pointvis/color_map.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/files.h"
#include "pointvis/io.h"

namespace pointvis {
namespace {

ErrorLocation at_line(const std::string& path, std::size_t line) {
  ErrorLocation w = in_file(path);
  w.line = static_cast<std::int64_t>(line);
  return w;
}

bool ends_with_bits(const std::string& path) {
  if (path.size() < 5) return false;
  std::string ext = path.substr(path.size() - 5);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".bits";
}

bool ends_with_ply(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".ply";
}

}  // namespace

PointColoring color_by_mask(std::span<const std::uint8_t> mask, const std::string& title) {
  PointColoring c;
  c.colors = colors_for_mask(mask);
  const auto set = static_cast<std::size_t>(std::count_if(mask.begin(), mask.end(), [](std::uint8_t m) { return m != 0; }));
  c.legend.title = title;
  c.legend.swatches = {{kVisibleColor, "visible " + std::to_string(set)},
                       {kHiddenColor, "hidden " + std::to_string(mask.size() - set)}};
  return c;
}

PointColoring color_by_values(std::span<const double> values, const std::string& title) {
  PointColoring c;
  c.legend.title = title;
  c.legend.range = finite_range(values);
  c.legend.integers = std::all_of(values.begin(), values.end(),
                                  [](double v) { return !std::isfinite(v) || v == std::round(v); });
  c.colors = colors_for_values(values, c.legend.range);
  // A few whole numbers (view counts of a small batch): a bar would suggest values between them,
  // so each value present gets its own swatch, in the colour its points have.
  const ValueRange& r = c.legend.range;
  if (c.legend.integers && r.finite > 0 && r.hi - r.lo < static_cast<double>(kMaxValueSwatches)) {
    std::vector<bool> present(static_cast<std::size_t>(r.hi - r.lo) + 1, false);
    for (double v : values)
      if (std::isfinite(v)) present[static_cast<std::size_t>(v - r.lo)] = true;
    for (std::size_t k = 0; k < present.size(); ++k) {
      if (!present[k]) continue;
      const double v = r.lo + static_cast<double>(k);
      c.legend.swatches.emplace_back(colors_for_values({&v, 1}, r)[0], legend_number(v, true));
    }
  }
  return c;
}

std::vector<double> point_property(const PointCloud& cloud, const std::string& name) {
  std::vector<double> values(cloud.size());
  const int axis = name == "x" ? 0 : name == "y" ? 1 : name == "z" ? 2 : -1;
  if (axis >= 0) {
    const double o = axis == 0 ? cloud.origin.x : axis == 1 ? cloud.origin.y : cloud.origin.z;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Vec3f p = cloud.positions[i];
      values[i] = o + (axis == 0 ? p.x : axis == 1 ? p.y : p.z);
    }
    return values;
  }
  for (const ScalarAttribute& a : cloud.extra)
    if (a.name == name) return a.values;
  const int channel = name == "red" ? 0 : name == "green" ? 1 : name == "blue" ? 2 : -1;
  if (channel >= 0 && cloud.has_colors()) {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Rgb8 c = cloud.colors[i];
      values[i] = channel == 0 ? c.r : channel == 1 ? c.g : c.b;
    }
    return values;
  }
  std::string have = "x, y, z";
  if (cloud.has_colors()) have += ", red, green, blue";
  for (const ScalarAttribute& a : cloud.extra) have += ", " + a.name;
  throw_bad_argument("the cloud has no vertex property '" + name + "'; it has " + have);
}

std::vector<std::uint8_t> read_point_mask(const std::string& path, std::size_t points) {
  if (ends_with_bits(path)) return unpack_mask_bits(read_file_bytes(path), points, path);
  std::vector<std::uint8_t> mask = read_mask_file(path);
  if (mask.size() != points)
    throw_bad_input(in_file(path), "holds " + std::to_string(mask.size()) + " mask lines; expected one per point (" +
                                       std::to_string(points) + ")");
  return mask;
}

std::vector<double> read_view_counts(const std::string& path, std::size_t points) {
  std::vector<double> counts;
  if (ends_with_ply(path)) {
    const PointCloud c = read_point_cloud(path);
    const auto it =
        std::find_if(c.extra.begin(), c.extra.end(), [](const ScalarAttribute& a) { return a.name == "view_count"; });
    if (it == c.extra.end())
      throw_bad_input(in_file(path), "has no vertex property 'view_count'; expected the PLY `pointvis visible --view-count` writes");
    counts = it->values;
  } else {
    const std::vector<std::byte> bytes = read_file_bytes(path);
    const std::string text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::size_t line = 0, start = 0;
    while (start < text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      ++line;
      std::string field = text.substr(start, end - start);
      start = end + 1;
      while (!field.empty() && (field.back() == '\r' || field.back() == ' ' || field.back() == '\t')) field.pop_back();
      std::size_t lead = 0;
      while (lead < field.size() && (field[lead] == ' ' || field[lead] == '\t')) ++lead;
      field.erase(0, lead);
      if (field.empty()) {
        // Blank lines only at the end.
        if (text.find_first_not_of(" \t\r\n", start) == std::string::npos) break;
        throw_bad_input(at_line(path, line), "is empty; expected a view count (a non-negative integer)");
      }
      char* stop = nullptr;
      const unsigned long long v = std::strtoull(field.c_str(), &stop, 10);
      if (field[0] == '-' || stop != field.c_str() + field.size()) {
        std::string message(1, '\'');
        message.append(field, 0, 40);
        message += "' is not a view count; expected a non-negative integer";
        throw_bad_input(at_line(path, line), message);
      }
      counts.push_back(static_cast<double>(v));
    }
  }
  if (counts.size() != points)
    throw_bad_input(in_file(path), "holds " + std::to_string(counts.size()) + " view counts; expected one per point (" +
                                       std::to_string(points) + ")");
  return counts;
}

}  // namespace pointvis
