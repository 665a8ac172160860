// Per-point shading for the rendered figures (paper Figure 8): Lambert + Blinn-Phong, two-sided.
// The paper does not give its shading model; render.h documents the one used here.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "pointvis/render.h"

namespace pointvis {
namespace {

// NaN (from a non-finite input) becomes 0 rather than undefined behaviour in the conversion.
std::uint8_t to_channel(double value) {
  double clamped = value > 0 ? (value < 255 ? value : 255) : 0;
  return static_cast<std::uint8_t>(std::lround(clamped));
}

}  // namespace

Rgb8 shade(Rgb8 base, Vec3d normal, Vec3d to_eye, Vec3d to_light, const Material& material,
           double intensity) {
  const Vec3d e = normalize(to_eye);
  const Vec3d l = normalize(to_light);
  Vec3d n = normalize(normal);
  // Point normals carry no reliable orientation towards the viewer for scanned data, so the
  // surface is lit from whichever side faces the eye.
  if (dot(n, e) < 0) n = -n;
  const double n_dot_l = std::max(0.0, dot(n, l));
  const double n_dot_h = std::max(0.0, dot(n, normalize(l + e)));
  const double base_factor = (material.ambient + material.diffuse * n_dot_l) * intensity;
  const double specular = material.specular * std::pow(n_dot_h, material.shininess) * intensity * 255.0;
  return {to_channel(base.r * base_factor + specular), to_channel(base.g * base_factor + specular),
          to_channel(base.b * base_factor + specular)};
}

}  // namespace pointvis
