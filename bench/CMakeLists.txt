# Google Benchmark suite (speed lives here, never in tests): one file per stage.
find_package(benchmark REQUIRED)
set(sources
  bench_support.cpp normals_bench.cpp ply_read_bench.cpp render_bench.cpp spacing_masks_bench.cpp stream_bench.cpp
  visibility_bench.cpp visible_call_bench.cpp visible_mask_bench.cpp viewer_live_bench.cpp
)
add_executable(pointvis_bench ${sources})
target_link_libraries(pointvis_bench PRIVATE pointvis::pointvis pointvis::viewer benchmark::benchmark_main)
pointvis_use_build_flags(pointvis_bench)
target_compile_definitions(pointvis_bench PRIVATE POINTVIS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
if(POINTVIS_MPI)
  # The per-pixel allreduce alone (bench/mpi/allreduce_bench.cpp), for the MPI cost model.
  add_executable(pointvis_mpi_allreduce_bench mpi/allreduce_bench.cpp)
  target_link_libraries(pointvis_mpi_allreduce_bench PRIVATE MPI::MPI_CXX)
  pointvis_use_build_flags(pointvis_mpi_allreduce_bench)
endif()
