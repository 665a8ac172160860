# libFuzzer targets (POINTVIS_BUILD_FUZZ=ON, clang only), one per parser: every
# fuzz/<name>_fuzz.cpp becomes the executable pointvis_<name>_fuzz. scripts/fuzz-replay.sh builds
# them in a folder of their own and replays tests/corpus.
#
# The fuzzers link an instrumented copy of the library, pointvis_fuzz_library, built here from the
# library's own sources (those the parsers use), include folders and dependencies (read from the pointvis target, which is
# left as it is), with coverage instrumentation and ASan + UBSan: so the fuzzers are guided by, and
# check, the parser code rather than only their own files.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POINTVIS_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(POINTVIS_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)

get_target_property(pointvis_sources pointvis SOURCES)
get_target_property(pointvis_source_dir pointvis SOURCE_DIR)
get_target_property(pointvis_links pointvis LINK_LIBRARIES)
list(TRANSFORM pointvis_sources PREPEND "${pointvis_source_dir}/" REGEX "^[^/]")
# The parsers and what they call (core, io, and sample for a mesh read as a cloud): the rest of the
# library is not linked into a fuzzer, so it need not be compiled for one.
list(FILTER pointvis_sources INCLUDE REGEX "/src/(core|io|sample)/")
add_library(pointvis_fuzz_library STATIC ${pointvis_sources})
target_include_directories(pointvis_fuzz_library
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${pointvis_source_dir})
target_compile_features(pointvis_fuzz_library PUBLIC cxx_std_20)
target_link_libraries(pointvis_fuzz_library PUBLIC ${pointvis_links})
target_compile_options(pointvis_fuzz_library PRIVATE -fsanitize=fuzzer-no-link ${POINTVIS_FUZZ_SANITIZERS})
target_link_options(pointvis_fuzz_library INTERFACE -fsanitize=address,undefined)

file(GLOB POINTVIS_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(source IN LISTS POINTVIS_FUZZ_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(pointvis_${name} ${source})
  target_compile_options(pointvis_${name} PRIVATE -fsanitize=fuzzer ${POINTVIS_FUZZ_SANITIZERS})
  target_link_options(pointvis_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  # Some targets drive internal entry points (src/io/*.h) that the public headers do not show.
  target_include_directories(pointvis_${name} PRIVATE ${pointvis_source_dir})
  target_link_libraries(pointvis_${name} PRIVATE pointvis_fuzz_library pointvis_warnings nlohmann_json::nlohmann_json)
endforeach()
