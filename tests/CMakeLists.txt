find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE POINTVIS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# tests/mpi/ run `mpirun ... pointvis`: only in builds with the MPI driver (POINTVIS_MPI).
if(NOT POINTVIS_MPI)
  list(FILTER POINTVIS_TEST_SOURCES EXCLUDE REGEX "/tests/mpi/")
endif()
add_executable(pointvis_tests ${POINTVIS_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)
target_include_directories(pointvis_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pointvis_tests PRIVATE pointvis::pointvis pointvis_warnings GTest::gtest_main
  nlohmann_json::nlohmann_json)
# Data paths come from CMake, never from the working directory (STYLE.md habit 7).
target_compile_definitions(pointvis_tests PRIVATE
  POINTVIS_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  POINTVIS_TEST_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus"
  POINTVIS_CLI_PATH="$<$<TARGET_EXISTS:pointvis_cli>:$<TARGET_FILE:pointvis_cli>>")
if(POINTVIS_MPI)
  target_compile_definitions(pointvis_tests PRIVATE POINTVIS_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
if(TARGET pointvis_cli)
  add_dependencies(pointvis_tests pointvis_cli)
endif()
gtest_discover_tests(pointvis_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
