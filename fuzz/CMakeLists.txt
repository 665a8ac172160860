# libFuzzer targets (POINTVIS_BUILD_FUZZ=ON, clang only), one per parser: fuzz/<name>_fuzz.cpp
# becomes the executable pointvis_<name>_fuzz, and ctest replays its seed corpus (tests/corpus/...)
# once as the test fuzz_replay.<name>. A new target is one more line in the list below.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POINTVIS_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# source, seed corpus folder under tests/corpus
set(fuzzers
  colmap_fuzz.cpp colmap_fuzz
  las_fuzz.cpp    las
  pcd_fuzz.cpp    pcd
  ply_fuzz.cpp    ply
)

# The fuzzers link an instrumented copy of the library (coverage for libFuzzer's guidance, ASan
# and UBSan for its checks), so that they are guided by, and check, the parser code rather than
# only their own file; the library target `pointvis` stays as configured.
set(fuzz_flags -fsanitize=fuzzer-no-link ${POINTVIS_SANITIZER_FLAGS})
pointvis_add_library(pointvis_fuzz_instrumented STATIC)
target_compile_options(pointvis_fuzz_instrumented PRIVATE ${fuzz_flags})
target_link_libraries(pointvis_fuzz_instrumented PRIVATE $<BUILD_INTERFACE:pointvis_warnings>)

while(fuzzers)
  list(POP_FRONT fuzzers source corpus)
  string(REGEX REPLACE "_fuzz[.]cpp$" "" name ${source})
  add_executable(pointvis_${name}_fuzz ${source})
  target_compile_options(pointvis_${name}_fuzz PRIVATE -fsanitize=fuzzer ${POINTVIS_SANITIZER_FLAGS})
  target_link_options(pointvis_${name}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(pointvis_${name}_fuzz PRIVATE pointvis_fuzz_instrumented pointvis_warnings)
  if(POINTVIS_BUILD_TESTS)
    # -runs=0: run every input of the corpus once, mutate nothing, write nothing; a crash, a
    # sanitizer report or a leak fails the test.
    add_test(NAME fuzz_replay.${name}
      COMMAND pointvis_${name}_fuzz -runs=0 ${PROJECT_SOURCE_DIR}/tests/corpus/${corpus})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz_replay TIMEOUT 300)
  endif()
endwhile()
