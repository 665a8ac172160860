find_package(CLI11 REQUIRED)
file(GLOB POINTVIS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(pointvis_cli ${POINTVIS_CLI_SOURCES})
set_target_properties(pointvis_cli PROPERTIES OUTPUT_NAME pointvis)
target_link_libraries(pointvis_cli PRIVATE pointvis::pointvis pointvis_warnings CLI11::CLI11
  nlohmann_json::nlohmann_json)
# The default data ship inside the repository (data/); the CLI finds them next to its source tree
# or installed beside the binary.
target_compile_definitions(pointvis_cli PRIVATE POINTVIS_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  POINTVIS_VERSION="${PROJECT_VERSION}")
if(POINTVIS_MPI)
  # `mpirun -n R pointvis visible ... --stream` (cli/visible_stream_command.cpp).
  target_link_libraries(pointvis_cli PRIVATE pointvis::mpi)
  target_compile_definitions(pointvis_cli PRIVATE POINTVIS_HAVE_MPI=1)
endif()
