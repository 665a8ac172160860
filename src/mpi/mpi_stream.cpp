// The MPI driver (include/pointvis/mpi_stream.h): stream.h's StreamPart filled with MPI
// collectives, and mask files written through MPI-IO. Everything else is stream_visible_masks.
#include "pointvis/mpi_stream.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <utility>
#include <string>
#include <thread>
#include <vector>

#include "core/elapsed_ms.h"
#include "core/name_table.h"
#include "io/open_file_limit.h"
#include "io/temporary_files.h"
#include "pointvis/error.h"
#include "stream/stream_internal.h"

namespace pointvis {
namespace {

using Clock = std::chrono::steady_clock;

std::string mpi_message(int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  return std::string(text, static_cast<std::size_t>(std::max(0, length)));
}

// Allreduce in place, in pieces whose count fits the int MPI takes.
template <class T>
void allreduce(std::span<T> data, MPI_Datatype type, MPI_Op op) {
  constexpr std::size_t kPiece = std::size_t{1} << 28;
  for (std::size_t at = 0; at < data.size(); at += kPiece) {
    const int count = static_cast<int>(std::min(kPiece, data.size() - at));
    const int code = MPI_Allreduce(MPI_IN_PLACE, data.data() + at, count, type, op, MPI_COMM_WORLD);
    if (code != MPI_SUCCESS) throw_bad_input(ErrorLocation{}, "MPI_Allreduce failed: " + mpi_message(code));
  }
}

bool any_failed(bool mine) {
  int flag = mine ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &flag, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  return flag != 0;
}

// Runs `f` on every process and agrees on the outcome (stream_internal.h's rule, for the driver's
// own steps): this process's error is rethrown, another's becomes one saying so.
template <class F>
void agreed(F&& f) {
  std::exception_ptr failure;
  try {
    f();
  } catch (...) {
    failure = std::current_exception();
  }
  const bool any = any_failed(failure != nullptr);
  if (failure) std::rethrow_exception(failure);
  if (any) throw_bad_input(ErrorLocation{}, "another process of the distributed run failed (it reports why)");
}

StreamPart mpi_part(std::uint64_t first, std::uint64_t end, bool reduce, double* ms_allreduce) {
  StreamPart part;
  part.first = first;
  part.end = end;
  part.any_failed = any_failed;
  if (!reduce) {
    // Views split: each process's run is its own (its number of passes and batches differs), so
    // failures are agreed around the whole run instead of inside it.
    part.any_failed = nullptr;
    return part;
  }
  part.min_u64 = [ms_allreduce](std::span<std::uint64_t> d) {
    const auto t = Clock::now();
    allreduce(d, MPI_UINT64_T, MPI_MIN);
    *ms_allreduce += ms_since(t);
  };
  part.min_u32 = [ms_allreduce](std::span<std::uint32_t> d) {
    const auto t = Clock::now();
    allreduce(d, MPI_UINT32_T, MPI_MIN);
    *ms_allreduce += ms_since(t);
  };
  part.min_f64 = [](std::span<double> d) { allreduce(d, MPI_DOUBLE, MPI_MIN); };
  part.sum_u64 = [](std::span<std::uint64_t> d) { allreduce(d, MPI_UINT64_T, MPI_SUM); };
  return part;
}

// The outputs as files every process writes into (MPI-IO), under the temporaries rank 0 made
// with write_file_atomic's policy (temporary_files.h: `.NAME.pointvis-tmp-<hex>` beside the target,
// locked and registered on rank 0 while they exist); commit() renames them on rank 0 after every
// process closed its view of them. Destroyed uncommitted (on every process: failures are agreed),
// they are closed and removed.
class SharedFiles {
 public:
  SharedFiles(std::span<const std::string> outputs, int rank) : outputs_(outputs.begin(), outputs.end()) {
    std::string names;
    // Rank 0 holds each file twice (its temporary, and MPI's view of it), the others once.
    agreed([&] {
      if (!outputs_.empty()) make_room_for_open_files((rank == 0 ? 2 : 1) * outputs_.size(), outputs_.front());
    });
    agreed([&] {
      if (rank != 0) return;
      for (const std::string& out : outputs_) {
        owned_.emplace_back(out);
        names += owned_.back().path() + '\n';
      }
    });
    unsigned long long length = names.size();
    MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
    names.resize(static_cast<std::size_t>(length));
    MPI_Bcast(names.data(), static_cast<int>(length), MPI_CHAR, 0, MPI_COMM_WORLD);
    for (std::size_t at = 0; at < names.size();) {
      const std::size_t end = names.find('\n', at);
      temps_.push_back(names.substr(at, end - at));
      at = end + 1;
    }
    files_.assign(outputs_.size(), MPI_FILE_NULL);
    for (std::size_t k = 0; k < outputs_.size(); ++k) {
      int code = MPI_SUCCESS;
      agreed([&] {
        code = MPI_File_open(MPI_COMM_WORLD, temps_[k].c_str(), MPI_MODE_WRONLY, MPI_INFO_NULL, &files_[k]);
        if (code != MPI_SUCCESS) {
          files_[k] = MPI_FILE_NULL;
          throw_write_failed(outputs_[k], "cannot open the temporary file '" + temps_[k] + "': " + mpi_message(code));
        }
      });
    }
  }
  ~SharedFiles() { close_all(); }  // then owned_ removes the temporaries not renamed
  SharedFiles(const SharedFiles&) = delete;
  SharedFiles& operator=(const SharedFiles&) = delete;

  void write_at(std::size_t k, std::uint64_t offset, std::span<const std::byte> bytes) {
    MPI_Status status;
    const int code = MPI_File_write_at(files_[k], static_cast<MPI_Offset>(offset), bytes.data(),
                                       static_cast<int>(bytes.size()), MPI_BYTE, &status);
    if (code != MPI_SUCCESS)
      throw_write_failed(outputs_[k], "writing " + std::to_string(bytes.size()) + " bytes at byte " +
                                          std::to_string(offset) + " of '" + temps_[k] + "' failed: " + mpi_message(code));
  }

  void commit() {
    agreed([&] {
      for (std::size_t k = 0; k < files_.size(); ++k) {
        const int code = MPI_File_sync(files_[k]);
        if (code != MPI_SUCCESS) throw_write_failed(outputs_[k], "flushing '" + temps_[k] + "' failed: " + mpi_message(code));
      }
    });
    close_all();
    agreed([&] {
      // Renamed while rank 0 still holds each temporary open and locked, as write_file_atomic does.
      for (std::size_t k = 0; k < owned_.size(); ++k)
        if (owned_[k].rename_over_target() != 0)
          throw_write_failed(outputs_[k], "cannot rename '" + temps_[k] + "' over the target");
    });
    owned_.clear();
  }

 private:
  void close_all() {
    for (MPI_File& f : files_)
      if (f != MPI_FILE_NULL) MPI_File_close(&f);
  }
  std::vector<std::string> outputs_, temps_;
  std::vector<MPI_File> files_;
  std::vector<HeldTemporary> owned_;  // rank 0's: open, locked and registered until renamed or removed
};

}  // namespace

MpiSession::MpiSession() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    owns_ = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

bool MpiSession::wait_for_all(std::chrono::milliseconds timeout) const {
  // A barrier that gives up: were one process not to come (a failure not agreed), a plain
  // MPI_Barrier would hang the others for ever.
  MPI_Request request;
  if (MPI_Ibarrier(MPI_COMM_WORLD, &request) != MPI_SUCCESS) return false;
  const auto end = Clock::now() + timeout;
  int done = 0;
  while (MPI_Test(&request, &done, MPI_STATUS_IGNORE) == MPI_SUCCESS && !done) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return done != 0;
}

MpiSession::~MpiSession() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (owns_ && !finalized) MPI_Finalize();
}

const char* mpi_distribution_name(MpiDistribution d) {
  static constexpr std::pair<const char*, MpiDistribution> kNames[] = {
      {"automatic", MpiDistribution::automatic}, {"points", MpiDistribution::points}, {"views", MpiDistribution::views}};
  return name_of(d, kNames);
}

MpiDistribution choose_mpi_distribution(const PointFileInfo& info, std::span<const Camera> cameras,
                                        const VisibilitySettings& settings, int processes) {
  if (processes <= 1) return MpiDistribution::points;
  if (info.record_size == 0) return MpiDistribution::views;
  if (cameras.size() < static_cast<std::size_t>(processes)) return MpiDistribution::points;
  const double bytes_per_pixel = settings.mode == VisibilityMode::surface ? 12 : 8;
  double reduced = 0;
  for (const Camera& c : cameras) reduced += double(c.width) * double(c.height) * bytes_per_pixel;
  const double extra_read = (1 - 1.0 / processes) * double(info.point_count) * double(info.record_size);
  return reduced > extra_read ? MpiDistribution::views : MpiDistribution::points;
}

MpiStreamResult mpi_stream_visible_mask_files(const MpiSession& session, const std::string& path,
                                              std::span<const Camera> cameras, const VisibilitySettings& settings,
                                              std::span<const std::string> outputs, MaskFileFormat format,
                                              const StreamSettings& stream, MpiDistribution distribution) {
  if (outputs.size() != cameras.size())
    throw_bad_argument("mpi_stream_visible_mask_files: " + std::to_string(outputs.size()) + " output paths for " +
                       std::to_string(cameras.size()) + " cameras");
  MpiStreamResult result;
  result.rank = session.rank();
  result.size = session.size();
  const int rank = result.rank, size = result.size;
  PointFileInfo info;
  agreed([&] { info = inspect_point_file(path); });
  result.used = distribution == MpiDistribution::automatic ? choose_mpi_distribution(info, cameras, settings, size)
                                                          : distribution;
  if (result.used == MpiDistribution::points && size > 1 && info.record_size == 0)
    throw_bad_argument(path + ": a " + std::string(point_file_format_name(info.format)) +
                       " file cannot be split by points (its records have no fixed size); distribute the views, or "
                       "convert it to binary PLY");

  SharedFiles files(outputs, rank);
  auto write = [&](std::size_t view, const MaskBits& m) {
    if (format == MaskFileFormat::bits) {
      files.write_at(view, mask_file_offset(format, m.first), std::as_bytes(m.bytes));
      return;
    }
    std::string text(2 * m.count, '\n');
    for (std::uint64_t k = 0; k < m.count; ++k) text[2 * k] = (m.bytes[k / 8] >> (k % 8)) & 1 ? '1' : '0';
    files.write_at(view, mask_file_offset(format, m.first), std::as_bytes(std::span<const char>(text)));
  };

  if (result.used == MpiDistribution::points) {
    const std::uint64_t n = info.point_count, r = static_cast<std::uint64_t>(rank), R = static_cast<std::uint64_t>(size);
    // floor(n k / R) without overflow, rounded down to a multiple of 8 (so each process owns its
    // mask bytes); the last process ends at n.
    auto start = [&](std::uint64_t k) { return k == R ? n : (n / R * k + n % R * k / R) / 8 * 8; };
    const StreamPart part = mpi_part(start(r), start(r + 1), true, &result.ms_allreduce);
    result.stats = stream_visible_masks(path, cameras, settings, [&](const MaskBits& m) { write(m.view, m); }, stream, part);
    result.bytes_allreduced = result.stats.bytes_reduced;
  } else {
    std::vector<Camera> mine;
    std::vector<std::size_t> global;
    for (std::size_t k = static_cast<std::size_t>(rank); k < cameras.size(); k += static_cast<std::size_t>(size)) {
      mine.push_back(cameras[k]);
      global.push_back(k);
    }
    const StreamPart part = mpi_part(0, std::numeric_limits<std::uint64_t>::max(), false, &result.ms_allreduce);
    StreamStats local;
    agreed([&] {
      if (mine.empty()) {
        local.file = info;
        return;
      }
      local = stream_visible_masks(path, mine, settings, [&](const MaskBits& m) { write(global[m.view], m); }, stream, part);
    });
    // Every process learns every view's counts.
    std::vector<std::uint64_t> counts(kSummedViewCounts * cameras.size(), 0);
    for (std::size_t j = 0; j < mine.size(); ++j) put_summed_counts(local.views[j], &counts[kSummedViewCounts * global[j]]);
    allreduce(std::span<std::uint64_t>(counts), MPI_UINT64_T, MPI_SUM);
    result.stats = local;
    result.stats.file = info;
    result.stats.points = info.count_known ? info.point_count : local.points;
    result.stats.views.assign(cameras.size(), VisibilityStats{});
    for (std::size_t k = 0; k < cameras.size(); ++k) take_summed_counts(&counts[kSummedViewCounts * k], result.stats.views[k]);
    result.stats.views_per_batch = cameras.size();  // over all processes
    // Rank 0 may have had no view to learn the spacing from (fewer views than processes).
    double spacing[1] = {-local.point_spacing};
    if (mine.empty()) spacing[0] = 0;
    allreduce(std::span<double>(spacing), MPI_DOUBLE, MPI_MIN);
    result.stats.point_spacing = -spacing[0];
  }
  files.commit();
  return result;
}

}  // namespace pointvis
