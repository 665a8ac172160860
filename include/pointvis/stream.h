// Visibility of a cloud too large for memory: the points are read from their file in chunks
// (point_stream.h), never all at once, in two passes per batch of views (issue 14).
//
//   pass 1: every chunk is projected into every view of the batch: the per-pixel 64-bit
//           (depth bits << 32 | point index) keys by min, as compute_visible_mask does, and in
//           surface mode the splat of every candidate into the front-surface buffer.
//   then, per pixel: the window test of each pixel's winner, and in surface mode the front surface
//           (the winner's depth, or the inserted point's where the winner was hidden, and the splat).
//   pass 2: every chunk again: each point's decision, written as mask bits in input order.
//
// Memory: per view in flight 9 bytes per pixel (pixel mode: keys, hidden flags) or 13 (surface
// mode: and the front surface) and 1.2 bytes per chunk point (its decisions and mask bytes), plus
// two chunks of positions and normals (24 bytes a point each); when a batch has fewer views than
// threads, each further thread working on a view holds its own 8 (pixel mode) or 12 bytes per pixel
// of that view during pass 1. The masks go to the caller as they are made. The views of a batch share the passes; more views than `StreamSettings::view_memory` holds
// are run in several batches, each reading the file twice.
//
// The masks equal compute_visible_mask's on the same points in file order with the same settings
// (and, in surface mode, the same point_spacing), bit for bit: the per-point and per-pixel rules are
// the fast path's own (src/visibility/mask_rules.h, depth_key.h, splat_depth.h, surface_rule.h).
// Point indices in the keys are 32-bit as there, so one file holds at most 2^32 - 2 points.
//
// Surface mode without settings.point_spacing: the spacing is estimated first, by
// stream_point_spacing (one more pass over the file, two more for text files).
//
// The origin (point_stream.h): the first whole pass finds the one the whole-file reader chooses;
// when the reader's guess was another (georeferenced PLY with double coordinates, text with large
// coordinates whose first point is not the smallest, LAS with wrong header bounds), that pass is
// repeated in the right frame (StreamStats::origin_repeated), one more pass over the file.
//
// What it does not do that the in-memory CLI path does: normals are never estimated (a cloud
// without normals skips back-point removal, stage 1), and files are read as point_stream.h says
// (PLY: the vertex element only).
//
// Distributed runs (src/mpi/): each process passes its share of the points in `StreamPart` and the
// reductions that combine per-pixel buffers across processes (MPI_Allreduce with MPI_MIN). The min
// over (depth, index) keys is associative and commutative, so the masks do not depend on how the
// points are split. Each process's mask bits are those of its own points.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "pointvis/camera.h"
#include "pointvis/pipeline.h"
#include "pointvis/point_stream.h"
#include "pointvis/visibility.h"

namespace pointvis {

struct StreamSettings {
  /// Points decoded and projected at a time (rounded up to a multiple of 8). Two chunks are held:
  /// one being read while the other is processed.
  std::size_t chunk_points = std::size_t{1} << 20;
  /// Bytes the per-view buffers of one batch may take (stream_bytes_per_view each); 0 = every
  /// view in one batch. At least one view runs per batch whatever this says.
  std::uint64_t view_memory = 0;
  /// How far the passes over the file have gone, for a front end's progress line (pipeline.h's
  /// StepProgress): "spacing" (0 of n points as the estimate starts, n of n as it ends), then per
  /// batch "depth pass" and "mask pass", in this process's points read (total 0 while a text
  /// file's count is unknown), " (views A-B of N)" (" (view A of N)" for one) added to the name when
  /// there are several batches. On the calling thread; it must not throw. Empty: nothing is reported.
  StepProgress progress;
};

/// A process's share of a distributed run and how it meets the others. The default is a run on
/// its own: the whole file, no reductions.
struct StreamPart {
  /// This process's points: [first, end) of the file, `first` a multiple of 8 (so that its mask
  /// bytes are its own). Text files only as a whole (first = 0).
  std::uint64_t first = 0;
  std::uint64_t end = std::numeric_limits<std::uint64_t>::max();
  /// Element-wise across every process, in place; each unset one means "alone". Every process
  /// calls them in the same order with arrays of the same length (collective operations).
  std::function<void(std::span<std::uint64_t>)> min_u64;
  std::function<void(std::span<std::uint32_t>)> min_u32;
  std::function<void(std::span<double>)> min_f64;
  std::function<void(std::span<std::uint64_t>)> sum_u64;
  /// Told whether this process failed, returns whether any did: called at the end of every
  /// phase, so that all processes stop together rather than wait for one that threw.
  std::function<bool(bool)> any_failed;
};

/// Mask bits of one view for points [first, first + count): point first + k is bit k % 8 (least
/// significant first) of bytes[k / 8]; `first` is a multiple of 8. The bits past `count` in the
/// last byte are 0.
struct MaskBits {
  std::size_t view = 0;
  std::uint64_t first = 0;
  std::uint64_t count = 0;
  std::span<const std::uint8_t> bytes;
};
/// Called on the calling thread, for each view in increasing `first`, covering the process's
/// points once. Exceptions it throws end the run (and reach the caller).
using MaskSink = std::function<void(const MaskBits&)>;

struct StreamStats {
  PointFileInfo file;            ///< as read; `origin` is the one the positions were relative to
  std::uint64_t points = 0;      ///< points in the file (all processes' parts)
  double point_spacing = 0;      ///< surface mode: the spacing used (given or estimated)
  bool spacing_estimated = false;
  std::size_t views_per_batch = 0;
  std::size_t batches = 0;
  std::size_t file_passes = 0;   ///< full passes over this process's part, counting spacing and repeats
  bool origin_repeated = false;  ///< the reader's guess of the origin was not the file's: a pass was repeated (point_stream.h)
  double ms_spacing = 0, ms_pass1 = 0, ms_reduce = 0, ms_pixels = 0, ms_pass2 = 0, ms_total = 0;
  std::uint64_t bytes_reduced = 0;   ///< bytes this process handed to the min reductions
  std::vector<VisibilityStats> views;  ///< per view, the counts compute_visible_mask returns (ms_*: 0)
  std::vector<std::string> warnings;
};

/// Bytes of per-pixel buffers one view holds during a streamed run.
std::uint64_t stream_bytes_per_view(const Camera& camera, const VisibilitySettings& settings);

/// The masks of every camera for the cloud in `path`, streamed to `on_bits`. Throws
/// Error(bad_argument) for bad cameras or settings (compute_visibility's checks), a part that is
/// not one (first not a multiple of 8; a text file split), or a file of 2^32 - 1 points or more;
/// Error(bad_input) as PointChunkReader does. An empty camera list reads nothing.
StreamStats stream_visible_masks(const std::string& path, std::span<const Camera> cameras,
                                 const VisibilitySettings& settings, const MaskSink& on_bits,
                                 const StreamSettings& stream = {}, const StreamPart& part = {});

/// The spacing estimate_point_spacing(all points, samples, seed) gives the cloud in `path`, from
/// passes over the file that hold only the samples: the same sample indices, whose positions are
/// read directly (fixed-size records) or in one pass (text), then one pass in which every point
/// updates the nearest neighbour of the samples within R of it, R = 32 grid cells of
/// estimate_point_spacing's size (sqrt(box area / n), here of the samples' box). It is the same
/// median of true nearest-neighbour distances (0 excluded, as duplicates) whenever each sample's
/// nearest neighbour lies within R and within estimate_point_spacing's own search (16 of its
/// cells); samples with no neighbour within R are left out. `points` as estimate_point_spacing:
/// 0 for fewer than 2 points. `part`: each process searches its own points (positions as
/// `read.origin` says).
double stream_point_spacing(const std::string& path, std::size_t samples = kSpacingSamples,
                            std::uint64_t seed = kSpacingSeed, const StreamPart& part = {},
                            const PointReadOptions& read = {});

// ---- mask files -----------------------------------------------------------------------------------

enum class MaskFileFormat {
  bits,  ///< ceil(points / 8) bytes, point i = bit i % 8 of byte i / 8, least significant first
  text,  ///< one line per point, "0" or "1" (read_mask_file, eval.h)
};

/// stream_visible_masks into one file per camera, `outputs[k]` for camera k (as many as cameras).
/// Each is written beside its path under a temporary name and renamed when every mask is done, so
/// a failure leaves no partial file (Error(write_failed)). An output that is also the input is
/// refused before any work (bad_argument).
StreamStats stream_visible_mask_files(const std::string& path, std::span<const Camera> cameras,
                                      const VisibilitySettings& settings, std::span<const std::string> outputs,
                                      MaskFileFormat format, const StreamSettings& stream = {});

/// Bytes per point a mask file takes: 1/8 (bits, rounded up over the file) or 2 (text).
/// The byte offset of point i's mask in a file of `format` (i a multiple of 8 for bits).
std::uint64_t mask_file_offset(MaskFileFormat format, std::uint64_t point);
/// The bytes of a whole mask file for `points` points.
std::uint64_t mask_file_size(MaskFileFormat format, std::uint64_t points);

// ---- choosing between the paths -----------------------------------------------------------------

/// Roughly the bytes the in-memory path (read_point_cloud, normals, a spatially sorted copy and
/// compute_visible_mask's per-point scratch on `workers` threads) holds for the cloud of `info`:
/// per point 12 (positions) + 12 (normals, read or estimated) + 24 (the sorted copy) + 8 (its order
/// and inverse) + 4 (normal estimation's neighbour scratch) + 17 per worker (scratch and mask),
/// plus 16 per point for LAS's intensity and classification. For XYZ text the count is taken as
/// file size / 24 bytes per line (short lines of three numbers), an over-estimate for longer lines.
std::uint64_t in_memory_bytes_estimate(const PointFileInfo& info, std::size_t workers);

/// How many processes an MPI launcher started this one among (OpenMPI's OMPI_COMM_WORLD_SIZE, or
/// PMI_SIZE of MPICH and Slurm), from the environment alone; 0 when no launcher did. Lets a build
/// without MPI refuse to run as one of many copies that would each write every output.
int launched_process_count();

}  // namespace pointvis
