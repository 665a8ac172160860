# `cmake --install`: the library, its public headers and a package config, so that another project
# does `find_package(pointvis 0.1 REQUIRED)` and links `pointvis::pointvis`; the CLI and its data
# are installed by cli/CMakeLists.txt. The Debian packages of both: PointvisPackaging.cmake.
#   runtime component:     bin/pointvis, share/pointvis/data/  (and lib/libpointvis.so.* if shared)
#   development component: include/pointvis/, lib/libpointvis.a (or the .so link),
#                          lib/cmake/pointvis/
include(CMakePackageConfigHelpers)
set(POINTVIS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pointvis)

install(TARGETS pointvis EXPORT pointvisTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT development)
# The headers of include/pointvis (the private ones live in src/), except viewer.h: the viewer
# library (src/viewer, cpp-httplib) is built into the CLI and not installed.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/pointvis DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  COMPONENT development FILES_MATCHING PATTERN "*.h" PATTERN "viewer.h" EXCLUDE)
install(EXPORT pointvisTargets NAMESPACE pointvis:: FILE pointvis-targets.cmake
  DESTINATION ${POINTVIS_CMAKE_DIR} COMPONENT development)

# A static library needs its link dependencies found again by the consumer; a shared one carries
# them itself.
get_target_property(POINTVIS_LIBRARY_TYPE pointvis TYPE)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/pointvis-config.cmake.in
  ${PROJECT_BINARY_DIR}/pointvis-config.cmake INSTALL_DESTINATION ${POINTVIS_CMAKE_DIR})
# 0.x: a minor version may break the API, so 0.1 accepts 0.1.* only.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pointvis-config-version.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pointvis-config.cmake ${PROJECT_BINARY_DIR}/pointvis-config-version.cmake
  ${CMAKE_CURRENT_LIST_DIR}/pointvisDependencies.cmake
  DESTINATION ${POINTVIS_CMAKE_DIR} COMPONENT development)
