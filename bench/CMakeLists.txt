# Google Benchmark suite (speed lives here, never in tests): one file per stage.
find_package(benchmark REQUIRED)
set(sources
  normals_bench.cpp ply_read_bench.cpp render_bench.cpp visibility_bench.cpp visible_mask_bench.cpp
)
add_executable(pointvis_bench ${sources})
target_link_libraries(pointvis_bench PRIVATE pointvis::pointvis benchmark::benchmark_main)
pointvis_use_build_flags(pointvis_bench)
target_compile_definitions(pointvis_bench PRIVATE POINTVIS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
