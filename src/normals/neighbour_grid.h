// Internal: exact k-nearest-neighbour queries over a point cloud, on a hierarchy of uniform grids
// sharing one Morton order. Hand-written because the packaged KD-tree (nanoflann, which this
// replaced) spent about 5 microseconds per 16-nearest query on a million scan points on this
// machine, ten times the arithmetic; here the points of a cell and its 26 neighbours are
// gathered once per cell and every query of the cell scans that short list.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "pointvis/vec.h"

namespace pointvis::detail {

/// A cell edge for queries of k neighbours on a surface whose median nearest-neighbour spacing is
/// `spacing`, about the distance of the k-th neighbour: k points of a surface lie within about
/// sqrt(k / pi) spacings of a point where the sampling is even and up to twice that where it is
/// random. 0 for a spacing of 0 (the grid then picks its own).
inline double cell_for_neighbours(double spacing, std::size_t k) {
  return spacing > 0 ? 1.5 * spacing * std::sqrt(static_cast<double>(k) / std::numbers::pi) : 0.0;
}

/// Per query: its k nearest points, the point itself included, ascending by (squared distance,
/// index): the same list a brute-force search returns. Squared distances are float, computed
/// from the float coordinates as (dx*dx + dy*dy) + dz*dz.
class NeighbourGrid {
 public:
  /// `cell_size` is the edge of the finest cells, world units (> 0; about the distance of the
  /// k-th neighbour gives the shortest lists). Points with a NaN or infinite coordinate are left
  /// out: they are nobody's neighbour and have none.
  NeighbourGrid(std::span<const Vec3f> positions, double cell_size);

  std::size_t size() const { return positions_.size(); }

  /// Points in the grid's order (the Morton order of their finest cells): order()[j] is the
  /// original index of the j-th. Queries of consecutive j share cells, so visiting points in this
  /// order keeps the work in cache.
  std::span<const std::uint32_t> order() const { return original_; }

  struct Measured {
    float d2;
    std::uint32_t index;
  };
  /// Scratch for nearest(): one per thread.
  struct Scratch {
    /// Candidates by (distance, slot), packed as (distance bits << 32) | slot: a distance is a
    /// float >= 0, whose bits order as the floats do, so one integer sort orders both.
    std::vector<std::uint64_t> ranked;
    std::vector<Measured> measured;
    /// The points of the cell block gathered last, by distance from the block's centre.
    std::vector<std::uint32_t> candidates;
    std::vector<float> from_center;
    Vec3f center;
    std::uint64_t block_key = ~0ull;
    int block_level = -1;
  };

  /// The k nearest of the j-th point of order() (j, not its original index). Writes up to k
  /// original indices and squared distances; returns how many (fewer than k only when the cloud
  /// has fewer finite points).
  std::size_t nearest(std::size_t j, std::size_t k, std::uint32_t* indices, float* squared_distances,
                      Scratch& scratch) const;
  /// The same for any finite position (0 for a non-finite one).
  std::size_t nearest_to(Vec3f q, std::size_t k, std::uint32_t* indices, float* squared_distances,
                         Scratch& scratch) const;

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
                     Scratch& scratch) const;
  void gather(const Level& level, int level_index, std::uint64_t cx, std::uint64_t cy, std::uint64_t cz, int ring,
              Scratch& scratch) const;

  std::vector<Vec3f> positions_;        // finite points, in Morton order
  std::vector<std::uint32_t> original_; // their original indices
  std::vector<std::uint64_t> codes_;    // their Morton codes (finest cells)
  std::vector<Level> levels_;
  Vec3d lo_;
  double cell_ = 1;
  std::uint64_t cells_per_axis_ = 1;
};

}  // namespace pointvis::detail
