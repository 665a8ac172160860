// MPI_Allreduce(MPI_MIN) of per-pixel 64-bit keys alone, the exchange a points-split streamed run
// makes after pass 1 (include/pointvis/mpi_stream.h): `views` buffers of width x height keys, the
// median of `repetitions` timed rounds as rank 0 sees them, after a barrier. For the cost model of
// docs/performance.md ("Scale"). Built with POINTVIS_MPI:
//   mpirun -n R build/bench/pointvis_mpi_allreduce_bench [views=16] [pixels=1048576] [repetitions=5]
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const int views = argc > 1 ? std::atoi(argv[1]) : 16;
  const long pixels = argc > 2 ? std::atol(argv[2]) : 1L << 20;
  const int repetitions = argc > 3 ? std::atoi(argv[3]) : 5;
  std::vector<std::uint64_t> keys(static_cast<std::size_t>(pixels));
  for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = (i * 2654435761u + static_cast<std::uint64_t>(rank)) | 1;
  std::vector<double> ms;
  for (int r = 0; r < repetitions; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t = MPI_Wtime();
    for (int v = 0; v < views; ++v)
      MPI_Allreduce(MPI_IN_PLACE, keys.data(), static_cast<int>(pixels), MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
    ms.push_back((MPI_Wtime() - t) * 1000);
  }
  std::sort(ms.begin(), ms.end());
  if (rank == 0) {
    const double bytes = 8.0 * static_cast<double>(pixels) * views;
    std::printf("R = %d: %d x %ld keys (%.0f MB): median %.1f ms (%.0f MB/s), min %.1f ms\n", size, views, pixels, bytes / 1e6,
                ms[ms.size() / 2], bytes / 1e6 / (ms[ms.size() / 2] / 1000), ms.front());
  }
  MPI_Finalize();
  return 0;
}
