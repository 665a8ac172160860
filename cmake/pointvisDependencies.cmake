# The packages the pointvis library links. A static libpointvis.a carries none of them, so whoever
# links it needs them too: the build includes this file, and the installed pointvis-config.cmake
# includes the same file (installed beside it) so that `find_package(pointvis)` finds them again.
# Only what reaches the link line belongs here; header-only packages used inside the library
# (nlohmann_json, nanoflann, Eigen) are found in src/CMakeLists.txt and never reach a consumer.
#
# pointvis_find_dependency: find_package(... REQUIRED) in the build; the installed config defines
# it as find_dependency(), which passes on the caller's QUIET/REQUIRED and fails its find_package
# with the name of what is missing (and sets _pointvis_from_package_config).
if(NOT COMMAND pointvis_find_dependency)
  macro(pointvis_find_dependency)
    find_package(${ARGN} REQUIRED)
  endmacro()
endif()

pointvis_find_dependency(Threads)
# oneTBB: the per-view passes (src/visibility/parallel_for.h).
pointvis_find_dependency(TBB)
# PCD DATA binary_compressed (src/io/pcd_read.cpp): LZF, from Debian's liblzf-dev.
pointvis_find_dependency(liblzf)
# OBJ meshes (src/io/obj_read.cpp).
pointvis_find_dependency(tinyobjloader)
# Ray-cast ground truth (src/eval/ray_cast.cpp): Embree 3. Its config names its target plain
# `embree`; pointvis links it as pointvis::embree, so a typo fails at configure time instead of
# turning into `-lembree` on the link line.
pointvis_find_dependency(embree 3)
if(NOT TARGET pointvis::embree)
  add_library(pointvis::embree INTERFACE IMPORTED)
  set_target_properties(pointvis::embree PROPERTIES INTERFACE_LINK_LIBRARIES embree)
endif()

# stb_image / stb_image_write (src/render/image_io.cpp): Debian's libstb-dev ships the headers in
# include/stb and the implementations in libstb.so, with no CMake config of its own.
if(NOT TARGET pointvis::stb)
  find_path(POINTVIS_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb
    DOC "Folder holding stb_image.h (Debian: /usr/include/stb, package libstb-dev)")
  find_library(POINTVIS_STB_LIBRARY NAMES stb DOC "libstb (Debian: package libstb-dev)")
  if(NOT POINTVIS_STB_INCLUDE_DIR OR NOT POINTVIS_STB_LIBRARY)
    set(_pointvis_stb_missing "stb (stb_image.h and libstb) not found: install libstb-dev or set "
      "POINTVIS_STB_INCLUDE_DIR and POINTVIS_STB_LIBRARY")
    if(_pointvis_from_package_config)  # fail find_package(pointvis) with the reason
      set(${CMAKE_FIND_PACKAGE_NAME}_NOT_FOUND_MESSAGE "${_pointvis_stb_missing}")
      set(${CMAKE_FIND_PACKAGE_NAME}_FOUND FALSE)
      return()
    endif()
    message(FATAL_ERROR ${_pointvis_stb_missing})
  endif()
  add_library(pointvis::stb UNKNOWN IMPORTED)
  set_target_properties(pointvis::stb PROPERTIES
    IMPORTED_LOCATION "${POINTVIS_STB_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${POINTVIS_STB_INCLUDE_DIR}")
endif()
