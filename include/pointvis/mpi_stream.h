// Many machines: the streamed visibility of stream.h split between the processes of an MPI run
// (issue 14). Only in builds with POINTVIS_MPI=ON (Debian's libopenmpi-dev), in the library target
// pointvis::mpi; the rest of pointvis needs no MPI.
//
// Two ways to share the work, chosen per run (choose_mpi_distribution documents the rule):
// - points: process r of R reads points [first_r, first_{r+1}) of the file (first_r = floor(n r / R)
//   rounded down to a multiple of 8; fixed-size records only: binary PLY, LAS), builds its partial
//   per-pixel buffers in pass 1, and MPI_Allreduce(MPI_MIN) combines them (the 64-bit depth keys;
//   in surface mode also the splat, whose positive float depths order as their bit patterns); each
//   process then decides its own points and writes its slice of every mask at its byte offset
//   (MPI-IO, MPI_File_write_at). The spacing estimate's nearest-neighbour distances are combined
//   the same way. Every min is associative and commutative, so the masks are those of one process.
// - views: process r runs the views r, r + R, r + 2R, ... over the whole file and writes their mask
//   files; nothing is exchanged but the counts.
// Every process gets the run's StreamStats (counts summed over processes); timings are rank 0's.
#pragma once

#include <span>
#include <string>
#include <chrono>
#include <vector>

#include "pointvis/stream.h"

namespace pointvis {

/// MPI for the life of the object: MPI_Init_thread (MPI_THREAD_FUNNELED: only the thread that
/// made it calls MPI) unless MPI already runs, MPI_Finalize at the end if it started it. One per
/// process, made before any other MPI call of the library.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Waits until every process has called this, or until `timeout` has passed (false then). For a
  /// failure the processes report together (the library agrees on failures): each says why,
  /// then waits here, then exits, since mpirun stops the others as soon as one exits with an
  /// error and could cut off the message of the process that failed.
  bool wait_for_all(std::chrono::milliseconds timeout) const;

 private:
  int rank_ = 0, size_ = 1;
  bool owns_ = false;
};

enum class MpiDistribution { automatic, points, views };
const char* mpi_distribution_name(MpiDistribution d);

/// The rule for `automatic`, from the cost model of docs/performance.md ("Scale"): with equal
/// network and read bandwidths, splitting the points costs an allreduce of V x P x b bytes per
/// batch (V views of P pixels, b = 8 bytes per pixel, 12 in surface mode), splitting the views costs
/// each process reading the whole file instead of 1/R of it, (1 - 1/R) x n x record bytes per pass.
/// So: views when there are at least R views, V x P x b > (1 - 1/R) x n x record, or the file has
/// no fixed-size records (text, which cannot be split by points); otherwise points. R = 1: points
/// (a single process reads everything either way).
MpiDistribution choose_mpi_distribution(const PointFileInfo& info, std::span<const Camera> cameras,
                                        const VisibilitySettings& settings, int processes);

struct MpiStreamResult {
  StreamStats stats;        ///< the run's: per-view counts of all processes, rank 0's timings
  MpiDistribution used = MpiDistribution::points;
  int rank = 0, size = 1;
  double ms_allreduce = 0;  ///< rank 0: time inside MPI_Allreduce for the per-pixel buffers
  std::uint64_t bytes_allreduced = 0;  ///< per process, the per-pixel buffers' bytes
};

/// stream_visible_mask_files over the processes of MPI_COMM_WORLD (collective: every process
/// calls it with the same arguments). Outputs are written beside their paths under temporary
/// names (made by rank 0) and renamed by rank 0 once every process has written; on any process's
/// failure they are removed and every process throws (its own error, or Error(bad_input) saying
/// another process failed). Throws Error(bad_argument) for `points` with a text file.
MpiStreamResult mpi_stream_visible_mask_files(const MpiSession& session, const std::string& path,
                                              std::span<const Camera> cameras, const VisibilitySettings& settings,
                                              std::span<const std::string> outputs, MaskFileFormat format,
                                              const StreamSettings& stream = {},
                                              MpiDistribution distribution = MpiDistribution::automatic);

}  // namespace pointvis
