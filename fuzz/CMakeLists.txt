# libFuzzer targets (POINTVIS_BUILD_FUZZ=ON, clang only), one per parser: every
# fuzz/<name>_fuzz.cpp becomes the executable pointvis_<name>_fuzz. In such a build the library
# itself carries the coverage instrumentation and the sanitizers, so the fuzzers are guided by, and
# check, the parser code rather than only their own file. Use a build folder of its own.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POINTVIS_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(POINTVIS_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
target_compile_options(pointvis PRIVATE -fsanitize=fuzzer-no-link ${POINTVIS_FUZZ_SANITIZERS})
target_link_options(pointvis INTERFACE -fsanitize=address,undefined)

file(GLOB POINTVIS_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(source IN LISTS POINTVIS_FUZZ_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(pointvis_${name} ${source})
  target_compile_options(pointvis_${name} PRIVATE -fsanitize=fuzzer ${POINTVIS_FUZZ_SANITIZERS})
  target_link_options(pointvis_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(pointvis_${name} PRIVATE pointvis::pointvis pointvis_warnings)
endforeach()
