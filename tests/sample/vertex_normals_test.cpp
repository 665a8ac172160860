#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <cstdint>
#include <set>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/io.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

// Unit cube [0,1]^3, two triangles per face, counter-clockwise seen from outside.
Mesh unit_cube() {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({static_cast<float>(i & 1), static_cast<float>((i >> 1) & 1), static_cast<float>((i >> 2) & 1)});
  // Each face as a quad a b c d, counter-clockwise from outside.
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Regular tetrahedron centred on the origin, outward winding.
Mesh regular_tetrahedron() {
  Mesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return m;
}

Vec3d centroid(const std::vector<Vec3f>& positions) {
  Vec3d sum;
  for (Vec3f p : positions) sum = sum + to_double(p);
  return sum * (1.0 / static_cast<double>(positions.size()));
}

TEST(VertexNormals, TestMeshesAreOutwardByConstruction) {
  // Guards the fixtures: every face normal points away from the centroid.
  for (const Mesh& m : {unit_cube(), regular_tetrahedron()}) {
    const Vec3d c = centroid(m.positions);
    for (const auto& t : m.triangles) {
      const Vec3d a = to_double(m.positions[t[0]]), b = to_double(m.positions[t[1]]), d = to_double(m.positions[t[2]]);
      const Vec3d face_center = (a + b + d) * (1.0 / 3);
      EXPECT_GT(dot(cross(b - a, d - a), face_center - c), 0);
    }
  }
}

TEST(VertexNormals, ClosedCubePointsOutward) {
  const Mesh cube = unit_cube();
  std::size_t isolated = 99;
  const auto normals = area_weighted_vertex_normals(cube, &isolated);
  EXPECT_EQ(isolated, 0u);
  ASSERT_EQ(normals.size(), 8u);
  const Vec3d c = centroid(cube.positions);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_NEAR(length(normals[i]), 1.0f, 1e-6f);
    EXPECT_GT(dot(to_double(normals[i]), to_double(cube.positions[i]) - c), 0) << "vertex " << i;
  }
}

TEST(VertexNormals, RegularTetrahedronNormalsAreRadial) {
  // By symmetry the three equal faces at a corner sum to a vector along the corner's direction.
  const Mesh tet = regular_tetrahedron();
  const auto normals = area_weighted_vertex_normals(tet);
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec3d radial = normalize(to_double(tet.positions[i]));
    EXPECT_NEAR(dot(to_double(normals[i]), radial), 1.0, 1e-6) << "vertex " << i;
  }
}

TEST(VertexNormals, FlatGridGivesThePlaneNormalExactly) {
  Mesh grid;
  const int n = 7;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) grid.positions.push_back({0.3f * static_cast<float>(i), 0.2f * static_cast<float>(j) * static_cast<float>(j), 2.5f});
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const auto v = [&](int x, int y) { return static_cast<std::uint32_t>(y * n + x); };
      grid.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      grid.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  for (Vec3f normal : area_weighted_vertex_normals(grid)) EXPECT_EQ(normal, (Vec3f{0, 0, 1}));
}

TEST(VertexNormals, WeightsFaceNormalsByArea) {
  // Vertex 0 is shared by triangle A in z = 0 (area 2, normal +z) and triangle B in x = 0
  // (area 1/2, normal +x). Twice-area normals: (0,0,4) + (1,0,0), so the normal is (1,0,4)/sqrt(17).
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  const auto normals = area_weighted_vertex_normals(m);
  const double s = std::sqrt(17.0);
  EXPECT_NEAR(normals[0].x, 1 / s, 1e-7);
  EXPECT_NEAR(normals[0].y, 0, 1e-7);
  EXPECT_NEAR(normals[0].z, 4 / s, 1e-7);
  EXPECT_EQ(normals[1], (Vec3f{0, 0, 1}));
  EXPECT_EQ(normals[3], (Vec3f{1, 0, 0}));
}

TEST(VertexNormals, IsolatedAndDegenerateVerticesGetZero) {
  Mesh m;
  // 0..2: a real triangle; 3..5: a degenerate one (collinear); 6: on no triangle.
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {6, 6, 6}, {7, 7, 7}, {9, 9, 9}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  std::size_t isolated = 0;
  const auto normals = area_weighted_vertex_normals(m, &isolated);
  EXPECT_EQ(isolated, 4u);
  for (std::size_t i = 3; i < 7; ++i) EXPECT_EQ(normals[i], (Vec3f{0, 0, 0}));
}

TEST(VertexNormals, IndexOutOfRangeNamesTheTriangle) {
  Mesh m = regular_tetrahedron();
  m.triangles.push_back({0, 1, 4});
  try {
    area_weighted_vertex_normals(m);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(e.where().element, 4);
    EXPECT_EQ(e.where().element_name, "triangle");
  }
}

TEST(VertexNormals, MeshVerticesToPointsKeepsUnusedVerticesWithTheNearestNormal) {
  Mesh m = regular_tetrahedron();
  m.positions.insert(m.positions.begin() + 2, Vec3f{40, 40, 40});  // unused, between used ones
  for (auto& t : m.triangles)
    for (auto& v : t)
      if (v >= 2) ++v;
  m.colors = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {10, 11, 12}, {13, 14, 15}};
  const PointCloud cloud = mesh_vertices_to_points(m);
  ASSERT_EQ(cloud.size(), 5u);
  ASSERT_EQ(cloud.colors.size(), 5u);
  ASSERT_EQ(cloud.normals.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(cloud.positions[i], m.positions[i]);
  EXPECT_EQ(cloud.colors[2], (Rgb8{7, 8, 9}));
  for (Vec3f n : cloud.normals) EXPECT_NEAR(length(n), 1.0f, 1e-6f);
  // The unused vertex (40, 40, 40) borrows the normal of the tetrahedron corner nearest to it.
  std::size_t nearest = 0;
  float best = 1e30f;
  for (std::size_t i : {0u, 1u, 3u, 4u}) {
    const Vec3f d = m.positions[i] - m.positions[2];
    if (dot(d, d) < best) {
      best = dot(d, d);
      nearest = i;
    }
  }
  EXPECT_EQ(cloud.normals[2], cloud.normals[nearest]);
}

TEST(VertexNormals, VerticesOnlyOnDegenerateTrianglesBorrowANormal) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}};
  m.triangles = {{0, 1, 2}, {1, 3, 1}};  // the second has zero area
  const PointCloud cloud = mesh_vertices_to_points(m);
  ASSERT_EQ(cloud.size(), 4u);
  EXPECT_EQ(cloud.normals[3], (Vec3f{0, 0, 1}));  // from vertex 1, the nearest with a normal
}

TEST(VertexNormals, MeshVerticesToPointsKeepsTheMeshsOwnNormals) {
  Mesh m = regular_tetrahedron();
  m.normals = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, 0, -1}};
  const PointCloud cloud = mesh_vertices_to_points(m);
  ASSERT_EQ(cloud.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(cloud.normals[i], m.normals[i]);
}

TEST(VertexNormals, DragonVerticesAreThePapersPointCount) {
  // The paper's 100,250-point dragon is every vertex of dragon_vrip_res2 (count from
  // data/README.md), including the few on no face or only on double-sided patches.
  const PlyData ply = read_ply(test::data_path("dragon_res2.ply"));
  Mesh mesh;
  mesh.positions = ply.points.positions;
  mesh.triangles = ply.triangles;
  std::size_t without_own_normal = 0;
  area_weighted_vertex_normals(mesh, &without_own_normal);
  EXPECT_GT(without_own_normal, 0u);  // the borrowing below is exercised on real data
  const PointCloud cloud = mesh_vertices_to_points(mesh);
  EXPECT_EQ(cloud.size(), 100250u);
  for (Vec3f n : cloud.normals) ASSERT_NEAR(length(n), 1.0f, 1e-5f);
}

TEST(VertexNormals, ReversedDuplicateTrianglesCancel) {
  // One triangle listed in both windings, with the corners rotated so that the two cross
  // products round differently: the sum is rounding noise and must count as no normal.
  Mesh m;
  m.positions = {{0.1f, 0.2f, 0.3f}, {1.7f, 0.1f, -0.4f}, {0.3f, 1.9f, 0.2f}};
  m.triangles = {{0, 1, 2}, {2, 1, 0}};
  std::size_t isolated = 0;
  const auto normals = area_weighted_vertex_normals(m, &isolated);
  EXPECT_EQ(isolated, 3u);
  for (Vec3f n : normals) EXPECT_EQ(n, (Vec3f{0, 0, 0}));
  EXPECT_THROW(mesh_vertices_to_points(m), Error);  // no vertex has a normal to lend
}

TEST(VertexNormals, SpotIsWoundOutward) {
  // Divergence theorem: for a closed outward-wound mesh, the sum over triangles of
  // area * dot(unit normal, triangle centroid - any point) is 3 * volume > 0. Area-weighted vertex
  // normals inherit that orientation.
  const PlyData ply = read_ply(test::data_path("spot.ply"));
  Mesh mesh;
  mesh.positions = ply.points.positions;
  mesh.triangles = ply.triangles;
  ASSERT_FALSE(mesh.triangles.empty());
  const Vec3d c = centroid(mesh.positions);
  double three_volume = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3d a = to_double(mesh.positions[t[0]]), b = to_double(mesh.positions[t[1]]),
                d = to_double(mesh.positions[t[2]]);
    three_volume += 0.5 * dot(cross(b - a, d - a), (a + b + d) * (1.0 / 3) - c);
  }
  EXPECT_GT(three_volume, 0);

  std::set<std::uint32_t> used;
  for (const auto& t : mesh.triangles) used.insert(t.begin(), t.end());
  const PointCloud cloud = mesh_vertices_to_points(mesh);
  EXPECT_EQ(cloud.size(), used.size());
  for (Vec3f n : cloud.normals) ASSERT_NEAR(length(n), 1.0f, 1e-5f);
}

}  // namespace
}  // namespace pointvis
