# libFuzzer targets (POINTVIS_BUILD_FUZZ=ON, clang only), one per parser: fuzz/<name>_fuzz.cpp
# becomes the executable pointvis_<name>_fuzz, and ctest replays its seed corpus (tests/corpus/...)
# once as the test fuzz_replay.<name>. A new target is one more line in the list below.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POINTVIS_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# One line per target: its source, then the seed corpora it replays (folders of tests/corpus,
# separated by commas), then extra libFuzzer options or "-". A new target is one more line.
# The table is also written to the build folder (fuzz/targets.txt) for scripts/fuzz-replay.sh,
# which fuzzes from the same corpora: the mapping lives here only.
set(fuzzers
  camera_json_fuzz.cpp   camera_json              -
  colmap_fuzz.cpp        colmap_fuzz              -dict=${CMAKE_CURRENT_SOURCE_DIR}/colmap.dict
  colmap_binary_fuzz.cpp colmap_binary            -
  las_fuzz.cpp           las,real/pdal-las        -
  nerf_fuzz.cpp          nerf                     -
  obj_fuzz.cpp           obj                      -
  pcd_fuzz.cpp           pcd,real/pcl-pcd         -
  ply_fuzz.cpp           ply                      -
  pts_fuzz.cpp           pts                      -
  text_columns_fuzz.cpp  xyz,text_columns         -
)
set(targets_file ${CMAKE_CURRENT_BINARY_DIR}/targets.txt)
file(WRITE ${targets_file} "")

# The fuzzers link an instrumented copy of the library (coverage for libFuzzer's guidance, ASan
# and UBSan for its checks), so that they are guided by, and check, the parser code rather than
# only their own file; the library target `pointvis` stays as configured.
set(fuzz_flags -fsanitize=fuzzer-no-link ${POINTVIS_SANITIZER_FLAGS})
pointvis_add_library(pointvis_fuzz_instrumented STATIC)
target_compile_options(pointvis_fuzz_instrumented PRIVATE ${fuzz_flags})
target_link_libraries(pointvis_fuzz_instrumented PRIVATE $<BUILD_INTERFACE:pointvis_warnings>)

while(fuzzers)
  list(POP_FRONT fuzzers source corpora options)
  string(REGEX REPLACE "_fuzz[.]cpp$" "" name ${source})
  string(REPLACE "," ";" corpus_list ${corpora})
  list(TRANSFORM corpus_list PREPEND ${PROJECT_SOURCE_DIR}/tests/corpus/)
  if(options STREQUAL "-")
    set(options "")
  endif()
  file(APPEND ${targets_file} "${name} ${corpora} ${options}\n")
  add_executable(pointvis_${name}_fuzz ${source})
  target_compile_options(pointvis_${name}_fuzz PRIVATE -fsanitize=fuzzer ${POINTVIS_SANITIZER_FLAGS})
  target_link_options(pointvis_${name}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  # Some targets drive internal entry points (src/io/*.h) that the public headers do not show.
  target_include_directories(pointvis_${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(pointvis_${name}_fuzz PRIVATE pointvis_fuzz_instrumented pointvis_warnings
    nlohmann_json::nlohmann_json)
  if(POINTVIS_BUILD_TESTS)
    # -runs=0: run every input of the corpora once, mutate nothing, write nothing; a crash, a
    # sanitizer report or a leak fails the test.
    add_test(NAME fuzz_replay.${name}
      COMMAND pointvis_${name}_fuzz ${options} -rss_limit_mb=2048 -runs=0 ${corpus_list})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz_replay TIMEOUT 300)
  endif()
endwhile()
