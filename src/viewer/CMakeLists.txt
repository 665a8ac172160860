# The browser viewer (include/pointvis/viewer.h): a library of its own so that the core library
# does not depend on cpp-httplib. The page (viewer/web/) is compiled in by embed_assets.cmake.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

set(sources
  progressive_order.cpp viewer_export.cpp viewer_requests.cpp viewer_scene.cpp viewer_server.cpp
)
# The page's files, in the order they are embedded.
set(assets index.html viewer.css viewer.js)
list(TRANSFORM assets PREPEND ${PROJECT_SOURCE_DIR}/viewer/web/)
string(REPLACE ";" "|" assets_arg "${assets}")
set(assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp)
add_custom_command(OUTPUT ${assets_cpp}
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${assets_arg}" -DOUTPUT=${assets_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${assets} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the viewer page (viewer/web)" VERBATIM)

add_library(pointvis_viewer STATIC ${sources} ${assets_cpp})
add_library(pointvis::viewer ALIAS pointvis_viewer)
# The library's internal headers (src/core: name tables), as the MPI driver's.
target_include_directories(pointvis_viewer PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pointvis_viewer
  PUBLIC pointvis::pointvis
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB)
pointvis_use_build_flags(pointvis_viewer)
