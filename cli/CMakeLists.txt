# The `pointvis` command-line tool: one file per subcommand plus the shared argument helpers.
find_package(CLI11 REQUIRED)
set(sources
  main.cpp common.cpp progress.cpp
  bench_command.cpp colorize_command.cpp eval_command.cpp figures_command.cpp normals_command.cpp
  render_command.cpp sample_command.cpp view_command.cpp visible_command.cpp
  visible_stream_command.cpp
)
add_executable(pointvis_cli ${sources})
# $<1:...> keeps multi-config generators from adding a per-configuration folder: the binary is
# always <build>/cli/pointvis, beside <build>/share (below).
set_target_properties(pointvis_cli PROPERTIES OUTPUT_NAME pointvis
  RUNTIME_OUTPUT_DIRECTORY "$<1:${CMAKE_CURRENT_BINARY_DIR}>")
target_link_libraries(pointvis_cli PRIVATE pointvis::pointvis pointvis::viewer CLI11::CLI11
  nlohmann_json::nlohmann_json)
pointvis_use_build_flags(pointvis_cli)
# Where an install rewrites the RUNPATH, CMake links the build tree's binary with one that ends in
# an empty entry (room for the install's), and the dynamic loader reads an empty entry as the
# current folder: build/cli/pointvis run in a folder holding someone else's libtbb.so.12 loaded it
# (test OutputSafetyCli.NoLibraryIsLoadedFromTheCurrentFolder). So the build tree's binary is
# linked with the install's RUNPATH, none: it finds its libraries (OpenMPI's among them, through
# Debian's links) where the installed one does. A shared libpointvis needs the build tree's path
# to it, so that build keeps CMake's.
if(NOT BUILD_SHARED_LIBS)
  set_target_properties(pointvis_cli PROPERTIES BUILD_WITH_INSTALL_RPATH ON)
endif()
target_compile_definitions(pointvis_cli PRIVATE POINTVIS_VERSION="${PROJECT_VERSION}")
if(POINTVIS_MPI)
  # `mpirun -n R pointvis visible ... --stream` (cli/visible_stream_command.cpp).
  target_link_libraries(pointvis_cli PRIVATE pointvis::mpi)
  target_compile_definitions(pointvis_cli PRIVATE POINTVIS_HAVE_MPI=1)
endif()

# The data the CLI reads by default (the bundled models of `figures` and `bench`) with their
# credits. The CLI looks for them beside its binary, in ../share/pointvis/data: the build tree gets
# a copy there, and the install puts the same files at <prefix>/share/pointvis/data, so the built
# and the installed binary find the same files and no build-machine path is compiled in.
set(POINTVIS_CLI_DATA dragon_res2.ply spot.ply README.md)
set(data_dir ${PROJECT_BINARY_DIR}/share/pointvis/data)
set(data_copies)
foreach(file IN LISTS POINTVIS_CLI_DATA)
  add_custom_command(OUTPUT ${data_dir}/${file}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${PROJECT_SOURCE_DIR}/data/${file} ${data_dir}/${file}
    DEPENDS ${PROJECT_SOURCE_DIR}/data/${file} VERBATIM)
  list(APPEND data_copies ${data_dir}/${file})
endforeach()
add_custom_target(pointvis_cli_data DEPENDS ${data_copies})
add_dependencies(pointvis_cli pointvis_cli_data)

if(POINTVIS_INSTALL)
  install(TARGETS pointvis_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  list(TRANSFORM POINTVIS_CLI_DATA PREPEND ${PROJECT_SOURCE_DIR}/data/)
  install(FILES ${POINTVIS_CLI_DATA} DESTINATION ${CMAKE_INSTALL_DATADIR}/pointvis/data COMPONENT runtime)
endif()
