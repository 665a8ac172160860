#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

// A tetrahedron (outward) plus one vertex on no face (index 2), as ASCII PLY with an extra
// per-vertex property `quality` = 10 * index, so that dropped vertices show in the extras.
std::string tetra_ply(bool with_normals) {
  std::string s = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n";
  if (with_normals) s += "property float nx\nproperty float ny\nproperty float nz\n";
  s += "property float quality\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
  const char* positions[5] = {"1 1 1", "1 -1 -1", "9 9 9", "-1 1 -1", "-1 -1 1"};
  for (int i = 0; i < 5; ++i) {
    s += positions[i];
    if (with_normals) s += " 0 0 1";
    s += ' ';
    s += std::to_string(10 * i);
    s += '\n';
  }
  s += "3 0 1 3\n3 0 4 1\n3 0 3 4\n3 1 4 3\n";
  return s;
}

const ScalarAttribute* find_extra(const PointCloud& cloud, const std::string& name) {
  for (const ScalarAttribute& a : cloud.extra)
    if (a.name == name) return &a;
  return nullptr;
}

TEST(ReadByExtension, XyzTextUnderEveryExtensionAnyCase) {
  test::TempDir dir;
  for (const char* name : {"a.xyz", "b.txt", "c.pts", "d.csv", "E.XYZ", "f.Txt"}) {
    const std::string path = dir.file(name);
    test::write_text(path, "1 2 3\n4 5 6\n");
    const PointCloud cloud = read_point_cloud(path);
    ASSERT_EQ(cloud.size(), 2u) << name;
    EXPECT_EQ(cloud.positions[1], (Vec3f{4, 5, 6})) << name;
  }
}

TEST(ReadByExtension, ObjGivesMeshVerticesToPoints) {
  test::TempDir dir;
  const std::string path = dir.file("m.obj");
  test::write_text(path, "v 0 0 0\nv 1 0 0\nv 7 7 7\nv 0 1 0\nf 1 2 4\n");
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 4u);  // every vertex, the unused one with its nearest neighbour's normal
  EXPECT_EQ(cloud.positions[3], (Vec3f{0, 1, 0}));
  for (Vec3f n : cloud.normals) EXPECT_EQ(n, (Vec3f{0, 0, 1}));
  const Mesh mesh = read_mesh(path);
  EXPECT_EQ(mesh.positions.size(), 4u);
  EXPECT_EQ(mesh.triangles.size(), 1u);
}

TEST(ReadByExtension, PlyMeshWithoutNormalsGetsAreaWeightedNormalsAndKeepsExtras) {
  test::TempDir dir;
  const std::string path = dir.file("tetra.PLY");
  test::write_text(path, tetra_ply(false));
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 5u);  // every vertex, the unused one too
  ASSERT_EQ(cloud.normals.size(), 5u);
  const ScalarAttribute* quality = find_extra(cloud, "quality");
  ASSERT_NE(quality, nullptr);
  EXPECT_EQ(quality->values, (std::vector<double>{0, 10, 20, 30, 40}));
  // Regular tetrahedron: area-weighted normals are radial.
  for (std::size_t i : {0u, 1u, 3u, 4u})
    EXPECT_NEAR(dot(to_double(cloud.normals[i]), normalize(to_double(cloud.positions[i]))), 1.0, 1e-6);

  // The same points as mesh_vertices_to_points of the mesh.
  const PointCloud expected = mesh_vertices_to_points(read_mesh(path));
  ASSERT_EQ(expected.size(), cloud.size());
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(expected.positions[i], cloud.positions[i]);
    EXPECT_EQ(expected.normals[i], cloud.normals[i]);
  }
}

TEST(ReadByExtension, PlyMeshWithNormalsIsItsVerticesAsTheyAre) {
  test::TempDir dir;
  const std::string path = dir.file("tetra.ply");
  test::write_text(path, tetra_ply(true));
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 5u);  // the unused vertex stays
  EXPECT_EQ(cloud.positions[2], (Vec3f{9, 9, 9}));
  for (Vec3f n : cloud.normals) EXPECT_EQ(n, (Vec3f{0, 0, 1}));
  const ScalarAttribute* quality = find_extra(cloud, "quality");
  ASSERT_NE(quality, nullptr);
  EXPECT_EQ(quality->values.size(), 5u);
}

TEST(ReadByExtension, PlyWithoutFacesIsAPointCloudNotAMesh) {
  test::TempDir dir;
  const std::string path = dir.file("points.ply");
  test::write_text(path,
                   "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n1 2 3\n4 5 6\n");
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_FALSE(cloud.has_normals());
  try {
    read_mesh(path);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(e.where().file, path);
  }
}

TEST(ReadByExtension, UnknownExtensionListsTheSupportedOnes) {
  test::TempDir dir;
  for (const char* name : {"cloud.e57", "cloud", "cloud.ply.gz"}) {
    const std::string path = dir.file(name);
    test::write_text(path, "1 2 3\n");
    try {
      read_point_cloud(path);
      FAIL() << name << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_EQ(e.where().file, path);
      EXPECT_NE(std::string(e.what()).find(".ply"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(".xyz"), std::string::npos) << e.what();
    }
  }
  const std::string text = dir.file("cloud.xyz");
  test::write_text(text, "1 2 3\n");
  try {
    read_mesh(text);
    FAIL() << "XYZ read as a mesh";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find(".obj"), std::string::npos) << e.what();
  }
}

TEST(ReadByExtension, WritePointCloudByExtension) {
  test::TempDir dir;
  PointCloud cloud;
  cloud.positions = {{1, 2, 3}, {-4, 5.5f, 6}};
  cloud.normals = {{0, 0, 1}, {1, 0, 0}};
  cloud.colors = {{1, 2, 3}, {250, 251, 252}};
  for (const char* name : {"out.xyz", "out.TXT", "out.ply"}) {
    const std::string path = dir.file(name);
    write_point_cloud(path, cloud);
    const PointCloud back = read_point_cloud(path);
    ASSERT_EQ(back.size(), 2u) << name;
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(back.positions[i], cloud.positions[i]) << name;
      EXPECT_EQ(back.normals[i], cloud.normals[i]) << name;
      EXPECT_EQ(back.colors[i], cloud.colors[i]) << name;
    }
  }
  try {
    write_point_cloud(dir.file("out.e57"), cloud);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_argument);
    EXPECT_NE(std::string(e.what()).find(".ply"), std::string::npos) << e.what();
  }
  // PCD keeps everything; LAS keeps positions (to its scale: at the largest coordinate, 6, a
  // float resolves 3.6e-7, so the step is 1e-6) and colours, and has no normals.
  {
    write_point_cloud(dir.file("out.pcd"), cloud);
    const PointCloud back = read_point_cloud(dir.file("out.pcd"));
    ASSERT_EQ(back.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(back.positions[i], cloud.positions[i]);
      EXPECT_EQ(back.normals[i], cloud.normals[i]);
      EXPECT_EQ(back.colors[i], cloud.colors[i]);
    }
    write_point_cloud(dir.file("out.las"), cloud);
    const PointCloud las = read_point_cloud(dir.file("out.las"));
    ASSERT_EQ(las.size(), 2u);
    EXPECT_FALSE(las.has_normals());
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(las.positions[i].x, cloud.positions[i].x, 2e-6);
      EXPECT_NEAR(las.positions[i].y, cloud.positions[i].y, 2e-6);
      EXPECT_NEAR(las.positions[i].z, cloud.positions[i].z, 2e-6);
      EXPECT_EQ(las.colors[i], cloud.colors[i]);
    }
  }
  // The visible flag has no column in XYZ text; refusing beats dropping it silently.
  const std::vector<std::uint8_t> visible = {1, 0};
  PlyWriteOptions options;
  options.visible = visible;
  EXPECT_THROW(write_point_cloud(dir.file("flags.xyz"), cloud, options), Error);
  EXPECT_FALSE(std::filesystem::exists(dir.file("flags.xyz")));
}

}  // namespace
}  // namespace pointvis

namespace pointvis {
namespace {

// Issue 10 item 5: LAS georeferencing was dropped (a point at (500001.47, 4000008.97, 100.76) was
// written as (1.47, 8.97, 100.76)). Every writer now writes world coordinates and every reader
// gives them back, through PointCloud::origin.
TEST(ReadByExtension, UtmCoordinatesRoundTripThroughEveryFormat) {
  test::TempDir dir;
  // What read_las gives for a UTM scan: an origin and small float remainders.
  PointCloud cloud;
  cloud.origin = {500000, 4000000, 100};
  cloud.positions = {{1.47f, 8.97f, 0.76f}, {0, 0, 0}, {9.53f, 0.25f, 3.5f}};
  cloud.colors = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  const Vec3d utm = cloud.origin + to_double(cloud.positions[0]);
  EXPECT_NEAR(utm.x, 500001.47, 1e-6);
  for (const char* name : {"utm.ply", "utm.pcd", "utm.las", "utm.xyz"}) {
    const std::string path = dir.file(name);
    write_point_cloud(path, name == std::string("utm.xyz") ? [&] {
      PointCloud with_normals = cloud;  // XYZ text needs normals to keep colours
      with_normals.normals.assign(3, Vec3f{0, 0, 1});
      return with_normals;
    }() : cloud);
    const PointCloud back = read_point_cloud(path);
    ASSERT_EQ(back.size(), 3u) << name;
    // LAS resolves what a float resolves at the largest local coordinate (9.53 * 2^-23 = 1.1e-6,
    // rounded up to a decimal step of 1e-5: within half of it); the others write the double world
    // coordinate itself (z, 100..103.5, stays a float: within 8e-6).
    const double tolerance = name == std::string("utm.las") ? 5e-6 + 1e-9 : 1e-5;
    for (std::size_t i = 0; i < 3; ++i) {
      const Vec3d a = cloud.origin + to_double(cloud.positions[i]), b = back.origin + to_double(back.positions[i]);
      EXPECT_NEAR(a.x, b.x, tolerance) << name << " point " << i;
      EXPECT_NEAR(a.y, b.y, tolerance) << name << " point " << i;
      EXPECT_NEAR(a.z, b.z, tolerance) << name << " point " << i;
      EXPECT_EQ(back.colors[i], cloud.colors[i]) << name;
    }
    // The local positions are small again: floats keep the millimetres.
    EXPECT_LT(std::abs(back.positions[0].x), 20.0f) << name;
    EXPECT_LT(std::abs(back.positions[0].y), 20.0f) << name;
  }
}

// A mesh's vertices must be usable, although a cloud's need not be.
TEST(ReadByExtension, MeshWithANaNVertexIsAnError) {
  test::TempDir dir;
  const std::string path = dir.file("m.ply");
  test::write_text(path, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  for (bool as_mesh : {true, false}) {
    try {
      as_mesh ? static_cast<void>(read_mesh(path)) : static_cast<void>(read_point_cloud(path));
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.where().element, 1) << e.what();
      EXPECT_NE(std::string(e.what()).find("vertex 1: position is NaN"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace pointvis
