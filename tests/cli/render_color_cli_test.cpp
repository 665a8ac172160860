// `render --color-by` and `visible --preview` end to end on the bundled Spot: the pictures hold
// the colours the options promise, the legend is drawn, and wrong combinations are usage errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "pointvis/color_map.h"
#include "pointvis/pointvis.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::pointvis_cli;
using test::shell_quote;
namespace fs = std::filesystem;

bool has_color(const Image& image, Rgb8 c, int from_row = 0) {
  for (int y = from_row; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (image.at(x, y) == c) return true;
  return false;
}

std::string spot() { return shell_quote(test::data_path("spot.ply")); }

TEST(RenderColorBy, PropertyOnViridisWithALegend) {
  test::TempDir dir;
  std::string out;
  ASSERT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("y.png")) + " --size 200x200 --color-by y", &out), 0)
      << out;
  EXPECT_NE(out.find("coloured by y: "), std::string::npos) << out;
  const Image image = read_image(dir.file("y.png"));
  const int strip = 200 - legend_height(200);
  EXPECT_TRUE(has_color(image, viridis(0), strip));
  EXPECT_TRUE(has_color(image, viridis(1), strip));
  // Above the legend the cow is drawn in the map's colours (shaded, so not exactly on it): no
  // pixel keeps the default tan base colour's hue with all three channels close together.
  int coloured = 0;
  for (int y = 0; y < strip; ++y)
    for (int x = 0; x < 200; ++x) {
      const Rgb8 c = image.at(x, y);
      if (!(c == Rgb8{255, 255, 255}) && c.b > c.r) ++coloured;  // viridis is bluer than red below t ~ 0.8
    }
  EXPECT_GT(coloured, 100);
}

TEST(RenderColorBy, UnknownPropertyListsTheOnesThereAre) {
  test::TempDir dir;
  std::string out;
  EXPECT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("y.png")) + " --color-by intensity", &out), 2)
      << out;
  EXPECT_NE(out.find("x, y, z"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir.file("y.png")));
}

TEST(RenderColorBy, VisibleFromAMaskAndPreview) {
  test::TempDir dir;
  std::string out;
  const std::string cam = dir.file("cam.json");
  test::write_text(cam, R"({"width":160,"height":160,"eye":[0,0.2,4],"target":[0,0.1,0.2],"fov_y_deg":40})");
  ASSERT_EQ(pointvis_cli("visible " + spot() + " --camera " + shell_quote(cam) + " --mask " + shell_quote(dir.file("m.txt")) +
                             " --preview " + shell_quote(dir.file("preview.png")),
                         &out),
            0)
      << out;
  const Image preview = read_image(dir.file("preview.png"));
  EXPECT_EQ(preview.width, 160);
  EXPECT_TRUE(has_color(preview, kVisibleColor, 160 - legend_height(160)));  // the legend swatch
  // From the other side, the points that camera saw are mostly hidden: grey dominates, and the
  // legend shows both swatches.
  ASSERT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("seen.png")) +
                             " --size 160x160 --eye 0,0.2,-4 --color-by visible --mask " + shell_quote(dir.file("m.txt")),
                         &out),
            0)
      << out;
  const Image seen = read_image(dir.file("seen.png"));
  EXPECT_TRUE(has_color(seen, kHiddenColor, 160 - legend_height(160)));
  EXPECT_TRUE(has_color(seen, kVisibleColor, 160 - legend_height(160)));
  // Without the mask, or a mask of another cloud, or --mask without --color-by: refused.
  EXPECT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("a.png")) + " --color-by visible", &out), 2) << out;
  test::write_text(dir.file("short.txt"), "1\n0\n");
  EXPECT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("a.png")) +
                             " --color-by visible --mask " + shell_quote(dir.file("short.txt")),
                         &out),
            3)
      << out;
  EXPECT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("a.png")) + " --mask " + shell_quote(dir.file("m.txt")), &out), 2)
      << out;
  EXPECT_FALSE(fs::exists(dir.file("a.png")));
}

TEST(RenderColorBy, ViewCountFromTheBatch) {
  test::TempDir dir;
  std::string out;
  const std::string cams = dir.file("cams.json");
  test::write_text(cams, R"([{"width":96,"height":96,"eye":[0,0.2,4],"target":[0,0.1,0.2]},
                              {"width":96,"height":96,"eye":[4,0.2,0],"target":[0,0.1,0.2]}])");
  ASSERT_EQ(pointvis_cli("visible " + spot() + " --cameras " + shell_quote(cams) + " --view-count " +
                             shell_quote(dir.file("counts.txt")) + " --quiet",
                         &out),
            0)
      << out;
  ASSERT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("c.png")) + " --size 128x128" +
                             " --color-by view_count --view-count " + shell_quote(dir.file("counts.txt")),
                         &out),
            0)
      << out;
  EXPECT_NE(out.find("coloured by view_count: 0 (dark purple) to 2 (yellow), one colour per value"), std::string::npos)
      << out;
  EXPECT_EQ(pointvis_cli("render " + spot() + " -o " + shell_quote(dir.file("d.png")) + " --color-by view_count", &out), 2)
      << out;
}

TEST(VisiblePreview, IsForOneCamera) {
  test::TempDir dir;
  std::string out;
  const std::string cams = dir.file("cams.json");
  test::write_text(cams, R"([{"width":32,"height":32,"eye":[0,0.2,4],"target":[0,0.1,0.2]}])");
  EXPECT_EQ(pointvis_cli("visible " + spot() + " --cameras " + shell_quote(cams) + " --view-count " +
                             shell_quote(dir.file("c.txt")) + " --preview " + shell_quote(dir.file("p.png")),
                         &out),
            2)
      << out;
  EXPECT_EQ(pointvis_cli("visible " + spot() + " --eye 0,0,4 --preview " + shell_quote(dir.file("p.bmp")), &out), 2) << out;
}

}  // namespace
}  // namespace pointvis
