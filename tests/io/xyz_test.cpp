#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/scan_io.h"
#include "test_support.h"

namespace pointvis {
namespace {

PointCloud read_text(const test::TempDir& dir, const std::string& text, const std::string& name = "cloud.xyz") {
  const std::string path = dir.file(name);
  test::write_text(path, text);
  return read_xyz(path);
}

TEST(XyzRead, ThreeColumns) {
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "1 2 3\n-4.5 5e-1 6\n");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0], (Vec3f{1, 2, 3}));
  EXPECT_EQ(cloud.positions[1], (Vec3f{-4.5f, 0.5f, 6}));
  EXPECT_FALSE(cloud.has_normals());
  EXPECT_FALSE(cloud.has_colors());
}

TEST(XyzRead, SixColumnsAreNormals) {
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "1 2 3 0 0 1\n4 5 6 0 -2 0\n");
  ASSERT_EQ(cloud.size(), 2u);
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_FALSE(cloud.has_colors());
  EXPECT_EQ(cloud.normals[0], (Vec3f{0, 0, 1}));
  EXPECT_EQ(cloud.normals[1], (Vec3f{0, -2, 0}));  // kept as given, not normalised
}

TEST(XyzRead, NineColumnsAreNormalsAndColours) {
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "1 2 3 0 1 0 0 128 255\n");
  ASSERT_EQ(cloud.size(), 1u);
  EXPECT_EQ(cloud.normals[0], (Vec3f{0, 1, 0}));
  EXPECT_EQ(cloud.colors[0], (Rgb8{0, 128, 255}));
}

TEST(XyzRead, CommasTabsAndSigns) {
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "1,2,3\n4\t5\t6\n  7 , 8 ,\t9  \n+1.5,-.25,10.\n", "cloud.csv");
  ASSERT_EQ(cloud.size(), 4u);
  EXPECT_EQ(cloud.positions[1], (Vec3f{4, 5, 6}));
  EXPECT_EQ(cloud.positions[2], (Vec3f{7, 8, 9}));
  EXPECT_EQ(cloud.positions[3], (Vec3f{1.5f, -0.25f, 10}));
}

TEST(XyzRead, CommentsBlankLinesAndCrlfAreSkipped) {
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "# x y z\r\n// exported\r\n\r\n   \r\n1 2 3\r\n  # indented comment\r\n4 5 6");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[1], (Vec3f{4, 5, 6}));  // last line without a newline
}

TEST(XyzRead, LoneCarriageReturnsEndLines) {
  // Taken as blanks they would join three lines of x y z into one of nine columns.
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "1 2 3\r4 5 6\r7 8 9\r");
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_FALSE(cloud.has_normals());
  EXPECT_EQ(cloud.positions[2], (Vec3f{7, 8, 9}));
}

TEST(XyzRead, ValuesBelowTheFloatRangeReadAsTheNearestFloat) {
  // Too small for a float is not an error: such a value is within rounding of zero.
  test::TempDir dir;
  const PointCloud cloud = read_text(dir, "1e-50 -1e-400 0.00000123456789e-40\n1e-45 12345e-50 0.0e999\n");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0].x, 0.0f);
  EXPECT_EQ(cloud.positions[0].y, 0.0f);
  EXPECT_TRUE(std::signbit(cloud.positions[0].y));
  EXPECT_EQ(cloud.positions[0].z, 0.0f);
  EXPECT_EQ(cloud.positions[1].x, std::numeric_limits<float>::denorm_min());
  EXPECT_EQ(cloud.positions[1].y, 0.0f);
  EXPECT_EQ(cloud.positions[1].z, 0.0f);
  // ... while too large is.
  EXPECT_THROW(read_text(dir, "1 2 12345e35\n"), Error);
  EXPECT_THROW(read_text(dir, "1 2 0.001e42\n"), Error);
}

TEST(XyzRead, EmptyFileIsAnEmptyCloud) {
  test::TempDir dir;
  EXPECT_TRUE(read_text(dir, "").empty());
  EXPECT_TRUE(read_text(dir, "# only a comment\n\n").empty());
}

TEST(XyzRead, MissingFileIsBadInput) {
  test::TempDir dir;
  try {
    read_xyz(dir.file("absent.xyz"));
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("absent.xyz"), std::string::npos);
  }
}

TEST(XyzWrite, RoundTripsEveryFloatExactly) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = {{0.1f, -1e-7f, 3.4028235e38f}, {std::numeric_limits<float>::denorm_min(), -0.0f, 12345.678f}};
  cloud.normals = {{0.267261f, 0.534522f, 0.801784f}, {0, 0, -1}};
  cloud.colors = {{0, 127, 255}, {1, 2, 3}};
  const std::string path = dir.file("out.xyz");
  write_xyz(path, cloud);
  const PointCloud back = read_xyz(path);
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.positions[i], cloud.positions[i]);
    EXPECT_EQ(back.normals[i], cloud.normals[i]);
    EXPECT_EQ(back.colors[i], cloud.colors[i]);
  }
}

TEST(XyzWrite, RoundTripsRandomBitPatterns) {
  // Floats of every magnitude, subnormals included, from random bit patterns (fixed LCG).
  test::TempDir dir;
  PointCloud cloud;
  std::uint64_t state = 12345;
  auto next_float = [&] {
    while (true) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      const auto bits = static_cast<std::uint32_t>(state >> 32);
      float f;
      std::memcpy(&f, &bits, sizeof f);
      if (std::isfinite(f)) return f;
    }
  };
  for (int i = 0; i < 3000; ++i) cloud.positions.push_back({next_float(), next_float(), next_float()});
  const std::string path = dir.file("random.xyz");
  write_xyz(path, cloud);
  const PointCloud back = read_xyz(path);
  ASSERT_EQ(back.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    // Bitwise, so that -0 and 0 are told apart.
    ASSERT_EQ(std::memcmp(&back.positions[i], &cloud.positions[i], sizeof(Vec3f)), 0) << "point " << i;
  }
}

TEST(XyzWrite, PositionsOnlyAndPositionsWithNormals) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = {{1, 2, 3}};
  write_xyz(dir.file("a.xyz"), cloud);
  EXPECT_EQ(test::read_text(dir.file("a.xyz")), "1 2 3\n");
  cloud.normals = {{0, 0, 1}};
  write_xyz(dir.file("b.xyz"), cloud);
  EXPECT_EQ(test::read_text(dir.file("b.xyz")), "1 2 3 0 0 1\n");
}

TEST(XyzWrite, ColoursWithoutNormalsAreRefused) {
  // Six columns read back as normals, so writing x y z r g b would not survive a round trip.
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = {{1, 2, 3}};
  cloud.colors = {{10, 20, 30}};
  try {
    write_xyz(dir.file("c.xyz"), cloud);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_argument);
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("c.xyz")));
}

TEST(XyzWrite, InvalidCloudIsRefused) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = {{1, 2, 3}, {4, 5, 6}};
  cloud.normals = {{0, 0, 1}};  // one normal for two points
  EXPECT_THROW(write_xyz(dir.file("d.xyz"), cloud), Error);
  EXPECT_FALSE(std::filesystem::exists(dir.file("d.xyz")));
}

// One malformed file per failure, each naming the line it fails on.
struct MalformedXyz {
  const char* file;
  int line;
  const char* says;  // a word the message must contain
};

class XyzCorpus : public ::testing::TestWithParam<MalformedXyz> {};

TEST_P(XyzCorpus, FailsNamingTheLine) {
  const MalformedXyz& c = GetParam();
  const std::string path = test::corpus_path(std::string("xyz/") + c.file);
  const Error e = test::expect_bad_input([&] { read_xyz(path); });
  EXPECT_EQ(e.where().file, path);
  EXPECT_EQ(e.where().line, c.line) << e.what();
  EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
}

INSTANTIATE_TEST_SUITE_P(
    XyzMalformed, XyzCorpus,
    ::testing::Values(MalformedXyz{"non_numeric.xyz", 4, "'abc' is not a number"},
                      MalformedXyz{"inconsistent_columns.xyz", 3, "3 columns; expected 6 (as the first line)"},
                      MalformedXyz{"colour_300.xyz", 2, "'300' is not a colour"},
                      MalformedXyz{"empty_column.xyz", 1, "empty column"},
                      MalformedXyz{"trailing_comma.xyz", 2, "both blanks and commas"},
                      MalformedXyz{"float_overflow.xyz", 2, "does not fit a 32-bit float"},
                      MalformedXyz{"too_many_columns.xyz", 2, "12 columns; expected 3"},
                      MalformedXyz{"trailing_garbage.xyz", 2, "not a number"}),
    test::CorpusCaseName{});

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// Issue 12: read_xyz is read_text_columns' automatic mode: one parser, one set of rules.
TEST(XyzRead, IsTheTextColumnsParser) {
  test::TempDir dir;
  const std::string text = "x;y;z;intensity\n1;2;3;4\n5;6;7;8\n";
  test::write_text(dir.file("a.xyz"), text);
  test::write_text(dir.file("a.csv"), text);
  const PointCloud xyz = read_xyz(dir.file("a.xyz")), csv = read_text_columns(dir.file("a.csv"));
  EXPECT_EQ(xyz.positions, csv.positions);
  ASSERT_EQ(xyz.extra.size(), 1u);
  EXPECT_EQ(xyz.extra[0].values, csv.extra[0].values);
}

// Issue 10 item 6: NaN points keep their slot, a zero normal is "no normal".
TEST(XyzRead, UnusablePointsKeepTheirSlot) {
  test::TempDir dir;
  test::write_text(dir.file("n.xyz"), "1 2 3 0 0 1\nnan nan nan 0 0 1\n4 5 inf 0 0 0\n");
  const PointCloud cloud = read_xyz(dir.file("n.xyz"));
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_TRUE(std::isnan(cloud.positions[1].x));
  EXPECT_TRUE(std::isinf(cloud.positions[2].z));
  EXPECT_EQ(cloud.normals[2], (Vec3f{0, 0, 0}));
  // And write_xyz writes them back as they are.
  write_xyz(dir.file("back.xyz"), cloud);
  const PointCloud back = read_xyz(dir.file("back.xyz"));
  EXPECT_TRUE(std::isnan(back.positions[1].y));
  EXPECT_TRUE(std::isinf(back.positions[2].z));
}

// Issue 10 item 5: world coordinates written with the digits of their double, read back relative
// to an origin.
TEST(XyzWrite, UtmCoordinatesRoundTrip) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 0};
  cloud.positions = {{1.47f, 8.97f, 100.76f}, {9.5f, 0.25f, 90}};
  write_xyz(dir.file("utm.xyz"), cloud);
  const std::string text = test::read_text(dir.file("utm.xyz"));
  EXPECT_EQ(text.rfind("500001.47", 0), 0u) << text;
  const PointCloud back = read_xyz(dir.file("utm.xyz"));
  EXPECT_EQ(back.origin, (Vec3d{500001, 4000000, 0}));  // floor of the smallest x and y
  for (std::size_t i = 0; i < 2; ++i) {
    const Vec3d a = cloud.origin + to_double(cloud.positions[i]), b = back.origin + to_double(back.positions[i]);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.z, b.z);  // below 1e4: the float nearest to the text, as written
  }
}

}  // namespace
}  // namespace pointvis
