# A separate project that uses pointvis as a user's would, either installed:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<pointvis install prefix>
# or as a subproject from its source tree (then only the library is built, none of pointvis's
# tests, CLI, benchmarks or Python module):
#   cmake -S examples/consumer -B build-consumer -DPOINTVIS_SOURCE_DIR=<pointvis clone>
# then: cmake --build build-consumer && build-consumer/two_planes
# CI (scripts/test.sh) runs the first against a fresh install in a temporary prefix, and configures
# the second to check that pointvis's warning and sanitizer flags stay out of this project.
cmake_minimum_required(VERSION 3.25)
project(pointvis_consumer LANGUAGES CXX)

set(POINTVIS_SOURCE_DIR "" CACHE PATH "A pointvis source tree to build as a subproject (empty: find an installed pointvis)")
if(POINTVIS_SOURCE_DIR)
  add_subdirectory(${POINTVIS_SOURCE_DIR} pointvis)
else()
  find_package(pointvis 0.1 REQUIRED)
endif()

add_executable(two_planes two_planes.cpp)
target_link_libraries(two_planes PRIVATE pointvis::pointvis)
