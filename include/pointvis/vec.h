// Small value types shared by the whole API: 3-vectors and 8-bit colours.
// Plain aggregates so that arrays of them are contiguous `float[3*N]` / `uint8_t[3*N]`
// and can be handed to numpy, files and GPUs without copying.
#pragma once

#include <cmath>
#include <concepts>
#include <cstdint>

namespace pointvis {

struct Vec3f {
  float x = 0, y = 0, z = 0;
};
static_assert(sizeof(Vec3f) == 3 * sizeof(float));

struct Vec3d {
  double x = 0, y = 0, z = 0;
};

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(Rgb8, Rgb8) = default;
};
static_assert(sizeof(Rgb8) == 3);

/// The vector operators below apply to these two types only.
template <class V>
concept Vec3Type = std::same_as<V, Vec3f> || std::same_as<V, Vec3d>;

template <Vec3Type V> constexpr V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <Vec3Type V> constexpr V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <Vec3Type V> constexpr V operator-(V a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3f operator*(Vec3f a, float s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3f operator*(float s, Vec3f a) { return a * s; }
constexpr Vec3d operator*(Vec3d a, double s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3d operator*(double s, Vec3d a) { return a * s; }
template <Vec3Type V> constexpr auto dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <Vec3Type V> constexpr V cross(V a, V b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <Vec3Type V> auto length(V a) { return std::sqrt(dot(a, a)); }
/// Unit vector along `a`; the zero vector stays zero (callers that need a direction check first).
template <Vec3Type V> V normalize(V a) {
  auto l = length(a);
  return l > 0 ? V{a.x / l, a.y / l, a.z / l} : V{};
}
constexpr bool operator==(Vec3f a, Vec3f b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
constexpr bool operator==(Vec3d a, Vec3d b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

constexpr Vec3d to_double(Vec3f a) { return {a.x, a.y, a.z}; }
constexpr Vec3f to_float(Vec3d a) {
  return {static_cast<float>(a.x), static_cast<float>(a.y), static_cast<float>(a.z)};
}
inline bool is_finite(Vec3f a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }
inline bool is_finite(Vec3d a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

}  // namespace pointvis
