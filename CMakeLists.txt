cmake_minimum_required(VERSION 3.25)
# The one place the version is written: the library, the CLI's --version, the Python module's
# __version__ (setup.py reads it from this line), the package config and the Debian package.
project(pointvis VERSION 0.1.0 LANGUAGES CXX C)

# As a subproject (add_subdirectory, FetchContent) pointvis builds only its library and leaves the
# parent's build type, compile database and install rules alone.
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

option(POINTVIS_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(POINTVIS_BUILD_CLI "Build the pointvis command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(POINTVIS_BUILD_BENCH "Build the Google Benchmark suite" ${PROJECT_IS_TOP_LEVEL})
option(POINTVIS_BUILD_PYTHON "Build the Python module pointvis (needs pybind11 and a Python with numpy)"
  ${PROJECT_IS_TOP_LEVEL})
option(POINTVIS_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(POINTVIS_INSTALL "Generate the install rules, the package config and the CPack setup"
  ${PROJECT_IS_TOP_LEVEL})
option(POINTVIS_SANITIZE "Build pointvis's own targets with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(POINTVIS_WARNINGS_AS_ERRORS "Treat compiler warnings in pointvis's own targets as errors" OFF)
# BUILD_SHARED_LIBS (CMake's own switch, default OFF) picks a shared libpointvis with SONAME
# libpointvis.so.<major>.<minor>; the default is a static library.

include(GNUInstallDirs)
include(cmake/PointvisOptions.cmake)
# Every package the library itself links, as the installed package config finds them again.
include(cmake/pointvisDependencies.cmake)
# Header-only packages used inside the library (src/, and fuzz/'s copy of it) and by the CLI and
# tests; found here so that every folder sees their targets. They never reach a consumer.
find_package(nlohmann_json 3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_subdirectory(src)
if(POINTVIS_BUILD_CLI)
  add_subdirectory(cli)
endif()
if(POINTVIS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(POINTVIS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(POINTVIS_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
# After enable_testing(): python/ adds the pytest run to ctest.
if(POINTVIS_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(POINTVIS_INSTALL)
  include(cmake/PointvisInstall.cmake)
  include(cmake/PointvisPackaging.cmake)
endif()
