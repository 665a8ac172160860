// Internal: exact k-nearest-neighbour queries over a point cloud, on a hierarchy of uniform grids
// sharing one Morton order. Hand-written because the packaged KD-tree (nanoflann, which this
// replaced) spent about 5 microseconds per 16-nearest query on a million scan points on this
// machine, ten times the arithmetic; here the points of a cell and its 26 neighbours are
// gathered once per cell, every query of the cell measures that short list, and selects among
// the candidates no farther than the previous query's neighbours (neighbour_grid.cpp, search).
// Measured (a scratch loop over the million points of bench/normals_bench.cpp's sphere, one
// thread, this machine): 0.78 us a query when each one selected from the whole list
// (std::nth_element), 0.66 us from the previous query's; since 2026-12-24 (a probe over 10^6
// dragon points) 0.69 us against 0.78 us for that; since 2026-12-25 0.44 us (a tighter bound,
// ranks, and blocks gathered from the level above: neighbour_grid.cpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "core/huge_array.h"
#include "pointvis/vec.h"

namespace pointvis::detail {

/// A cell edge for queries of k neighbours on a surface whose median nearest-neighbour spacing is
/// `spacing`, about the distance of the k-th neighbour: k points of a surface lie within about
/// sqrt(k / pi) spacings of a point where the sampling is even and up to twice that where it is
/// random. 0 for a spacing of 0 (the grid then picks its own).
inline double cell_for_neighbours(double spacing, std::size_t k) {
  return spacing > 0 ? 1.5 * spacing * std::sqrt(static_cast<double>(k) / std::numbers::pi) : 0.0;
}

class NeighbourGrid;

/// A grid for queries of k neighbours (NeighbourGrid below) whose cells suit the cloud: first
/// cell_for_neighbours(spacing, k), which assumes a surface; then, where the k-th neighbours of an
/// even sample of the points lie much nearer than that assumes (a noisy cloud, whose points fill a
/// shell as thick as the noise: its first level's blocks held ten times more candidates than a
/// query needs, and each coarser scale's more again), built again with cells of
/// kCellPerKthDistance times the sample's median k-th distance. The answers do not depend on the
/// cells, only the time does; the order of the points (order()) does, so a caller that subsamples
/// in that order builds its grid with the surface rule's cells.
NeighbourGrid grid_for_neighbours(std::span<const Vec3f> positions, double spacing, std::size_t k, int threads);

/// Per query: its k nearest points, the point itself included, ascending by (squared distance,
/// index): the same list a brute-force search returns. Squared distances are float, computed
/// from the float coordinates as (dx*dx + dy*dy) + dz*dz.
class NeighbourGrid {
 public:
  /// `cell_size` is the edge of the finest cells, world units (> 0; about the distance of the
  /// k-th neighbour gives the shortest lists). Points with a NaN or infinite coordinate are left
  /// out: they are nobody's neighbour and have none. Built on `threads` threads (0 = all cores);
  /// the grid is the same whatever their number.
  NeighbourGrid(std::span<const Vec3f> positions, double cell_size, int threads = 1);

  std::size_t size() const { return positions_.size(); }

  /// Points in the grid's order (the Morton order of their finest cells): order()[j] is the
  /// original index of the j-th. Queries of consecutive j share cells, so visiting points in this
  /// order keeps the work in cache.
  std::span<const std::uint32_t> order() const { return {original_.data(), original_.size()}; }

  /// The j-th point of order()'s position: positions[order()[j]], from the grid's own copy in
  /// that order (in cache where the queries go in that order; the cloud's own array is not).
  Vec3f position(std::size_t j) const { return positions_[j]; }

  /// Scratch for nearest(): one per thread.
  struct Scratch {
    /// The points of the cell block gathered last (structure of arrays, so the distances of a
    /// query to all of them vectorise) and their original indices.
    std::vector<float> xs, ys, zs;
    std::vector<std::uint32_t> ids;
    /// Per candidate, for the query at hand: its squared distance, and (distance bits << 32) |
    /// its slot, to select by.
    std::vector<float> d2;
    std::vector<std::uint64_t> keys;
    std::uint64_t block_key = ~0ull;
    int block_level = -1;
    /// The slots of the last query's neighbours, when it was answered from this block (search
    /// bounds the next query's list by them), and how many (0: none).
    std::vector<std::uint32_t> last_slots;
    std::size_t last_k = 0;
    /// The same neighbours' positions, which outlive the block: they bound the first query of the
    /// next one.
    std::vector<Vec3f> last_points;
  };

  /// The k nearest of the j-th point of order() (j, not its original index). Writes up to k
  /// original indices and squared distances, and where `points` is given their positions;
  /// returns how many (fewer than k only when the cloud has fewer finite points).
  std::size_t nearest(std::size_t j, std::size_t k, std::uint32_t* indices, float* squared_distances,
                      Scratch& scratch, Vec3f* points = nullptr) const;
  /// The same for any finite position (0 for a non-finite one).
  std::size_t nearest_to(Vec3f q, std::size_t k, std::uint32_t* indices, float* squared_distances,
                         Scratch& scratch, Vec3f* points = nullptr) const;

 private:
  struct Level {
    int shift = 0;                      // cell key = Morton code >> shift
    std::vector<std::uint64_t> keys;    // hash table: key + 1 (0 = empty)
    std::vector<std::uint32_t> begin;   // per slot: first sorted index of the cell
    std::vector<std::uint32_t> end;     // per slot: one past its last
    std::uint64_t mask = 0;
  };

  bool cell_range(const Level& level, std::uint64_t x, std::uint64_t y, std::uint64_t z, std::uint32_t& b,
                  std::uint32_t& e) const;
  std::size_t search(Vec3f q, std::uint64_t code, std::size_t k, std::uint32_t* indices, float* squared_distances,
                     Scratch& scratch, Vec3f* points) const;
  // The points of the block of `ring` cells around (cx, cy, cz) of levels_[level], into scratch.
  void gather(std::size_t level, std::uint64_t cx, std::uint64_t cy, std::uint64_t cz, int ring,
              Scratch& scratch) const;
  // The same for ring 1 below the top level, from the 8 cells of the level above that hold it.
  void gather_from_parents(std::size_t level, std::uint64_t cx, std::uint64_t cy, std::uint64_t cz,
                           Scratch& scratch) const;

  // Uninitialised until the constructor's threads write them (the first touch of their pages falls
  // to those threads).
  HugeArray<Vec3f> positions_;          // finite points, in Morton order
  HugeArray<std::uint32_t> original_;   // their original indices
  HugeArray<std::uint64_t> codes_;      // their Morton codes (finest cells)
  std::vector<Level> levels_;
  Vec3d lo_;
  double cell_ = 1;
  std::uint64_t cells_per_axis_ = 1;
};

}  // namespace pointvis::detail
