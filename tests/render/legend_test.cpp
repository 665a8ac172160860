// draw_text against the glyph's own pixel count, and draw_legend: it touches only its strip, and
// its bar runs from the map's low colour to its high one.
#include <gtest/gtest.h>

#include <set>
#include <tuple>

#include "pointvis/color_map.h"
#include "pointvis/error.h"

namespace pointvis {
namespace {

Image blank(int w, int h, Rgb8 c) {
  Image image{w, h, {}};
  for (int i = 0; i < w * h; ++i) image.rgb.insert(image.rgb.end(), {c.r, c.g, c.b});
  return image;
}

int count_color(const Image& image, Rgb8 c) {
  int n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) n += image.at(x, y) == c;
  return n;
}

bool has_color_in_rows(const Image& image, Rgb8 c, int y0) {
  for (int y = y0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (image.at(x, y) == c) return true;
  return false;
}

TEST(DrawText, LightsTheGlyphsPixelsScaled) {
  // '1' is 0x04 0x0C 0x04 0x04 0x04 0x04 0x0E: 1 + 2 + 1 + 1 + 1 + 1 + 3 = 10 font pixels.
  const Rgb8 ink{1, 2, 3};
  Image a = blank(20, 20, {255, 255, 255});
  EXPECT_EQ(draw_text(a, 2, 2, "1", 1, ink), 8);
  EXPECT_EQ(count_color(a, ink), 10);
  Image b = blank(40, 40, {255, 255, 255});
  draw_text(b, 2, 2, "1", 2, ink);
  EXPECT_EQ(count_color(b, ink), 40);
  // Lower case is drawn as upper case.
  Image c = blank(20, 20, {255, 255, 255}), d = blank(20, 20, {255, 255, 255});
  draw_text(c, 0, 0, "v", 1, ink);
  draw_text(d, 0, 0, "V", 1, ink);
  EXPECT_EQ(c.rgb, d.rgb);
}

TEST(DrawText, ClipsAtTheImageEdges) {
  Image a = blank(4, 4, {255, 255, 255});
  draw_text(a, -3, -3, "8888", 3, {0, 0, 0});  // mostly outside: no write outside the buffer
  draw_text(a, 2, 2, "8888", 3, {0, 0, 0});
  EXPECT_EQ(a.rgb.size(), 48u);
}

TEST(DrawLegend, TouchesOnlyTheBottomStrip) {
  const Rgb8 grey{90, 90, 90};
  Image image = blank(400, 300, grey);
  ColorLegend legend;
  legend.title = "intensity";
  legend.range = {0, 255, 10};
  draw_legend(image, legend);
  const int strip = legend_height(300);
  EXPECT_GT(strip, 0);
  for (int y = 0; y < 300 - strip; ++y)
    for (int x = 0; x < 400; ++x) ASSERT_EQ(image.at(x, y), grey) << x << "," << y;
  // The bar runs from viridis(0) to viridis(1).
  EXPECT_TRUE(has_color_in_rows(image, viridis(0), 300 - strip));
  EXPECT_TRUE(has_color_in_rows(image, viridis(1), 300 - strip));
  EXPECT_FALSE(has_color_in_rows(image, grey, 300 - strip));  // a panel of its own
}

TEST(DrawLegend, SwatchesShowTheirColours) {
  Image image = blank(300, 200, {0, 0, 0});
  ColorLegend legend;
  legend.swatches = {{kVisibleColor, "visible 3"}, {kHiddenColor, "hidden 4"}};
  draw_legend(image, legend);
  EXPECT_TRUE(has_color_in_rows(image, kVisibleColor, 200 - legend_height(200)));
  EXPECT_TRUE(has_color_in_rows(image, kHiddenColor, 200 - legend_height(200)));
}

TEST(DrawLegend, ATinyImageIsClippedNotOverrun) {
  Image image = blank(3, 2, {0, 0, 0});
  ColorLegend legend;
  legend.title = "a long title that cannot fit";
  legend.range = {-1e9, 1e9, 2};
  draw_legend(image, legend);
  EXPECT_EQ(image.rgb.size(), 18u);
}

TEST(DrawLegend, RefusesAMalformedImage) {
  Image image{10, 10, std::vector<std::uint8_t>(5)};
  EXPECT_THROW(draw_legend(image, {}), Error);
}

TEST(LegendNumber, IntegersAndGeneralNumbers) {
  EXPECT_EQ(legend_number(12.0, true), "12");
  EXPECT_EQ(legend_number(0.123456, false), "0.1235");
  EXPECT_EQ(legend_number(-2.5e7, false), "-2.5e+07");
}

}  // namespace
}  // namespace pointvis
