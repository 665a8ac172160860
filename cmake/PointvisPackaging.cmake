# Debian packages: `cpack -G DEB` in the build folder writes pointvis_<version>_<arch>.deb (the CLI
# and its data; Depends computed by dpkg-shlibdeps from the binary) and
# libpointvis-dev_<version>_<arch>.deb (headers, library, CMake config; Depends on the -dev
# packages the config finds again).
set(CPACK_PACKAGE_NAME pointvis)
set(CPACK_PACKAGE_VENDOR "pointvis")
set(CPACK_PACKAGE_CONTACT "pointvis maintainers")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime development)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME pointvis)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
# Each description's first line is the package's synopsis (no CPACK_PACKAGE_DESCRIPTION_SUMMARY,
# which CPack would put in front of both).
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION "which points of a point cloud a camera sees (command-line tool)
The pointvis tool decides which points of a point cloud a camera sees and renders raw point
clouds with correct occlusion (visible, render, sample, eval, colorize, figures, bench), with the
bundled models its figures and bench subcommands draw.")
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_NAME libpointvis-dev)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEVELOPMENT_DESCRIPTION "which points of a point cloud a camera sees (C++ library)
Headers, the static library and the CMake package config of pointvis: find_package(pointvis)
and link pointvis::pointvis.")
if(POINTVIS_LIBRARY_TYPE STREQUAL "STATIC_LIBRARY")
  # What pointvis-config.cmake finds again (cmake/pointvisDependencies.cmake).
  set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS
    "libtbb-dev, libembree-dev, libtinyobjloader-dev, libstb-dev")
else()
  set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS "pointvis (= ${PROJECT_VERSION})")
endif()
include(CPack)
