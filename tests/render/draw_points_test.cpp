// draw_points / render_points against answers known by construction: pixel_of() as the oracle
// for 1-pixel points, the footprint rule (nearest pixel centres) evaluated by brute force for
// splats, and the Lambert falloff of a sphere.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/error.h"
#include "pointvis/render.h"
#include "test_support.h"

namespace pointvis {
namespace {

constexpr std::array<double, 16> kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
constexpr Rgb8 kWhite{255, 255, 255};
constexpr Rgb8 kRed{255, 0, 0};
constexpr Rgb8 kBlue{0, 0, 255};

// Looks along +z from the origin; u = 50 x / z + 32, v = 50 y / z + 24.
Camera small_camera() { return make_pinhole_camera(64, 48, 50, 50, 32, 24, kIdentity); }

// The world point test_camera() sees at image coordinates (u, v), depth z.
Vec3f point_at(const Camera& camera, double u, double v, double z) { return to_float(unproject(camera, u, v, z)); }

RenderSettings flat_settings() {
  RenderSettings s;
  s.background = kWhite;
  s.shading = false;
  s.material.base_color = {10, 20, 30};
  return s;
}

using PixelSet = std::set<std::pair<int, int>>;

PixelSet pixels_differing_from(const Image& image, Rgb8 background) {
  PixelSet drawn;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (!(image.at(x, y) == background)) drawn.insert({x, y});
  return drawn;
}

Image render_one(const Camera& camera, Vec3f p, const RenderSettings& settings) {
  PointCloud cloud;
  cloud.positions = {p};
  return render_points(camera, view(cloud), {}, settings);
}

// Oracle for the square footprint along one axis: pixel i is covered when its centre c = i + 1/2
// satisfies -N/2 < c - u <= N/2 (the N centres nearest to u).
bool in_square(int i, double u, int size) {
  const double d = i + 0.5 - u;
  return d > -0.5 * size && d <= 0.5 * size;
}

PixelSet expected_square(double u, double v, int size, int width, int height) {
  PixelSet s;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (in_square(x, u, size) && in_square(y, v, size)) s.insert({x, y});
  return s;
}

PixelSet expected_disk(double u, double v, int size, int width, int height) {
  PixelSet s;
  const double r = 0.5 * size;
  for (auto [x, y] : expected_square(u, v, size, width, height)) {
    const double dx = x + 0.5 - u, dy = y + 0.5 - v;
    if (dx * dx + dy * dy <= r * r) s.insert({x, y});
  }
  return s;
}

TEST(RenderFramebuffer, StartsAsBackgroundWithInfiniteDepth) {
  const Camera camera = small_camera();
  const Framebuffer fb = make_framebuffer(camera, {1, 2, 3});
  ASSERT_EQ(fb.color.width, 64);
  ASSERT_EQ(fb.color.height, 48);
  ASSERT_EQ(fb.color.rgb.size(), 64u * 48u * 3u);
  ASSERT_EQ(fb.depth.size(), 64u * 48u);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(fb.color.at(x, y), (Rgb8{1, 2, 3}));
  for (float d : fb.depth) ASSERT_TRUE(std::isinf(d) && d > 0);
  Camera bad = camera;
  bad.fx = 0;
  test::expect_error(ErrorKind::bad_argument, [&] { make_framebuffer(bad, kWhite); });
}

TEST(RenderPoint, SinglePointLandsAtPixelOf) {
  const Camera camera = small_camera();
  const RenderSettings settings = flat_settings();
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> lateral(-0.9f, 0.9f);
  std::uniform_real_distribution<float> depth(-0.5f, 3.0f);
  std::vector<Vec3f> points;
  for (int i = 0; i < 1500; ++i) {
    const float z = depth(rng);
    points.push_back({lateral(rng) * z, lateral(rng) * z, z});
  }
  // Points exactly on pixel edges and on the image border, where rounding decides.
  for (int k = 0; k <= 64; k += 8)
    for (int j = 0; j <= 48; j += 6) points.push_back(point_at(camera, k, j, 1.0 + 0.01 * k));
  int inside = 0;
  for (const Vec3f& p : points) {
    const long long expected = pixel_of(camera, to_double(p));
    const PixelSet drawn = pixels_differing_from(render_one(camera, p, settings), kWhite);
    if (expected < 0) {
      EXPECT_TRUE(drawn.empty()) << p.x << " " << p.y << " " << p.z;
      continue;
    }
    ++inside;
    const PixelSet want{{static_cast<int>(expected % 64), static_cast<int>(expected / 64)}};
    EXPECT_EQ(drawn, want) << p.x << " " << p.y << " " << p.z;
  }
  EXPECT_GT(inside, 300);  // the test exercises both branches
  EXPECT_LT(inside, static_cast<int>(points.size()));
}

TEST(RenderPoint, DepthBufferHoldsCameraZ) {
  const Camera camera = small_camera();
  Framebuffer fb = make_framebuffer(camera, kWhite);
  PointCloud cloud;
  cloud.positions = {point_at(camera, 10.5, 20.5, 2.5)};
  draw_points(fb, camera, view(cloud), {}, flat_settings());
  EXPECT_FLOAT_EQ(fb.depth[20 * 64 + 10], 2.5f);
  EXPECT_EQ(fb.color.at(10, 20), (Rgb8{10, 20, 30}));
}

TEST(RenderSplat, Square3CoversNineCentredPixels) {
  const Camera camera = small_camera();
  RenderSettings settings = flat_settings();
  settings.splat_size = 3;
  PixelSet nine;
  for (int y = 19; y <= 21; ++y)
    for (int x = 9; x <= 11; ++x) nine.insert({x, y});
  // Anywhere inside pixel (10, 20), the nine nearest centres are those around it.
  for (auto [u, v] : {std::pair{10.5, 20.5}, {10.9, 20.1}, {10.05, 20.95}}) {
    EXPECT_EQ(pixels_differing_from(render_one(camera, point_at(camera, u, v, 2), settings), kWhite), nine)
        << u << " " << v;
  }
}

TEST(RenderSplat, SquareCoversTheNearestPixelCentres) {
  const Camera camera = small_camera();
  RenderSettings settings = flat_settings();
  // Fractions away from 0 and 1/2, where float and double could round a tie differently.
  const std::vector<std::pair<double, double>> centres{{20.1, 17.3}, {20.45, 17.55}, {20.7, 17.9}, {31.95, 23.05}};
  for (int size = 1; size <= 8; ++size) {
    settings.splat_size = size;
    for (auto [u, v] : centres) {
      const PixelSet drawn = pixels_differing_from(render_one(camera, point_at(camera, u, v, 2), settings), kWhite);
      EXPECT_EQ(drawn.size(), static_cast<std::size_t>(size * size)) << size;
      EXPECT_EQ(drawn, expected_square(u, v, size, 64, 48)) << "size " << size << " at " << u << " " << v;
    }
  }
}

TEST(RenderSplat, DiskCoversCentresWithinHalfItsSize) {
  const Camera camera = small_camera();
  RenderSettings settings = flat_settings();
  settings.splat_shape = SplatShape::disk;
  settings.splat_size = 5;
  // At a pixel centre the offsets are (i, j) in {-2..2}^2 and i^2 + j^2 <= 6.25 drops only the
  // four corners (8 > 6.25): 21 pixels.
  EXPECT_EQ(pixels_differing_from(render_one(camera, point_at(camera, 20.5, 17.5, 2), settings), kWhite).size(),
            21u);
  for (auto [u, v] : {std::pair{20.5, 17.5}, {20.1, 17.3}, {20.8, 17.6}, {20.3, 17.95}}) {
    const PixelSet drawn = pixels_differing_from(render_one(camera, point_at(camera, u, v, 2), settings), kWhite);
    const PixelSet want = expected_disk(u, v, 5, 64, 48);
    EXPECT_EQ(drawn.size(), want.size()) << u << " " << v;
    EXPECT_EQ(drawn, want) << u << " " << v;
  }
  for (int size : {2, 3, 4, 6, 9}) {
    settings.splat_size = size;
    const PixelSet drawn = pixels_differing_from(render_one(camera, point_at(camera, 30.2, 20.7, 2), settings), kWhite);
    EXPECT_EQ(drawn, expected_disk(30.2, 20.7, size, 64, 48)) << size;
  }
  // Size 1: the point's own pixel, as for the square (a radius of 1/2 reaches no centre here).
  settings.splat_size = 1;
  EXPECT_EQ(pixels_differing_from(render_one(camera, point_at(camera, 20.05, 17.05, 2), settings), kWhite),
            (PixelSet{{20, 17}}));
}

TEST(RenderSplat, ClippedAtTheImageEdge) {
  const Camera camera = small_camera();
  RenderSettings settings = flat_settings();
  // u = -0.5 lies in pixel column -1, outside the image: no 1-pixel point ...
  const Vec3f p = point_at(camera, -0.5, 10.5, 2);
  EXPECT_TRUE(pixels_differing_from(render_one(camera, p, settings), kWhite).empty());
  // ... but its 3 x 3 splat covers columns -2..0, of which column 0 is in the image.
  settings.splat_size = 3;
  EXPECT_EQ(pixels_differing_from(render_one(camera, p, settings), kWhite), (PixelSet{{0, 9}, {0, 10}, {0, 11}}));
  // A 5 x 5 splat centred on pixel (64, 48), just past the bottom-right corner, covers columns
  // 62..66 and rows 46..50: its top-left 2 x 2 is in the image.
  settings.splat_size = 5;
  EXPECT_EQ(pixels_differing_from(render_one(camera, point_at(camera, 64.5, 48.5, 2), settings), kWhite),
            (PixelSet{{62, 46}, {63, 46}, {62, 47}, {63, 47}}));
}

PointCloud two_points_on_one_ray(const Camera& camera, double z_first, Rgb8 first, double z_second, Rgb8 second) {
  PointCloud cloud;
  cloud.positions = {point_at(camera, 10.5, 20.5, z_first), point_at(camera, 10.5, 20.5, z_second)};
  cloud.colors = {first, second};
  return cloud;
}

TEST(RenderDepth, NearerPointWinsInEitherOrder) {
  const Camera camera = small_camera();
  const RenderSettings settings = flat_settings();
  const Image near_first = render_points(camera, view(two_points_on_one_ray(camera, 2, kRed, 4, kBlue)), {}, settings);
  const Image far_first = render_points(camera, view(two_points_on_one_ray(camera, 4, kBlue, 2, kRed)), {}, settings);
  EXPECT_EQ(near_first.at(10, 20), kRed);
  EXPECT_EQ(far_first.at(10, 20), kRed);
}

TEST(RenderDepth, TieKeepsTheEarlierPoint) {
  const Camera camera = small_camera();
  const Image image = render_points(camera, view(two_points_on_one_ray(camera, 3, kBlue, 3, kRed)), {}, flat_settings());
  EXPECT_EQ(image.at(10, 20), kBlue);
}

TEST(RenderDepth, PainterModeLaterPointWins) {
  const Camera camera = small_camera();
  RenderSettings settings = flat_settings();
  settings.depth_test = false;
  const Image near_first = render_points(camera, view(two_points_on_one_ray(camera, 2, kRed, 4, kBlue)), {}, settings);
  const Image far_first = render_points(camera, view(two_points_on_one_ray(camera, 4, kBlue, 2, kRed)), {}, settings);
  EXPECT_EQ(near_first.at(10, 20), kBlue);
  EXPECT_EQ(far_first.at(10, 20), kRed);
}

TEST(RenderDepth, DepthCarriesOverBetweenDrawCalls) {
  const Camera camera = small_camera();
  const RenderSettings settings = flat_settings();
  Framebuffer fb = make_framebuffer(camera, kWhite);
  PointCloud near_red, far_blue;
  near_red.positions = {point_at(camera, 10.5, 20.5, 2)};
  near_red.colors = {kRed};
  far_blue.positions = {point_at(camera, 10.5, 20.5, 4)};
  far_blue.colors = {kBlue};
  draw_points(fb, camera, view(near_red), {}, settings);
  draw_points(fb, camera, view(far_blue), {}, settings);
  EXPECT_EQ(fb.color.at(10, 20), kRed);
}

TEST(RenderMask, OnlyMaskedPointsAreDrawn) {
  const Camera camera = small_camera();
  PointCloud cloud;
  cloud.positions = {point_at(camera, 5.5, 5.5, 2), point_at(camera, 6.5, 5.5, 2), point_at(camera, 7.5, 5.5, 2)};
  const std::vector<std::uint8_t> mask{1, 0, 1};
  EXPECT_EQ(pixels_differing_from(render_points(camera, view(cloud), mask, flat_settings()), kWhite),
            (PixelSet{{5, 5}, {7, 5}}));
}

TEST(RenderColour, ShadedPixelIsShadeOfThePoint) {
  const Camera camera = small_camera();
  PointCloud cloud;
  cloud.positions = {point_at(camera, 10.5, 20.5, 2), point_at(camera, 40.5, 30.5, 3)};
  cloud.normals = {{0.3f, -0.2f, -1.0f}, {0.0f, 0.5f, 1.0f}};  // the second faces away: lit two-sided
  cloud.colors = {{200, 100, 50}, {20, 140, 90}};
  RenderSettings settings;
  settings.background = kWhite;
  const std::array<std::pair<int, int>, 2> pixel{{{10, 20}, {40, 30}}};
  for (bool headlight : {true, false}) {
    settings.light.headlight = headlight;
    settings.light.direction = {0.2, -1.0, -0.5};
    settings.light.intensity = 0.9;
    const Image image = render_points(camera, view(cloud), {}, settings);
    for (std::size_t i = 0; i < 2; ++i) {
      const Vec3d to_eye = direction_to_camera(camera, to_double(cloud.positions[i]));
      const Rgb8 want = shade(cloud.colors[i], to_double(cloud.normals[i]), to_eye,
                              headlight ? to_eye : settings.light.direction, settings.material, 0.9);
      EXPECT_EQ(image.at(pixel[i].first, pixel[i].second), want) << i << " headlight " << headlight;
    }
  }
}

TEST(RenderColour, OrthographicHeadlightShinesAlongTheView) {
  Camera camera = small_camera();
  camera.projection = Projection::orthographic;  // u = 50 x + 32, v = 50 y + 24
  PointCloud cloud;
  cloud.positions = {{-0.375f, 0.125f, 2}, {0.5f, -0.25f, 7}};  // exact in float
  cloud.normals = {{0, 0, -1}, {0, 0, -1}};
  const RenderSettings settings;
  const Image image = render_points(camera, view(cloud), {}, settings);
  // Every viewing ray is +z, so both points face the light and the eye head-on.
  const Rgb8 facing = shade(settings.material.base_color, {0, 0, -1}, {0, 0, -1}, {0, 0, -1}, settings.material,
                            settings.light.intensity);
  EXPECT_EQ(image.at(13, 30), facing);  // u = -18.75 + 32, v = 6.25 + 24
  EXPECT_EQ(image.at(57, 11), facing);  // u = 25 + 32, v = -12.5 + 24
}

TEST(RenderColour, FlatColoursWithoutNormalsOrShading) {
  const Camera camera = small_camera();
  PointCloud cloud;
  cloud.positions = {point_at(camera, 10.5, 20.5, 2)};
  RenderSettings settings;  // shading on, but the cloud has no normals
  settings.material.base_color = {1, 2, 3};
  EXPECT_EQ(render_points(camera, view(cloud), {}, settings).at(10, 20), (Rgb8{1, 2, 3}));
  cloud.colors = {{7, 8, 9}};
  EXPECT_EQ(render_points(camera, view(cloud), {}, settings).at(10, 20), (Rgb8{7, 8, 9}));
  cloud.normals = {{0, 0, -1}};
  settings.shading = false;
  EXPECT_EQ(render_points(camera, view(cloud), {}, settings).at(10, 20), (Rgb8{7, 8, 9}));
}

TEST(RenderColour, MarkedPointsGetTheMarkColourUnshaded) {
  const Camera camera = small_camera();
  PointCloud cloud;
  cloud.positions = {point_at(camera, 10.5, 20.5, 2), point_at(camera, 11.5, 20.5, 2)};
  cloud.normals = {{0, 0, -1}, {0, 0, -1}};
  RenderSettings settings;
  settings.mark_color = {1, 254, 3};
  settings.splat_size = 1;
  const std::vector<std::uint8_t> marked{0, 1};
  const Image image = render_points(camera, view(cloud), {}, settings, marked);
  EXPECT_EQ(image.at(11, 20), settings.mark_color);
  EXPECT_NE(image.at(10, 20), settings.mark_color);
  EXPECT_NE(image.at(10, 20), settings.background);
}

TEST(RenderArguments, BadSettingsAndSizesThrowBadArgument) {
  const Camera camera = small_camera();
  PointCloud cloud;
  cloud.positions = {point_at(camera, 10.5, 20.5, 2), point_at(camera, 11.5, 20.5, 2)};
  RenderSettings settings;
  for (int size : {0, -1, 65}) {
    settings.splat_size = size;
    test::expect_error(ErrorKind::bad_argument, [&] { render_points(camera, view(cloud), {}, settings); });
  }
  settings.splat_size = 64;
  EXPECT_NO_THROW(render_points(camera, view(cloud), {}, settings));
  settings.splat_size = 1;
  const std::vector<std::uint8_t> three{1, 1, 1};
  test::expect_error(ErrorKind::bad_argument, [&] { render_points(camera, view(cloud), three, settings); });
  test::expect_error(ErrorKind::bad_argument, [&] { render_points(camera, view(cloud), {}, settings, three); });
  Framebuffer other = make_framebuffer(make_pinhole_camera(48, 64, 50, 50, 24, 32, kIdentity), kWhite);
  test::expect_error(ErrorKind::bad_argument, [&] { draw_points(other, camera, view(cloud), {}, settings); });
  Framebuffer truncated = make_framebuffer(camera, kWhite);
  truncated.depth.pop_back();
  test::expect_error(ErrorKind::bad_argument, [&] { draw_points(truncated, camera, view(cloud), {}, settings); });
}

// `n` points spread evenly over a sphere (golden-angle spiral), outward normals.
PointCloud fibonacci_sphere(Vec3d centre, double radius, int n) {
  PointCloud cloud;
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double y = 1.0 - 2.0 * (i + 0.5) / n;
    const double ring = std::sqrt(1.0 - y * y);
    const Vec3d normal{ring * std::cos(golden_angle * i), y, ring * std::sin(golden_angle * i)};
    cloud.positions.push_back(to_float(centre + normal * radius));
    cloud.normals.push_back(to_float(normal));
  }
  return cloud;
}

TEST(RenderSphere, LambertFalloffFromCentreToLimb) {
  // Unit sphere 5 in front of the eye, headlight, no specular: a pixel seeing the sphere where
  // the ray meets it at incidence angle i has value base * (ambient + diffuse * cos i).
  constexpr double kFocal = 200, kDistance = 5, kBase = 120;
  const Camera camera = make_pinhole_camera(128, 128, kFocal, kFocal, 64, 64, kIdentity);
  const PointCloud sphere = fibonacci_sphere({0, 0, kDistance}, 1, 40000);
  RenderSettings settings;
  settings.splat_size = 3;
  settings.material.base_color = {120, 120, 120};
  settings.material.specular = 0;
  const Image image = render_points(camera, view(sphere), {}, settings);
  // A ray at image radius r (pixels) passes the centre at distance 5 sin(atan(r / f)), which is
  // sin i for a unit sphere.
  auto lambert_at_radius = [&](double r) {
    const double sin_i = kDistance * std::sin(std::atan(r / kFocal));
    return kBase * (0.25 + 0.75 * std::sqrt(1 - sin_i * sin_i));
  };
  const double centre = image.at(64, 64).r;
  EXPECT_NEAR(centre, kBase, 1.0);
  // Pixel (99, 64) is at radius ~35.5 of the ~40.8-pixel silhouette; the point that painted it
  // lies within 1.5 * sqrt(2) < 2.2 pixels of its centre.
  const double r = std::hypot(99.5 - 64, 64.5 - 64);
  const double limb = image.at(99, 64).r;
  EXPECT_GE(limb, lambert_at_radius(r + 2.2) - 1);
  EXPECT_LE(limb, lambert_at_radius(r - 2.2) + 1);
  EXPECT_LT(limb, centre - 30);
  // Grey stays grey.
  EXPECT_EQ(image.at(99, 64).g, image.at(99, 64).r);
}

}  // namespace
}  // namespace pointvis
