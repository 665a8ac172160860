// shade() against the formula in render.h evaluated by hand for angles whose cosines are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "pointvis/render.h"

namespace pointvis {
namespace {

constexpr Rgb8 kBase{100, 50, 20};

// The rounding and clamping of render.h, applied to a value computed here analytically.
std::uint8_t channel(double value) { return static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 255.0))); }

Rgb8 expected(Rgb8 base, double n_dot_l, double n_dot_h, const Material& m, double intensity) {
  const double k = (m.ambient + m.diffuse * n_dot_l) * intensity;
  const double s = m.specular * std::pow(n_dot_h, m.shininess) * intensity * 255;
  return {channel(base.r * k + s), channel(base.g * k + s), channel(base.b * k + s)};
}

// Unit vector at `degrees` from +z, turning towards +x.
Vec3d tilted(double degrees) {
  const double a = degrees * std::numbers::pi / 180;
  return {std::sin(a), 0, std::cos(a)};
}

TEST(Shade, HeadlightFacingSurfaceIsAmbientPlusDiffusePlusSpecular) {
  const Material m;  // ambient 0.25, diffuse 0.75, specular 0.25
  // N = L = E: N.L = 1 and H = E, N.H = 1. Red: 100 * 1 + 0.25 * 255 = 163.75 -> 164.
  const Rgb8 got = shade(kBase, {0, 0, 1}, {0, 0, 3}, {0, 0, 3}, m, 1.0);
  EXPECT_EQ(got, expected(kBase, 1, 1, m, 1.0));
  EXPECT_EQ(got, (Rgb8{164, 114, 84}));  // 163.75, 113.75, 83.75 rounded
}

TEST(Shade, HeadlightAtSixtyDegreesGivesHalfTheDiffuse) {
  const Material m;
  // L = E at 60 degrees from N: N.L = cos 60 = 1/2, and H = E so N.H = 1/2 as well.
  const Vec3d to_eye = tilted(60) * 2.0;
  EXPECT_EQ(shade(kBase, {0, 0, 1}, to_eye, to_eye, m, 1.0), expected(kBase, 0.5, 0.5, m, 1.0));
  Material diffuse_only = m;
  diffuse_only.ambient = 0;
  diffuse_only.diffuse = 1;
  diffuse_only.specular = 0;
  const Rgb8 base{200, 100, 60};
  EXPECT_EQ(shade(base, {0, 0, 1}, to_eye, to_eye, diffuse_only, 1.0), (Rgb8{100, 50, 30}));
}

TEST(Shade, SeparateLightUsesTheHalfVector) {
  const Material m;
  // E along N, L at 60 degrees: N.L = 1/2 and H halfway, at 30 degrees: N.H = cos 30.
  const Rgb8 got = shade(kBase, {0, 0, 1}, {0, 0, 5}, tilted(60), m, 1.0);
  EXPECT_EQ(got, expected(kBase, 0.5, std::cos(std::numbers::pi / 6), m, 1.0));
  // Light behind the surface (120 degrees): no diffuse; H at 60 degrees still gives N.H = 1/2.
  EXPECT_EQ(shade(kBase, {0, 0, 1}, {0, 0, 5}, tilted(120), m, 1.0), expected(kBase, 0, 0.5, m, 1.0));
}

TEST(Shade, BackFacingNormalIsFlippedTowardsTheEye) {
  const Material m;
  const Vec3d to_eye = tilted(20);
  const Vec3d to_light = tilted(-35);
  const Rgb8 front = shade(kBase, {0, 0, 1}, to_eye, to_light, m, 1.0);
  EXPECT_EQ(shade(kBase, {0, 0, -1}, to_eye, to_light, m, 1.0), front);
  EXPECT_EQ(front, expected(kBase, std::cos(35 * std::numbers::pi / 180), std::cos(7.5 * std::numbers::pi / 180), m,
                            1.0));
}

TEST(Shade, InputsNeedNotBeUnitLength) {
  const Material m;
  const Rgb8 unit = shade(kBase, tilted(10), tilted(40), tilted(-20), m, 1.0);
  EXPECT_EQ(shade(kBase, tilted(10) * 0.01, tilted(40) * 7.0, tilted(-20) * 123.0, m, 1.0), unit);
}

TEST(Shade, IntensityScalesEveryTermAndResultsClampAt255) {
  const Material m;
  EXPECT_EQ(shade(kBase, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, m, 0.5), expected(kBase, 1, 1, m, 0.5));
  // 255 * (0.25 + 0.75) + 0.25 * 255 = 318.75 -> 255.
  EXPECT_EQ(shade({255, 255, 255}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, m, 1.0), (Rgb8{255, 255, 255}));
  EXPECT_EQ(shade(kBase, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, m, 0.0), (Rgb8{0, 0, 0}));
}

}  // namespace
}  // namespace pointvis
