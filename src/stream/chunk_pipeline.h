// Internal: a chunk reader that reads chunk k + 1 (on a thread of its own) while the caller
// processes chunk k, so that reading the file and projecting its points overlap.
#pragma once

#include <cstddef>
#include <future>
#include <utility>

#include "pointvis/point_stream.h"

namespace pointvis {

class ChunkPipeline {
 public:
  ChunkPipeline(PointChunkReader& reader, std::size_t chunk_points) : reader_(reader), chunk_points_(chunk_points) {
    launch();
  }
  ~ChunkPipeline() {
    if (pending_.valid()) pending_.wait();
  }
  ChunkPipeline(const ChunkPipeline&) = delete;
  ChunkPipeline& operator=(const ChunkPipeline&) = delete;

  /// The next chunk (valid until the next call), or nullptr at the end. Rethrows the reader's errors.
  const PointChunk* next() {
    const bool got = pending_.get();
    if (!got) return nullptr;
    std::swap(current_, ahead_);
    launch();
    return &current_;
  }

 private:
  void launch() {
    pending_ = std::async(std::launch::async, [this] { return reader_.next(ahead_, chunk_points_); });
  }
  PointChunkReader& reader_;
  std::size_t chunk_points_;
  PointChunk current_, ahead_;
  std::future<bool> pending_;
};

}  // namespace pointvis
