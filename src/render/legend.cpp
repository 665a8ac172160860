// The legend strip of a coloured picture (color_map.h, draw_legend): one row along the bottom,
// the title, then the colour bar between its end values, or the swatches with their labels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "pointvis/color_map.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

constexpr Rgb8 kPanel{255, 255, 255}, kRule{170, 170, 170}, kText{30, 30, 30};

// Font pixels per image pixel: 1 up to 599 rows, then one more per 300 rows, at most 4.
int text_scale(int image_height) { return std::clamp(image_height / 300, 1, 4); }

void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgb8 c) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width), y1 = std::min(y1, image.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * image.width + static_cast<std::size_t>(x)) * 3;
      image.rgb[i] = c.r, image.rgb[i + 1] = c.g, image.rgb[i + 2] = c.b;
    }
}

int text_width(const std::string& text, int scale) { return static_cast<int>(text.size()) * 6 * scale; }

}  // namespace

int legend_height(int image_height) { return 15 * text_scale(image_height); }

std::string legend_number(double value, bool integer) {
  char text[40];
  if (integer && std::isfinite(value) && std::fabs(value) < 9e15)
    std::snprintf(text, sizeof text, "%.0f", std::round(value));
  else
    std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

void draw_legend(Image& image, const ColorLegend& legend) {
  if (image.width < 1 || image.height < 1 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3)
    throw_bad_argument("draw_legend: an image of " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                       " pixels with " + std::to_string(image.rgb.size()) + " bytes; expected width x height x 3");
  const int s = text_scale(image.height);
  const int strip = legend_height(image.height);
  const int top = std::max(0, image.height - strip);
  fill_rect(image, 0, top, image.width, image.height, kPanel);
  fill_rect(image, 0, top, image.width, top + 1, kRule);
  const int pad = 3 * s;
  const int row = top + pad + s;  // the 7-row text sits in the middle of the 9-row line
  int x = pad;
  if (!legend.title.empty()) x = draw_text(image, x, row, legend.title, s, kText) + 3 * s;

  if (!legend.swatches.empty()) {
    for (const auto& [color, label] : legend.swatches) {
      fill_rect(image, x, row, x + 7 * s, row + 7 * s, color);
      x = draw_text(image, x + 9 * s, row, label, s, kText) + 4 * s;
    }
    return;
  }
  const std::string lo = legend_number(legend.range.lo, legend.integers);
  const std::string hi = legend_number(legend.range.hi, legend.integers);
  x = draw_text(image, x, row, lo, s, kText) + 2 * s;
  const int room = image.width - x - 2 * s - text_width(hi, s) - pad;
  const int bar = std::clamp(room, 8 * s, std::max(8 * s, image.width / 2));
  for (int i = 0; i < bar; ++i) {
    const double t = bar > 1 ? static_cast<double>(i) / (bar - 1) : 0.5;
    fill_rect(image, x + i, row - s, x + i + 1, row + 8 * s, viridis(t));
  }
  draw_text(image, x + bar + 2 * s, row, hi, s, kText);
}

}  // namespace pointvis
