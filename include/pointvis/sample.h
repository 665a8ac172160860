// Mesh -> points, as the paper obtained its data (section 2.2: "the point data are all obtained
// from polygon meshes").
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "pointvis/point_cloud.h"

namespace pointvis {

/// Area-weighted vertex normals: each triangle adds its unnormalised face normal (whose length is
/// twice its area) to its three corners; the sums are normalised (in double). A vertex whose sum
/// has no direction gets the zero vector and is counted in `isolated_vertices`: one on no
/// triangle, one touched only by degenerate triangles, one whose faces' normals cancel (the
/// length of the sum at most 1e-9 of the sum of the lengths added, as at a vertex only on a
/// double-sided patch, a triangle listed in both windings), and one whose triangles have a NaN
/// or infinite corner. Throws Error(bad_input) at "<mesh>" for normals or colours not one per
/// vertex, and for a triangle index out of range (naming the triangle).
std::vector<Vec3f> area_weighted_vertex_normals(const Mesh& mesh, std::size_t* isolated_vertices = nullptr);

/// The mesh's vertices as points, every one in order: positions, the mesh's own vertex normals
/// when it has them (used as they are), else area-weighted normals; colours carried. In the
/// area-weighted case a vertex left with the zero vector (every case counted as isolated above:
/// on no triangle, only on degenerate ones, or only on triangles whose normals cancel, such as
/// double-sided patches) takes the normal of the nearest vertex that has one (brute force; the
/// lowest index on a tie). The paper's 100,250-point dragon is this of dragon_vrip_res2. Throws
/// Error(bad_input) when no vertex gets a normal, and as area_weighted_vertex_normals.
PointCloud mesh_vertices_to_points(const Mesh& mesh);

enum class SampleNormals {
  face,         ///< the triangle's normal
  interpolated  ///< barycentric blend of the vertex normals (mesh's own or area-weighted)
};

struct SampleSettings {
  std::size_t count = 100000;
  std::uint64_t seed = 1;
  SampleNormals normals = SampleNormals::face;
};

/// `count` points uniformly distributed over the surface area (triangle chosen with probability
/// proportional to its area, then a uniform barycentric point). Deterministic for a given seed on
/// every platform (own PRNG, not std distributions). Colours are interpolated when the mesh has
/// them. Throws Error(bad_input) for a mesh with no triangles of positive area.
PointCloud sample_mesh(const Mesh& mesh, const SampleSettings& settings = {});

/// sample_mesh's points without holding them: on_chunk(first, chunk) for consecutive chunks of up
/// to `chunk_points` points, points [first, first + chunk.size()), in order; together they are
/// sample_mesh(mesh, settings), bit for bit (the random draws are made in order, the points from
/// them on `threads` threads: 0 = all cores). `with_normals` false leaves the chunks' normals empty.
/// Throws as sample_mesh, and Error(bad_argument) for chunk_points 0 or threads out of 0..1024.
void sample_mesh_chunks(const Mesh& mesh, const SampleSettings& settings, std::size_t chunk_points,
                        const std::function<void(std::uint64_t first, const PointCloud& chunk)>& on_chunk,
                        bool with_normals = true, int threads = 0);

struct SampleFileOptions {
  bool normals = true;                       ///< write nx ny nz
  std::size_t chunk_points = std::size_t{1} << 20;
  int threads = 0;                           ///< 0 = all cores
};

/// sample_mesh's points streamed into a binary PLY (this machine's byte order) at `path` (x y z float, nx ny nz
/// float unless options.normals is off, red green blue uchar when the mesh has colours): memory
/// O(chunk) for any count, 12 (or 24) bytes a point on disk. read_ply of the file gives
/// sample_mesh's cloud (without normals when they are off). Written under a temporary name and
/// renamed when complete (Error(write_failed)); throws as sample_mesh_chunks.
void sample_mesh_to_ply(const Mesh& mesh, const SampleSettings& settings, const std::string& path,
                        const SampleFileOptions& options = {});

}  // namespace pointvis
