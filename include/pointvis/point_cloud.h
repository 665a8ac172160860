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
///
/// Unusable points keep their slot: a position with a NaN or infinite coordinate (organised depth
/// frames mark pixels without a measurement so) is read and kept, so that every per-point output
/// (masks, counts, PLY properties) still lines up with the input; every algorithm treats such a
/// point as unusable (never visible, never a neighbour) and counts it. Normals need not be unit
/// length; a zero or non-finite normal means "no normal for this point" (readers store such normals
/// as (0, 0, 0)), and algorithms that use normals skip their normal test for that point.
///
/// World coordinates: point i is at `origin + positions[i]`, computed in double. Georeferenced
/// scans (UTM eastings of 500000.123) do not fit a float to the millimetre, so readers of such
/// files (LAS) keep the large part in `origin` and floats only for the remainder; writers write
/// world coordinates. Algorithms work in the local frame of `positions`: express cameras in it
/// with camera_relative_to (camera.h).
struct PointCloud {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<Rgb8> colors;
  std::vector<ScalarAttribute> extra;
  Vec3d origin{};

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
};

/// A non-owning view of a cloud's attributes, what algorithms take.
/// `normals` / `colors` are empty or `positions.size()` long. `origin` is PointCloud::origin: point i
/// is at `origin + positions[i]` in world coordinates. Every function that takes a PointsView and a
/// Camera takes the camera in world coordinates (as files and users give it) and meets the two in
/// the local frame (in_local_frame, visibility.h), so a camera at UTM coordinates sees a cloud read
/// from a georeferenced LAS file. Results indexed by point or pixel do not depend on the frame.
struct PointsView {
  std::span<const Vec3f> positions;
  std::span<const Vec3f> normals;
  std::span<const Rgb8> colors;
  Vec3d origin{};

  std::size_t size() const { return positions.size(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
};

inline PointsView view(const PointCloud& c) { return {c.positions, c.normals, c.colors, c.origin}; }

/// A triangle mesh. Per-vertex `normals` / `colors` are empty or one per vertex.
/// Triangles index `positions` counter-clockwise seen from outside (outward normal by right hand).
struct Mesh {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<Rgb8> colors;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

/// Whether a point can be used: every coordinate finite (see PointCloud).
inline bool is_usable_position(Vec3f p) { return is_finite(p); }
/// Whether a normal is a direction: finite and not zero (else "no normal for this point").
inline bool is_usable_normal(Vec3f n) { return is_finite(n) && (n.x != 0 || n.y != 0 || n.z != 0); }

/// Throws Error(bad_input) naming `source` when `normals` or `colors` is neither empty nor one per
/// point. Non-finite positions and zero or non-finite normals are accepted (see PointCloud).
void validate_point_cloud(const PointsView& points, const std::string& source);

/// Throws Error(bad_input) naming `source` and the vertex or triangle at fault unless `normals` and
/// `colors` are empty or one per vertex, every vertex is finite (a triangle cannot be drawn, sampled
/// or given a normal through a vertex at NaN) and every triangle index is below the vertex count.
/// What every mesh consumer (sampling, vertex normals, the ray caster, the readers) checks.
void validate_mesh(const Mesh& mesh, const std::string& source = "<mesh>");
/// validate_mesh's vertex check alone: every position finite.
void validate_mesh_vertices(std::span<const Vec3f> positions, const std::string& source);

/// Which range colour numbers are in. unit: [0, 1] (Open3D's convention for float colours); byte:
/// [0, 255]; automatic: unit when every value is within [0, 1], else byte.
enum class ColorRange { automatic, unit, byte };

/// 8-bit colours from `rgb`, three numbers (r, g, b) per point, in `range`: unit values are scaled
/// by 255, byte values taken as they are, both rounded to the nearest integer. Throws
/// Error(bad_input) naming `source` and the first point with a NaN or a value outside the range
/// (negative, or above 255, or above 1 for unit): such numbers are not colours, and clamping them
/// would give a silently black or white cloud.
std::vector<Rgb8> colors_from_numbers(std::span<const double> rgb, ColorRange range, const std::string& source);

/// Below this magnitude a float keeps about a millimetre (its spacing at 1e4 is 0.001).
inline constexpr double kLocalCoordinateLimit = 1e4;

/// The origin a reader of double-precision coordinates (PLY double properties, PCD F 8, text)
/// keeps in PointCloud::origin: per axis, 0 when every finite coordinate is within
/// +-kLocalCoordinateLimit, or when they spread wider than they are large (an origin would not
/// shorten them); else the floor of the smallest, so that positions run from 0 to the extent.
/// Non-finite coordinates are ignored. Writing a cloud and reading it back gives the same origin.
Vec3d choose_origin(std::span<const Vec3d> world);

/// `world - origin` per point as floats (non-finite coordinates stay non-finite). Throws
/// Error(bad_input) naming `source` and the point when a finite result does not fit a float.
std::vector<Vec3f> positions_relative_to(std::span<const Vec3d> world, Vec3d origin, const std::string& source);

/// Axis-aligned bounding box of the usable positions (non-finite ones are left out); {+inf,-inf}
/// boxes when there is none.
struct Bounds {
  Vec3f min, max;
};
Bounds bounding_box(std::span<const Vec3f> positions);

}  // namespace pointvis
