#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/sample.h"

namespace pointvis {
namespace {

Mesh unit_square() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// Unit sphere from an icosahedron subdivided `levels` times; outward winding.
Mesh icosphere(int levels) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  Mesh m;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3f& p : m.positions) p = normalize(p);
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoints;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      const auto found = midpoints.find(key);
      if (found != midpoints.end()) return found->second;
      m.positions.push_back(normalize(m.positions[a] + m.positions[b]));
      const auto index = static_cast<std::uint32_t>(m.positions.size() - 1);
      midpoints.emplace(key, index);
      return index;
    };
    std::vector<std::array<std::uint32_t, 3>> finer;
    for (const auto& tri : m.triangles) {
      const std::uint32_t ab = midpoint(tri[0], tri[1]), bc = midpoint(tri[1], tri[2]), ca = midpoint(tri[2], tri[0]);
      finer.push_back({tri[0], ab, ca});
      finer.push_back({tri[1], bc, ab});
      finer.push_back({tri[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    m.triangles = std::move(finer);
  }
  return m;
}

double angle_between(Vec3d a, Vec3d b) {
  return std::acos(std::clamp(dot(normalize(a), normalize(b)), -1.0, 1.0));
}

TEST(SampleMesh, IcosphereFixtureIsOutward) {
  const Mesh sphere = icosphere(2);
  for (const auto& tri : sphere.triangles) {
    const Vec3d a = to_double(sphere.positions[tri[0]]), b = to_double(sphere.positions[tri[1]]),
                c = to_double(sphere.positions[tri[2]]);
    EXPECT_GT(dot(cross(b - a, c - a), a + b + c), 0);
  }
}

TEST(SampleMesh, PointsLieOnTheUnitSquare) {
  SampleSettings settings;
  settings.count = 5000;
  const PointCloud cloud = sample_mesh(unit_square(), settings);
  ASSERT_EQ(cloud.size(), 5000u);
  ASSERT_EQ(cloud.normals.size(), 5000u);
  EXPECT_TRUE(cloud.colors.empty());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f p = cloud.positions[i];
    ASSERT_EQ(p.z, 0.0f);
    ASSERT_GE(p.x, 0.0f);
    ASSERT_LE(p.x, 1.0f);
    ASSERT_GE(p.y, 0.0f);
    ASSERT_LE(p.y, 1.0f);
    ASSERT_EQ(cloud.normals[i], (Vec3f{0, 0, 1}));
  }
}

TEST(SampleMesh, TrianglesAreChosenByArea) {
  // Two disjoint triangles of area 1 (x < 5) and 3 (x >= 10): a point is in the big one with
  // probability 3/4; N = 20000 draws stay within 5 binomial standard deviations.
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {10, 0, 0}, {13, 0, 0}, {10, 2, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  SampleSettings settings;
  settings.count = 20000;
  settings.seed = 7;
  const PointCloud cloud = sample_mesh(m, settings);
  std::size_t in_big = 0;
  for (Vec3f p : cloud.positions) in_big += p.x >= 10 ? 1 : 0;
  const double n = static_cast<double>(settings.count);
  const double fraction = static_cast<double>(in_big) / n;
  EXPECT_NEAR(fraction, 0.75, 5 * std::sqrt(0.75 * 0.25 / n));
}

TEST(SampleMesh, PointsAreUniformWithinATriangle) {
  // The triangle (0,0) (1,0) (0,1) split by its midlines into four triangles of equal area:
  // each receives a quarter of the points, within 5 binomial standard deviations.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  SampleSettings settings;
  settings.count = 20000;
  const PointCloud cloud = sample_mesh(m, settings);
  std::size_t counts[4] = {0, 0, 0, 0};
  for (Vec3f p : cloud.positions) {
    if (p.x + p.y < 0.5f)
      ++counts[0];
    else if (p.x > 0.5f)
      ++counts[1];
    else if (p.y > 0.5f)
      ++counts[2];
    else
      ++counts[3];
  }
  const double n = static_cast<double>(settings.count);
  for (std::size_t c : counts) EXPECT_NEAR(static_cast<double>(c) / n, 0.25, 5 * std::sqrt(0.25 * 0.75 / n));
}

TEST(SampleMesh, SameSeedSameOutputDifferentSeedDifferent) {
  const Mesh sphere = icosphere(1);
  SampleSettings settings;
  settings.count = 1000;
  settings.seed = 42;
  const PointCloud first = sample_mesh(sphere, settings);
  const PointCloud again = sample_mesh(sphere, settings);
  ASSERT_EQ(first.size(), again.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    ASSERT_EQ(first.positions[i], again.positions[i]);
    ASSERT_EQ(first.normals[i], again.normals[i]);
  }
  settings.seed = 43;
  const PointCloud other = sample_mesh(sphere, settings);
  std::size_t same = 0;
  for (std::size_t i = 0; i < first.size(); ++i) same += first.positions[i] == other.positions[i] ? 1 : 0;
  EXPECT_EQ(same, 0u);
}

TEST(SampleMesh, FaceNormalsAreTriangleNormals) {
  // Two tilted, disjoint triangles; a point's triangle is known from its x.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 1}, {0, 1, 0.5f}, {10, 0, 0}, {11, 1, 0}, {10, 0, 2}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  SampleSettings settings;
  settings.count = 2000;
  settings.normals = SampleNormals::face;
  const PointCloud cloud = sample_mesh(m, settings);
  auto unit_normal = [&](int t) {
    const auto& tri = m.triangles[static_cast<std::size_t>(t)];
    const Vec3d a = to_double(m.positions[tri[0]]);
    return normalize(cross(to_double(m.positions[tri[1]]) - a, to_double(m.positions[tri[2]]) - a));
  };
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3d expected = unit_normal(cloud.positions[i].x < 5 ? 0 : 1);
    ASSERT_NEAR(cloud.normals[i].x, expected.x, 1e-7);
    ASSERT_NEAR(cloud.normals[i].y, expected.y, 1e-7);
    ASSERT_NEAR(cloud.normals[i].z, expected.z, 1e-7);
  }
}

TEST(SampleMesh, InterpolatedNormalsOnASphereAreNearlyRadial) {
  // With radial vertex normals, the blended normal and the point's own direction both lie in
  // the cone spanned by the triangle's corner directions, so they differ by at most the widest
  // corner-to-corner angle of any triangle. Face normals are worse by construction near corners.
  Mesh sphere = icosphere(3);
  sphere.normals = sphere.positions;
  double widest = 0;
  for (const auto& tri : sphere.triangles)
    for (int k = 0; k < 3; ++k)
      widest = std::max(widest, angle_between(to_double(sphere.positions[tri[static_cast<std::size_t>(k)]]),
                                              to_double(sphere.positions[tri[static_cast<std::size_t>((k + 1) % 3)]])));
  SampleSettings settings;
  settings.count = 5000;
  settings.normals = SampleNormals::interpolated;
  const PointCloud interpolated = sample_mesh(sphere, settings);
  settings.normals = SampleNormals::face;
  const PointCloud face = sample_mesh(sphere, settings);
  double sum_interpolated = 0, sum_face = 0;
  for (std::size_t i = 0; i < interpolated.size(); ++i) {
    const Vec3d radial = to_double(interpolated.positions[i]);
    const double error = angle_between(to_double(interpolated.normals[i]), radial);
    ASSERT_LE(error, widest + 1e-5);
    ASSERT_NEAR(length(interpolated.normals[i]), 1.0f, 1e-6f);
    sum_interpolated += error;
    // Same seed: the same points, so the two normal modes are compared point by point.
    ASSERT_EQ(face.positions[i], interpolated.positions[i]);
    sum_face += angle_between(to_double(face.normals[i]), radial);
  }
  EXPECT_LT(sum_interpolated, sum_face);

  // Without the mesh's own normals, the area-weighted ones are used; on this nearly uniform
  // sphere they are close to radial too.
  sphere.normals.clear();
  settings.normals = SampleNormals::interpolated;
  const PointCloud area_weighted = sample_mesh(sphere, settings);
  for (std::size_t i = 0; i < area_weighted.size(); ++i)
    ASSERT_LE(angle_between(to_double(area_weighted.normals[i]), to_double(area_weighted.positions[i])), 2 * widest);
}

TEST(SampleMesh, ColoursAreInterpolatedBetweenCorners) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  m.colors = {{200, 10, 0}, {50, 20, 255}, {100, 30, 128}};
  SampleSettings settings;
  settings.count = 3000;
  const PointCloud cloud = sample_mesh(m, settings);
  ASSERT_EQ(cloud.colors.size(), cloud.size());
  bool any_between = false;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Rgb8 c = cloud.colors[i];
    ASSERT_GE(c.r, 50);
    ASSERT_LE(c.r, 200);
    ASSERT_GE(c.g, 10);
    ASSERT_LE(c.g, 30);
    // Near corner 0 (x, y small) the colour is near corner 0's.
    const Vec3f p = cloud.positions[i];
    if (p.x + p.y < 0.01f) {
      EXPECT_NEAR(c.r, 200, 3);
    }
    any_between = any_between || (c.r != 200 && c.r != 50 && c.r != 100);
  }
  EXPECT_TRUE(any_between);
}

TEST(SampleMesh, CountZeroGivesAnEmptyCloud) {
  SampleSettings settings;
  settings.count = 0;
  EXPECT_TRUE(sample_mesh(unit_square(), settings).empty());
}

TEST(SampleMesh, ZeroAreaIsAnError) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  m.triangles = {{0, 1, 2}, {0, 0, 1}};
  try {
    sample_mesh(m, {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  }
  EXPECT_THROW(sample_mesh(Mesh{}, {}), Error);
}

TEST(SampleMesh, DegenerateTrianglesAreNeverChosen) {
  Mesh m = unit_square();
  m.positions.push_back({5, 5, 5});
  m.triangles.insert(m.triangles.begin(), {4, 4, 4});
  m.triangles.push_back({4, 4, 0});
  SampleSettings settings;
  settings.count = 2000;
  for (Vec3f p : sample_mesh(m, settings).positions) ASSERT_EQ(p.z, 0.0f);
}

TEST(SampleMesh, IndexOutOfRangeNamesTheTriangle) {
  Mesh m = unit_square();
  m.triangles.push_back({0, 1, 9});
  try {
    sample_mesh(m, {});
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(e.where().element, 2);
    EXPECT_EQ(e.where().element_name, "triangle");
  }
}

}  // namespace
}  // namespace pointvis
