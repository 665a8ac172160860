// Point clouds and triangle meshes as plain attribute arrays (structure of arrays).
// The paper's per-point record {position, normal, color, visibility} (section 2.2) becomes one
// contiguous array per attribute; visibility is a separate per-view result (visibility.h),
// because one cloud is seen from many views.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pointvis/vec.h"

namespace pointvis {

/// Scalar types of PLY (and most other formats); used to carry unknown properties unchanged.
enum class ScalarType : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// A per-point scalar property the library does not interpret (intensity, confidence, ...).
/// Values are stored as double, which holds every value of every ScalarType exactly.
struct ScalarAttribute {
  std::string name;
  ScalarType type = ScalarType::float32;  ///< the type it was read as, used again when writing
  std::vector<double> values;             ///< one per point
};

/// N points. `normals` and `colors` are either empty or hold exactly N entries.
/// Normals need not be unit length; a zero normal is rejected by readers.
struct PointCloud {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<Rgb8> colors;
  std::vector<ScalarAttribute> extra;

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
};

/// A non-owning view of a cloud's attributes, what algorithms take.
/// `normals` / `colors` are empty or `positions.size()` long.
struct PointsView {
  std::span<const Vec3f> positions;
  std::span<const Vec3f> normals;
  std::span<const Rgb8> colors;

  std::size_t size() const { return positions.size(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
};

inline PointsView view(const PointCloud& c) { return {c.positions, c.normals, c.colors}; }

/// A triangle mesh. Per-vertex `normals` / `colors` are empty or one per vertex.
/// Triangles index `positions` counter-clockwise seen from outside (outward normal by right hand).
struct Mesh {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<Rgb8> colors;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

/// Throws Error(bad_input) naming `source` and the first offending point when an attribute array
/// has the wrong length, a coordinate is NaN/Inf, or a normal is zero-length or not finite.
void validate_point_cloud(const PointsView& points, const std::string& source);

/// Axis-aligned bounding box of the positions; {+inf,-inf} boxes for an empty span.
struct Bounds {
  Vec3f min, max;
};
Bounds bounding_box(std::span<const Vec3f> positions);

}  // namespace pointvis
