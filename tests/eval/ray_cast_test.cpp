// Ray-cast ground truth on scenes whose visibility is known by construction: two parallel squares
// (the back one's shadow derived by similar triangles), a convex sphere (a point is visible iff its
// facet faces the eye), a box with a hole (the back wall seen exactly through the hole).
#include "pointvis/eval.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pointvis/error.h"
#include "pointvis/sample.h"
#include "test_support.h"

namespace pointvis {
namespace {

/// Two triangles a b c, a c d.
void add_quad(Mesh& mesh, Vec3f a, Vec3f b, Vec3f c, Vec3f d) {
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  for (Vec3f p : {a, b, c, d}) mesh.positions.push_back(p);
  mesh.triangles.push_back({base, base + 1, base + 2});
  mesh.triangles.push_back({base, base + 2, base + 3});
}

/// The square [lo, hi]^2 in the plane z, facing +z.
void add_square(Mesh& mesh, float x0, float x1, float y0, float y1, float z) {
  add_quad(mesh, {x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z});
}

Camera eye_on_z(double distance, int side = 256, double fov = 60) {
  return test::look_at({0, 0, distance}, {0, 0, 0}, side, side, fov);
}

/// The cube [-1, 1]^3 with a square hole |x|, |y| < 0.5 in its front face (z = 1).
Mesh box_with_hole() {
  Mesh m;
  add_square(m, -1, 1, 0.5f, 1, 1);      // front, above the hole
  add_square(m, -1, 1, -1, -0.5f, 1);    // front, below
  add_square(m, -1, -0.5f, -0.5f, 0.5f, 1);  // front, left
  add_square(m, 0.5f, 1, -0.5f, 0.5f, 1);    // front, right
  add_square(m, -1, 1, -1, 1, -1);       // back
  add_quad(m, {1, -1, -1}, {1, 1, -1}, {1, 1, 1}, {1, -1, 1});      // x = +1
  add_quad(m, {-1, -1, -1}, {-1, -1, 1}, {-1, 1, 1}, {-1, 1, -1});  // x = -1
  add_quad(m, {-1, 1, -1}, {-1, 1, 1}, {1, 1, 1}, {1, 1, -1});      // y = +1
  add_quad(m, {-1, -1, -1}, {1, -1, -1}, {1, -1, 1}, {-1, -1, 1});  // y = -1
  return m;
}

/// A UV sphere of radius 1 around the origin.
Mesh uv_sphere(int slices, int stacks) {
  Mesh m;
  for (int j = 0; j <= stacks; ++j)
    for (int i = 0; i < slices; ++i) {
      const double theta = std::numbers::pi * j / stacks, phi = 2 * std::numbers::pi * i / slices;
      m.positions.push_back(to_float(Vec3d{std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)}));
    }
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>(j * slices + (i % slices)); };
  for (int j = 0; j < stacks; ++j)
    for (int i = 0; i < slices; ++i) {
      if (j > 0) m.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      if (j < stacks - 1) m.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

float chebyshev(Vec3f p) { return std::max(std::abs(p.x), std::abs(p.y)); }

TEST(RayCast, FrontSquareVisibleBackSquareShadowedByIt) {
  Mesh mesh;
  add_square(mesh, -1, 1, -1, 1, 0);
  add_square(mesh, -2, 2, -2, 2, -2);
  PointCloud front = test::grid_plane(-1, 1, -1, 1, 0, 41, 41);
  PointCloud back = test::grid_plane(-2, 2, -2, 2, -2, 81, 81);
  PointCloud all = test::concat(front, back);
  // Eye at (0, 0, 5): the ray to (x, y, -2) crosses z = 0 at 5/7 of the way, at (5x/7, 5y/7), so
  // it is blocked exactly where max(|x|, |y|) < 7/5. (A ray left with mask 0 would hit nothing and
  // call the whole back square visible.)
  const auto visible = RayCaster(mesh).visible(eye_on_z(5), all.positions);
  std::size_t checked_hidden = 0, checked_visible = 0;
  for (std::size_t i = 0; i < front.size(); ++i) EXPECT_EQ(visible[i], 1) << "front point " << i;
  for (std::size_t i = front.size(); i < all.size(); ++i) {
    const float r = chebyshev(all.positions[i]);
    if (std::abs(r - 1.4f) < 0.01f) continue;  // on the shadow's edge
    const bool expected = r > 1.4f;
    EXPECT_EQ(visible[i], expected ? 1 : 0) << "back point (" << all.positions[i].x << ", " << all.positions[i].y << ")";
    (expected ? checked_visible : checked_hidden) += 1;
  }
  EXPECT_GT(checked_hidden, 1000u);
  EXPECT_GT(checked_visible, 1000u);
}

TEST(RayCast, OrthographicShadowIsTheSquareItself) {
  Mesh mesh;
  add_square(mesh, -1, 1, -1, 1, 0);
  add_square(mesh, -2, 2, -2, 2, -2);
  PointCloud back = test::grid_plane(-2, 2, -2, 2, -2, 81, 81);
  LookAt la;
  la.eye = {0, 0, 5};
  la.target = {0, 0, 0};
  la.width = la.height = 128;
  la.ortho_height = 6;
  // Rays parallel to -z: the front square hides exactly the points below it.
  const auto visible = RayCaster(mesh).visible(make_look_at_camera(la), back.positions);
  for (std::size_t i = 0; i < back.size(); ++i) {
    const float r = chebyshev(back.positions[i]);
    if (std::abs(r - 1.0f) < 0.01f) continue;
    EXPECT_EQ(visible[i], r > 1.0f ? 1 : 0) << i;
  }
}

TEST(RayCast, ConvexSphereShowsExactlyItsFacetsThatFaceTheEye) {
  const Mesh mesh = uv_sphere(128, 64);
  SampleSettings sample;
  sample.count = 20000;
  sample.seed = 7;
  PointCloud cloud = sample_mesh(mesh, sample);
  const double d = 3;
  const Vec3d eye{0, 0, d};
  const auto visible = RayCaster(mesh).visible(eye_on_z(d), cloud.positions);
  std::size_t front = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3d p = to_double(cloud.positions[i]);
    Vec3d n = normalize(to_double(cloud.normals[i]));
    if (dot(n, p) < 0) n = -n;  // outward, whatever the winding
    const Vec3d to_eye = normalize(eye - p);
    // On a convex surface nothing occludes a facet that faces the eye, and a facet that faces away
    // is behind the surface. Facets next to the silhouette are left out: neighbouring facets differ
    // by about 0.05 rad, so |cos| > 0.1 keeps those at least one facet away from it, where the
    // surface in front of a back-facing point is much farther from it than the tolerance.
    const double facing = dot(n, to_eye);
    if (std::abs(facing) > 0.1) {
      EXPECT_EQ(visible[i], facing > 0 ? 1 : 0) << i;
    }
    // The smooth sphere's rule, z > 1/d, holds away from the silhouette (the facets span about
    // 0.05 rad, which moves the polyhedron's silhouette by less than 0.05 in z).
    if (p.z > 1 / d + 0.08) {
      EXPECT_EQ(visible[i], 1) << i;
    }
    if (p.z < 1 / d - 0.08) {
      EXPECT_EQ(visible[i], 0) << i;
    }
    front += visible[i];
  }
  // The cap z > 1/3 holds (1 - 1/3) / 2 = 1/3 of a sphere's area.
  EXPECT_NEAR(static_cast<double>(front) / static_cast<double>(cloud.size()), 1.0 / 3.0, 0.02);
}

TEST(RayCast, BoxWithHoleShowsTheBackWallThroughTheHoleOnly) {
  const Mesh mesh = box_with_hole();
  SampleSettings sample;
  sample.count = 30000;
  sample.seed = 3;
  PointCloud cloud = sample_mesh(mesh, sample);
  const auto visible = RayCaster(mesh).visible(eye_on_z(5), cloud.positions);
  std::size_t back_visible = 0, back_hidden = 0, sides = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f p = cloud.positions[i];
    if (std::abs(p.z - 1) < 1e-5f) {
      EXPECT_EQ(visible[i], 1) << "front face point " << i;
    } else if (std::abs(p.z + 1) < 1e-5f) {
      // The ray from (0, 0, 5) to (x, y, -1) crosses z = 1 at 4/6 of the way: through the hole
      // iff max(|x|, |y|) * 2/3 < 0.5, i.e. below 0.75; it cannot reach a side wall on the way.
      const float r = chebyshev(p);
      if (std::abs(r - 0.75f) < 0.01f) continue;
      EXPECT_EQ(visible[i], r < 0.75f ? 1 : 0) << "back wall point (" << p.x << ", " << p.y << ")";
      (r < 0.75f ? back_visible : back_hidden) += 1;
    } else {
      // A side wall at x = 1 is reached by crossing z = 1 at x = 4 / (5 - z) >= 2/3, outside the
      // hole: hidden. Points within 0.01 of the front rim are left out (the front face is then
      // within the tolerance of them).
      if (p.z > 0.99f) continue;
      EXPECT_EQ(visible[i], 0) << "side wall point " << i;
      ++sides;
    }
  }
  EXPECT_GT(back_visible, 500u);
  EXPECT_GT(back_hidden, 500u);
  EXPECT_GT(sides, 5000u);
}

TEST(RayCast, PointsOffTheImageOrBehindTheEyeAreNotVisible) {
  const Mesh empty;  // occludes nothing
  const std::vector<Vec3f> points{{0, 0, 0}, {0, 0, 6}, {50, 0, 0}, {0.2f, -0.3f, 1}};
  EXPECT_EQ(RayCaster(empty).visible(eye_on_z(5), points), (std::vector<std::uint8_t>{1, 0, 0, 1}));
  EXPECT_TRUE(RayCaster(empty).visible(eye_on_z(5), {}).empty());
}

TEST(RayCast, ToleranceIsRelativeToTheMeshDiagonal) {
  Mesh mesh;
  add_square(mesh, -1, 1, -1, 1, 0);  // diagonal 2 sqrt 2
  GroundTruthSettings settings;
  settings.relative_tolerance = 1e-3;  // 2.83e-3 world units
  // Just behind the square: the square is hit 0.001 * |ray| / |ray_z| (< 1.01e-3) before the point,
  // inside the tolerance; 0.01 behind it is outside.
  const std::vector<Vec3f> points{{0.1f, 0.1f, -0.001f}, {0.1f, 0.1f, -0.01f}};
  const RayCaster caster(mesh);
  EXPECT_NEAR(caster.diagonal(), 2 * std::sqrt(2.0), 1e-6);
  EXPECT_EQ(caster.visible(eye_on_z(5), points, settings), (std::vector<std::uint8_t>{1, 0}));
  settings.relative_tolerance = 0;
  EXPECT_EQ(caster.visible(eye_on_z(5), points, settings), (std::vector<std::uint8_t>{0, 0}));
}

TEST(RayCast, ThreadCountDoesNotChangeTheAnswer) {
  const Mesh mesh = box_with_hole();
  SampleSettings sample;
  sample.count = 20000;
  PointCloud cloud = sample_mesh(mesh, sample);
  const RayCaster caster(mesh);
  GroundTruthSettings one, three;
  one.threads = 1;
  three.threads = 3;
  const Camera camera = eye_on_z(4.5);
  EXPECT_EQ(caster.visible(camera, cloud.positions, one), caster.visible(camera, cloud.positions, three));
  EXPECT_EQ(ray_cast_visibility(mesh, camera, cloud.positions, one), caster.visible(camera, cloud.positions, one));
}

TEST(RayCast, BadMeshesAndSettingsThrow) {
  Mesh bad_index;
  add_square(bad_index, -1, 1, -1, 1, 0);
  bad_index.triangles[1][2] = 9;
  try {
    RayCaster caster(bad_index);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_EQ(e.where().element, 1);
    EXPECT_EQ(e.where().element_name, "triangle");
  }
  Mesh nan_vertex;
  add_square(nan_vertex, -1, 1, -1, 1, 0);
  nan_vertex.positions[2].y = std::nanf("");
  EXPECT_THROW(RayCaster{nan_vertex}, Error);
  GroundTruthSettings negative;
  negative.relative_tolerance = -1;
  const std::vector<Vec3f> points{{0, 0, 0}};
  EXPECT_THROW(RayCaster(Mesh{}).visible(eye_on_z(5), points, negative), Error);
}

}  // namespace
}  // namespace pointvis
