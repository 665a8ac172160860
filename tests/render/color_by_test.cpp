// color_by_mask / color_by_values / point_property and the per-point file readers: round trips
// through the files the batch writes, and the errors for files that do not fit the cloud.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pointvis/color_map.h"
#include "pointvis/error.h"
#include "pointvis/eval.h"
#include "pointvis/io.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::expect_error;
using test::TempDir;
using test::write_bytes;
using test::write_text;

PointCloud three_points() {
  PointCloud c;
  c.positions = {{0, 0, 0}, {1, 2, 3}, {2, 4, 6}};
  c.origin = {100, 0, 0};
  c.extra.push_back({"intensity", ScalarType::uint16, {10, 30, 20}});
  return c;
}

TEST(ColorByMask, CountsAndColours) {
  const std::vector<std::uint8_t> mask{1, 0, 1, 1};
  const PointColoring c = color_by_mask(mask, "visible");
  EXPECT_EQ(c.colors[1], kHiddenColor);
  EXPECT_EQ(c.colors[0], kVisibleColor);
  ASSERT_EQ(c.legend.swatches.size(), 2u);
  EXPECT_EQ(c.legend.swatches[0].second, "visible 3");
  EXPECT_EQ(c.legend.swatches[1].second, "hidden 1");
}

TEST(ColorByValues, RangeAndIntegerLabels) {
  const std::vector<double> counts{0, 3, 6};
  const PointColoring c = color_by_values(counts, "view_count");
  EXPECT_EQ(c.colors[0], viridis(0));
  EXPECT_EQ(c.colors[1], viridis(0.5));
  EXPECT_EQ(c.colors[2], viridis(1));
  EXPECT_TRUE(c.legend.integers);
  EXPECT_EQ(c.legend.range.hi, 6);
  EXPECT_FALSE(color_by_values(std::vector<double>{0.5, 1}, "t").legend.integers);
}

TEST(ColorByValues, AFewWholeNumbersGetASwatchEachTheirPointsColour) {
  // View counts of a 6-view batch: 0, 2, 3 and 6 occur, 1, 4 and 5 do not.
  const std::vector<double> counts{0, 2, 2, 3, 6, NAN};
  const PointColoring c = color_by_values(counts, "view count");
  ASSERT_EQ(c.legend.swatches.size(), 4u);
  const std::vector<std::string> labels{"0", "2", "3", "6"};
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(c.legend.swatches[k].second, labels[k]);
  EXPECT_EQ(c.legend.swatches[0].first, c.colors[0]);
  EXPECT_EQ(c.legend.swatches[1].first, c.colors[1]);
  EXPECT_EQ(c.legend.swatches[2].first, c.colors[3]);
  EXPECT_EQ(c.legend.swatches[3].first, c.colors[4]);
  EXPECT_EQ(c.colors[5], kNoValueColor);
  // A wide range, or values between whole numbers: the bar.
  std::vector<double> wide(13);
  for (std::size_t i = 0; i < wide.size(); ++i) wide[i] = static_cast<double>(i);
  EXPECT_TRUE(color_by_values(wide, "n").legend.swatches.empty());
  wide.pop_back();
  EXPECT_EQ(color_by_values(wide, "n").legend.swatches.size(), 12u) << "0..11: 12 values, each a swatch";
  EXPECT_TRUE(color_by_values(std::vector<double>{0, 0.5, 1}, "t").legend.swatches.empty());
}

TEST(PointProperty, CoordinatesExtrasAndColours) {
  PointCloud c = three_points();
  EXPECT_EQ(point_property(c, "x"), (std::vector<double>{100, 101, 102}));  // world: origin added
  EXPECT_EQ(point_property(c, "z"), (std::vector<double>{0, 3, 6}));
  EXPECT_EQ(point_property(c, "intensity"), (std::vector<double>{10, 30, 20}));
  c.colors = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  EXPECT_EQ(point_property(c, "green"), (std::vector<double>{2, 5, 8}));
}

TEST(PointProperty, AnUnknownNameListsWhatTheCloudHas) {
  const Error e = expect_error(ErrorKind::bad_argument, [] { point_property(three_points(), "intensty"); });
  EXPECT_NE(std::string(e.what()).find("intensity"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("intensty"), std::string::npos) << e.what();
}

TEST(ReadPointMask, TextAndBitsRoundTrip) {
  TempDir dir;
  const std::vector<std::uint8_t> mask{1, 0, 0, 1, 1, 0, 1, 0, 1};
  write_mask_file(dir.file("m.mask"), mask);
  EXPECT_EQ(read_point_mask(dir.file("m.mask"), mask.size()), mask);
  const std::string bits = pack_mask_bits(mask);
  write_bytes(dir.file("m.bits"), std::vector<std::uint8_t>(bits.begin(), bits.end()));
  EXPECT_EQ(read_point_mask(dir.file("m.bits"), mask.size()), mask);
  expect_error(ErrorKind::bad_input, [&] { read_point_mask(dir.file("m.mask"), 8); });
  expect_error(ErrorKind::bad_input, [&] { read_point_mask(dir.file("m.bits"), 20); });
}

TEST(ReadViewCounts, TextAndPly) {
  TempDir dir;
  write_text(dir.file("c.txt"), "0\n2\r\n5\n\n");
  EXPECT_EQ(read_view_counts(dir.file("c.txt"), 3), (std::vector<double>{0, 2, 5}));
  PointCloud c = three_points();
  c.extra.push_back({"view_count", ScalarType::uint16, {4, 0, 1}});
  write_ply(dir.file("c.ply"), c);
  EXPECT_EQ(read_view_counts(dir.file("c.ply"), 3), (std::vector<double>{4, 0, 1}));
  write_text(dir.file("bad.txt"), "1\n-2\n3\n");
  const Error e = expect_error(ErrorKind::bad_input, [&] { read_view_counts(dir.file("bad.txt"), 3); });
  EXPECT_NE(std::string(e.what()).find(":2"), std::string::npos) << e.what();
  expect_error(ErrorKind::bad_input, [&] { read_view_counts(dir.file("c.txt"), 4); });
  c.extra.pop_back();
  write_ply(dir.file("none.ply"), c);
  expect_error(ErrorKind::bad_input, [&] { read_view_counts(dir.file("none.ply"), 3); });
}

}  // namespace
}  // namespace pointvis
