// The chunked readers (include/pointvis/point_stream.h) against the whole-file readers: point i of
// a chunk stream must equal point i of read_point_cloud bit for bit, at every chunk size, and a bad
// file must fail with the same message, naming the same vertex, line or byte.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/point_stream.h"
#include "pointvis/scan_io.h"
#include "stream_test_support.h"
#include "test_support.h"

namespace pointvis {
namespace {

using test::read_in_chunks;
using test::TempDir;

bool same_bits(Vec3f a, Vec3f b) {
  return std::bit_cast<std::uint32_t>(a.x) == std::bit_cast<std::uint32_t>(b.x) &&
         std::bit_cast<std::uint32_t>(a.y) == std::bit_cast<std::uint32_t>(b.y) &&
         std::bit_cast<std::uint32_t>(a.z) == std::bit_cast<std::uint32_t>(b.z);
}

void expect_same_points(const PointCloud& whole, const PointCloud& chunked) {
  ASSERT_EQ(chunked.size(), whole.size());
  EXPECT_EQ(chunked.origin, whole.origin);
  ASSERT_EQ(chunked.has_normals(), whole.has_normals());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < whole.size(); ++i) {
    differ += !same_bits(whole.positions[i], chunked.positions[i]);
    if (whole.has_normals()) differ += !same_bits(whole.normals[i], chunked.normals[i]);
  }
  EXPECT_EQ(differ, 0u);
}

void expect_chunks_match(const std::string& path) {
  SCOPED_TRACE(path);
  const PointCloud whole = read_point_cloud(path);
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{1000}, std::size_t{1} << 20}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    expect_same_points(whole, test::read_in_chunks_in_file_frame(path, chunk));
  }
  const PointFileInfo info = inspect_point_file(path);
  EXPECT_EQ(count_points(info), whole.size());
  EXPECT_EQ(info.has_normals, whole.has_normals());
}

// A cloud with awkward values: negative zeros, subnormals, large and tiny magnitudes.
PointCloud awkward_cloud(std::size_t n, bool normals) {
  PointCloud c = test::random_sphere({1.5f, -2.0f, 1e3f}, 7.25f, n, 3);
  c.positions[0] = {-0.0f, 1e-40f, 3.4e38f};
  c.positions[1] = {1e-30f, -1e30f, 0.1f};
  if (!normals) c.normals.clear();
  return c;
}

TEST(PointStream, BinaryPlyLayoutsReadAsReadPly) {
  TempDir dir;
  for (bool normals : {false, true}) {
    PointCloud cloud = awkward_cloud(5003, normals);
    cloud.colors.assign(cloud.size(), Rgb8{1, 2, 3});
    cloud.extra.push_back(ScalarAttribute{"intensity", ScalarType::float64, std::vector<double>(cloud.size(), 0.5)});
    for (PlyFormat format : {PlyFormat::binary_little_endian, PlyFormat::binary_big_endian, PlyFormat::ascii}) {
      const std::string path = dir.file("cloud" + std::to_string(normals) + std::to_string(static_cast<int>(format)) + ".ply");
      PlyWriteOptions options;
      options.format = format;
      write_ply(path, cloud, options);
      expect_chunks_match(path);
    }
  }
}

TEST(PointStream, PlyPropertyTypesAndElementsBeforeTheVertices) {
  TempDir dir;
  // double x, int y, uchar z, float normals out of order, and a fixed-size element before 'vertex'.
  std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment test\nelement camera 2\nproperty float a\nproperty short b\n"
      "element vertex 300\nproperty float nz\nproperty double x\nproperty int y\nproperty uchar z\n"
      "property float nx\nproperty float ny\nend_header\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  auto put = [&](auto v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof v);
  };
  for (int k = 0; k < 2; ++k) {
    put(1.5f);
    put(std::int16_t{-3});
  }
  for (int i = 0; i < 300; ++i) {
    put(1.0f);
    put(0.1 * i - 7.3);
    put(std::int32_t{-1000000 + 7 * i});
    put(static_cast<std::uint8_t>(i));
    put(0.25f);
    put(-0.5f);
  }
  const std::string path = dir.file("types.ply");
  test::write_bytes(path, bytes);
  expect_chunks_match(path);
  // y is an int near -1e6: read_ply keeps it relative to an origin, which the reader finds out.
  bool repeated = false;
  EXPECT_EQ(test::read_in_chunks_in_file_frame(path, 1000, &repeated).origin, (Vec3d{0, -1000000, 0}));
  EXPECT_TRUE(repeated);
  // The same in ascii, the element before the vertices taking two lines.
  std::string ascii =
      "ply\nformat ascii 1.0\nelement camera 2\nproperty float a\nelement vertex 4\nproperty double x\n"
      "property float y\nproperty float z\nend_header\n1.5\n2.5\n0.1 -2 3e-3\n1 2 3\n-4.25 5 6\n7 8 9\n";
  test::write_text(dir.file("ascii.ply"), ascii);
  expect_chunks_match(dir.file("ascii.ply"));
}

TEST(PointStream, LasEveryPointFormat) {
  TempDir dir;
  for (int format = 0; format <= 10; ++format) {
    SCOPED_TRACE("format " + std::to_string(format));
    test::LasPoints las;
    las.format = format;
    // UTM-like coordinates: read_las moves the origin to keep the resolution.
    las.offset = {500000.0, 4000000.0, 100.0};
    las.scale = {0.001, 0.001, 0.01};
    for (int i = 0; i < 777; ++i) las.xyz.push_back({i * 131 - 50000, 90000 - i * 17, i % 50});
    std::string name = "f";
    name += std::to_string(format);
    const std::string path = dir.file(name + ".las");
    test::write_test_las(path, las);
    expect_chunks_match(path);
    const LasData data = read_las(path);
    const PointFileInfo info = inspect_point_file(path);
    EXPECT_EQ(info.origin, data.points.origin);
    EXPECT_EQ(info.record_size, data.header.point_record_length);
  }
}

TEST(PointStream, LasHeaderBoundsThatMisleadAreFoundOut) {
  TempDir dir;
  test::LasPoints las;
  las.offset = {500000.0, 4000000.0, 0.0};
  for (int i = 0; i < 100; ++i) las.xyz.push_back({i * 1000, -i * 1000, i});
  las.true_bounds = false;  // zeros: the header-bounds origin is (0, 0, 0), read_las's is not
  const std::string path = dir.file("zero_bounds.las");
  test::write_test_las(path, las);
  const LasData data = read_las(path);
  PointChunkReader reader(path);
  PointChunk chunk;
  while (reader.next(chunk, 33)) {
  }
  EXPECT_NE(reader.info().origin, data.points.origin);
  const Vec3d found = origin_for_bounds(reader.info(), reader.coordinate_bounds());
  EXPECT_EQ(found, data.points.origin);
  PointReadOptions again;
  again.origin = found;
  expect_same_points(data.points, read_in_chunks(path, 33, again));
}

TEST(PointStream, XyzLineEndsCommentsAndChunkBoundaries) {
  TempDir dir;
  // Every line-end style, comments and blank lines in between, a last line without newline; blanks
  // or commas between the values (one kind per line, as the text reader requires).
  std::string text = "# header comment\n\n";
  for (int i = 0; i < 500; ++i) {
    const std::string sep = i % 4 == 0 ? "," : " ";
    text += std::to_string(i) + sep + std::to_string(i * 0.5) + sep + "-" + std::to_string(i) + "e-2" + sep + "0" + sep +
            "0" + sep + "1";
    text += i % 3 == 0 ? "\r\n" : i % 3 == 1 ? "\r" : "\n";
    if (i % 50 == 0) text += "   // comment\n\t\n";
  }
  text += "1 2 3 0 1 0";
  const std::string path = dir.file("lines.xyz");
  test::write_text(path, text);
  expect_chunks_match(path);
  EXPECT_FALSE(inspect_point_file(path).count_known);
  // Three columns.
  test::write_text(dir.file("three.xyz"), "1 2 3\n4 5 6\n\n7 8 9\n");
  expect_chunks_match(dir.file("three.xyz"));
  // Georeferenced coordinates, the smallest not first: read_xyz's origin is found after a pass.
  std::string utm;
  for (int i = 0; i < 300; ++i)
    utm += std::to_string(500000.125 + (i * 37 % 101) * 0.5) + " " + std::to_string(4000000.5 - i * 0.25) + " " +
           std::to_string(i % 7) + "\n";
  test::write_text(dir.file("utm.xyz"), utm);
  expect_chunks_match(dir.file("utm.xyz"));
  EXPECT_NE(read_point_cloud(dir.file("utm.xyz")).origin, (Vec3d{}));
  // No data at all.
  test::write_text(dir.file("empty.xyz"), "# nothing\n\n");
  expect_chunks_match(dir.file("empty.xyz"));
}

TEST(PointStream, SelectReadsAnyRangeOfFixedRecords) {
  TempDir dir;
  const PointCloud cloud = awkward_cloud(1000, true);
  const std::string path = dir.file("range.ply");
  write_ply(path, cloud);
  PointChunkReader reader(path);
  reader.select(123, 456);
  PointChunk chunk;
  std::uint64_t next = 123;
  while (reader.next(chunk, 50)) {
    EXPECT_EQ(chunk.first, next);
    for (std::size_t i = 0; i < chunk.size(); ++i) EXPECT_TRUE(same_bits(chunk.positions[i], cloud.positions[next + i]));
    next += chunk.size();
  }
  EXPECT_EQ(next, 456u);
  reader.select(990);  // to the end
  ASSERT_TRUE(reader.next(chunk, 100));
  EXPECT_EQ(chunk.size(), 10u);
  EXPECT_FALSE(reader.next(chunk, 100));
  // Text has no fixed records.
  test::write_text(dir.file("t.xyz"), "1 2 3\n");
  PointChunkReader text(dir.file("t.xyz"));
  EXPECT_THROW(text.select(1), Error);
}

// The chunked reader must refuse exactly what the whole-file reader refuses, with its message.
std::string whole_error(const std::string& path) {
  try {
    read_point_cloud(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
std::string chunked_error(const std::string& path, std::size_t chunk) {
  try {
    read_in_chunks(path, chunk);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  return "no error";
}

TEST(PointStream, BadRecordsFailAsTheWholeFileReadersFail) {
  TempDir dir;
  PointCloud cloud = awkward_cloud(3000, true);
  // A NaN coordinate at vertex 2345 and a zero normal at vertex 1234, in every PLY encoding: the
  // points keep their slots (PointCloud), the zero normal reads as "no normal", chunked as whole.
  // In ascii, a token that is no number at vertex 2000 is an error, the same one.
  for (PlyFormat format : {PlyFormat::binary_little_endian, PlyFormat::binary_big_endian, PlyFormat::ascii}) {
    const std::string path = dir.file("bad" + std::to_string(static_cast<int>(format)) + ".ply");
    PlyWriteOptions options;
    options.format = format;
    PointCloud patched = cloud;
    patched.normals[1234] = {0, 0, 0};
    write_ply(path, patched, options);
    // Patch the value after writing (the writer checks its input).
    std::string bytes = test::read_text(path);
    const std::size_t payload = bytes.find("end_header\n") + 11;
    auto line_start = [&](int line) {
      std::size_t at = payload;
      for (int k = 0; k < line; ++k) at = bytes.find('\n', at) + 1;
      return at;
    };
    if (format != PlyFormat::ascii) {
      // All ones: a NaN in either byte order. y of vertex 2345 (24-byte records).
      std::memset(bytes.data() + payload + 2345 * 24 + 4, 0xFF, 4);
    } else {
      const std::size_t at = line_start(2345);
      bytes.replace(at, bytes.find(' ', at) - at, "nan");
    }
    test::write_text(path, bytes);
    expect_chunks_match(path);
    const PointCloud whole = read_point_cloud(path);
    EXPECT_TRUE(std::isnan(whole.positions[2345].x) || std::isnan(whole.positions[2345].y));
    EXPECT_EQ(whole.normals[1234], (Vec3f{0, 0, 0}));
    if (format == PlyFormat::ascii) {
      const std::size_t at = line_start(2000);
      bytes.replace(at, bytes.find(' ', at) - at, "1.5x");
      test::write_text(path, bytes);
      for (std::size_t chunk : {std::size_t{1000}, std::size_t{7}}) EXPECT_EQ(chunked_error(path, chunk), whole_error(path));
      EXPECT_NE(whole_error(path), "no error");
    }
  }
  // Truncated binary PLY: the whole-file reader's message.
  write_ply(dir.file("cut.ply"), cloud);
  std::string bytes = test::read_text(dir.file("cut.ply"));
  test::write_text(dir.file("cut.ply"), bytes.substr(0, bytes.size() - 30));
  EXPECT_EQ(chunked_error(dir.file("cut.ply"), 100), whole_error(dir.file("cut.ply")));
  // Ascii PLY that ends early.
  PlyWriteOptions ascii;
  ascii.format = PlyFormat::ascii;
  write_ply(dir.file("short.ply"), cloud, ascii);
  bytes = test::read_text(dir.file("short.ply"));
  test::write_text(dir.file("short.ply"), bytes.substr(0, bytes.rfind('\n', bytes.size() - 2) + 1));
  EXPECT_EQ(chunked_error(dir.file("short.ply"), 100), whole_error(dir.file("short.ply")));
  // XYZ: a bad token on line 1500, and a change of column count on line 2001.
  std::string text;
  for (int i = 0; i < 3000; ++i) text += std::to_string(i) + " 1 2\n";
  std::string bad = text;
  bad.replace(bad.find("1499 1 2"), 8, "1499 x 2");
  test::write_text(dir.file("bad.xyz"), bad);
  for (std::size_t chunk : {std::size_t{100}, std::size_t{1} << 20})
    EXPECT_EQ(chunked_error(dir.file("bad.xyz"), chunk), whole_error(dir.file("bad.xyz")));
  std::string columns = text;
  columns.replace(columns.find("2000 1 2\n"), 9, "2000 1 2 0 0 1\n");
  test::write_text(dir.file("columns.xyz"), columns);
  for (std::size_t chunk : {std::size_t{100}, std::size_t{1} << 20})
    EXPECT_EQ(chunked_error(dir.file("columns.xyz"), chunk), whole_error(dir.file("columns.xyz")));
  // LAS that claims more points than it holds.
  test::LasPoints las;
  for (int i = 0; i < 10; ++i) las.xyz.push_back({i, i, i});
  test::write_test_las(dir.file("cut.las"), las);
  bytes = test::read_text(dir.file("cut.las"));
  test::write_text(dir.file("cut.las"), bytes.substr(0, bytes.size() - 5));
  EXPECT_EQ(chunked_error(dir.file("cut.las"), 3), whole_error(dir.file("cut.las")));
}

TEST(PointStream, RefusesWhatItCannotStreamWithAReason) {
  TempDir dir;
  test::write_text(dir.file("lists.ply"),
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                   "property list uchar int ids\nend_header\n1 2 3 2 5 6\n");
  try {
    PointChunkReader reader(dir.file("lists.ply"));
    ADD_FAILURE() << "a vertex element with a list was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("list property"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lists.ply"), std::string::npos) << e.what();
  }
  test::write_text(dir.file("x.laz"), "LASF");
  EXPECT_THROW(PointChunkReader(dir.file("x.laz")), Error);
  test::write_text(dir.file("x.pcd"), "");
  EXPECT_THROW(PointChunkReader(dir.file("x.pcd")), Error);
  EXPECT_THROW(PointChunkReader(dir.file("absent.ply")), Error);
  test::write_text(dir.file("notply.ply"), "hello\n");
  EXPECT_EQ(chunked_error(dir.file("notply.ply"), 10), whole_error(dir.file("notply.ply")));
}

}  // namespace
}  // namespace pointvis
