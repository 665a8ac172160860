#include <gtest/gtest.h>

#include <string>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "test_support.h"

namespace pointvis {
namespace {

Mesh read_text(const test::TempDir& dir, const std::string& text) {
  const std::string path = dir.file("mesh.obj");
  test::write_text(path, text);
  return read_obj(path);
}

Vec3d twice_area_normal(const Mesh& m, const std::array<std::uint32_t, 3>& t) {
  const Vec3d a = to_double(m.positions[t[0]]);
  return cross(to_double(m.positions[t[1]]) - a, to_double(m.positions[t[2]]) - a);
}

TEST(ObjRead, Triangle) {
  test::TempDir dir;
  const Mesh m = read_text(dir, "# a triangle\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ASSERT_EQ(m.positions.size(), 3u);
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(m.positions[1], (Vec3f{1, 0, 0}));
  EXPECT_TRUE(m.normals.empty());
  EXPECT_TRUE(m.colors.empty());
}

TEST(ObjRead, QuadAndPentagonAreTriangulated) {
  // A unit square (area 1) and a house-shaped pentagon (a 2x2 square with a roof of height 1,
  // area 5), both counter-clockwise in z = 0: 2 + 3 triangles, total area 6, all facing +z.
  test::TempDir dir;
  const Mesh m = read_text(dir,
                           "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                           "v 10 0 0\nv 12 0 0\nv 12 2 0\nv 11 3 0\nv 10 2 0\n"
                           "f 1 2 3 4\nf 5 6 7 8 9\n");
  ASSERT_EQ(m.triangles.size(), 5u);
  double area = 0;
  for (const auto& t : m.triangles) {
    const Vec3d n = twice_area_normal(m, t);
    EXPECT_GT(n.z, 0);
    area += 0.5 * length(n);
  }
  EXPECT_NEAR(area, 6.0, 1e-9);
  for (std::size_t t = 0; t < 2; ++t)
    for (std::uint32_t v : m.triangles[t]) EXPECT_LT(v, 4u);
  for (std::size_t t = 2; t < 5; ++t)
    for (std::uint32_t v : m.triangles[t]) EXPECT_GE(v, 4u);
}

TEST(ObjRead, VertexColoursBecomeBytes) {
  test::TempDir dir;
  const Mesh m = read_text(dir, "v 0 0 0 1 0 0\nv 1 0 0 0 1 0.5\nv 0 1 0 0 0 1\nf 1 2 3\n");
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[0], (Rgb8{255, 0, 0}));
  EXPECT_EQ(m.colors[1], (Rgb8{0, 255, 128}));  // 0.5 * 255 = 127.5 rounds up
  EXPECT_EQ(m.colors[2], (Rgb8{0, 0, 255}));
  EXPECT_EQ(m.positions[1], (Vec3f{1, 0, 0}));
}

TEST(ObjRead, ColoursOnSomeVerticesOnlyAreDropped) {
  test::TempDir dir;
  const Mesh m = read_text(dir, "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n");
  EXPECT_EQ(m.positions.size(), 3u);
  EXPECT_TRUE(m.colors.empty());
}

TEST(ObjRead, OneNormalPerVertexIsKept) {
  test::TempDir dir;
  const Mesh m = read_text(dir,
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                           "vn 0 0 1\nvn 0 0.6 0.8\n"
                           "f 1//1 2//1 3//2\nf 2//1 4//1 3//2\n");
  ASSERT_EQ(m.normals.size(), 4u);
  EXPECT_EQ(m.normals[0], (Vec3f{0, 0, 1}));
  EXPECT_EQ(m.normals[2], (Vec3f{0, 0.6f, 0.8f}));
}

TEST(ObjRead, DuplicateButEqualNormalsCountAsOne) {
  test::TempDir dir;
  const Mesh m = read_text(dir, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//1\nf 1//2 3//1 2//1\n");
  EXPECT_EQ(m.normals.size(), 3u);
}

TEST(ObjRead, FaceVaryingNormalsAreLeftEmpty) {
  // Vertex 1 gets two different normals (a sharp edge): no one-per-vertex normals exist.
  test::TempDir dir;
  const Mesh m = read_text(dir,
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nvn 1 0 0\n"
                           "f 1//1 2//1 3//1\nf 1//2 3//2 4//2\n");
  EXPECT_EQ(m.triangles.size(), 2u);
  EXPECT_TRUE(m.normals.empty());
}

TEST(ObjRead, NormalsMissingOnSomeCornersOrVerticesAreLeftEmpty) {
  test::TempDir dir;
  EXPECT_TRUE(read_text(dir, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2 3//1\n").normals.empty());
  // Vertex 4 is on no face, so it has no normal.
  EXPECT_TRUE(read_text(dir, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nvn 0 0 1\nf 1//1 2//1 3//1\n").normals.empty());
}

TEST(ObjRead, RelativeIndicesAndOtherStatementsAreRead) {
  test::TempDir dir;
  const Mesh m = read_text(dir,
                           "mtllib does_not_exist.mtl\no thing\ng part\ns 1\nusemtl red\n"
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                           "f -3/1 -2/2 -1/3\nl 1 2\n");
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
}

TEST(ObjRead, StatementsWeDoNotUseAreNotParsed) {
  // Malformed lines, points, skin weights and tags that tinyobjloader would mis-parse
  // (atoi overflow, float-to-int overflow, 3 x 8192-value allocations) are skipped unread.
  test::TempDir dir;
  const Mesh m = read_text(dir,
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                           "l 1 99999999999999999999\np 0\nvw 0 1e300 0.5\nt crease 8192/8192/8192\n"
                           "s nonsense\nvt nan nan\nf 1 2 3\n");
  EXPECT_EQ(m.triangles.size(), 1u);
}

TEST(ObjRead, ValuesBelowTheDoubleRangeReadAsZero) {
  test::TempDir dir;
  const Mesh m = read_text(dir, "v 1e-400 0 0\nv 1 0 0\nv 0 1 -3e-500\nf 1 2 3\n");
  EXPECT_EQ(m.positions[0], (Vec3f{0, 0, 0}));
  EXPECT_EQ(m.positions[2], (Vec3f{0, 1, 0}));
  EXPECT_THROW(read_text(dir, "v 1e400 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), Error);
}

TEST(ObjRead, CarriageReturnLineEndings) {
  test::TempDir dir;
  EXPECT_EQ(read_text(dir, "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n").triangles.size(), 1u);
  EXPECT_EQ(read_text(dir, "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r").triangles.size(), 1u);
}

TEST(ObjRead, MissingFileIsBadInput) {
  test::TempDir dir;
  try {
    read_obj(dir.file("absent.obj"));
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("absent.obj"), std::string::npos);
  }
}

struct MalformedObj {
  const char* file;
  int line;  // -1: no line, the message names the element instead
  const char* says;
};

class ObjCorpus : public ::testing::TestWithParam<MalformedObj> {};

TEST_P(ObjCorpus, FailsNamingTheLine) {
  const MalformedObj& c = GetParam();
  const std::string path = test::corpus_path(std::string("obj/") + c.file);
  const Error e = test::expect_bad_input([&] { read_obj(path); });
  EXPECT_EQ(e.where().file, path);
  EXPECT_EQ(e.where().line, c.line) << e.what();
  EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
}

INSTANTIATE_TEST_SUITE_P(
    ObjMalformed, ObjCorpus,
    ::testing::Values(MalformedObj{"nan_coordinate.obj", 3, "vertex 3 y"},
                      MalformedObj{"inf_coordinate.obj", 3, "vertex 3 y"},
                      MalformedObj{"non_numeric.obj", 2, "'zero'"},
                      MalformedObj{"two_coordinates.obj", 2, "2 numbers"},
                      MalformedObj{"colour_out_of_range.obj", 2, "[0, 1]"},
                      MalformedObj{"nan_normal.obj", 4, "normal ny"},
                      MalformedObj{"index_out_of_range.obj", 5, "vertex 7"},
                      MalformedObj{"negative_index_out_of_range.obj", 4, "corner 3"},
                      MalformedObj{"normal_index_out_of_range.obj", 5, "normal 4"},
                      MalformedObj{"zero_index.obj", 4, "non-zero"},
                      MalformedObj{"non_numeric_index.obj", 4, "'x'"},
                      MalformedObj{"index_overflow.obj", 4, "corner 3"},
                      MalformedObj{"two_corner_face.obj", 4, "at least 3"}),
    test::CorpusCaseName{});

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// Issue 10 item 7: an OBJ of pure garbage read as 0 points with exit 0.
TEST(ObjRead, GarbageIsAnErrorNotAnEmptyMesh) {
  test::TempDir dir;
  struct Case {
    std::string text;
    std::int64_t line;
    const char* says;
  };
  for (const Case& c : {Case{"hello world\nthis is not an obj\n", 1, "unknown statement 'hello'"},
                        Case{"1,5;2,5;3,5\n", 1, "unknown statement '1,5;2,5;3,5'"},
                        Case{"# a comment\nv 0 0 0\nv 1 0 0\nvertex 0 1 0\n", 4, "unknown statement 'vertex'"},
                        Case{std::string("v 0 0 0\nv\0 1 0 0\n", 17), 2, "NUL byte"}}) {
    const std::string path = dir.file("g.obj");
    test::write_text(path, c.text);
    try {
      read_obj(path);
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  // Every statement of the format is still accepted (and skipped unless read).
  const std::string path = dir.file("ok.obj");
  test::write_text(path, "mtllib a.mtl\no thing\ng part\ns off\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n"
                         "l 1 2\np 3\nf 1 2 3\n");
  EXPECT_EQ(read_obj(path).triangles.size(), 1u);
}

}  // namespace
}  // namespace pointvis
