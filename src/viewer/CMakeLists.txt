# The browser viewer (include/pointvis/viewer.h): a library of its own so that the core library
# does not depend on cpp-httplib. The page (viewer/web/) is compiled in by embed_assets.cmake.
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

file(GLOB POINTVIS_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB POINTVIS_VIEWER_ASSETS CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/viewer/web/*.html ${PROJECT_SOURCE_DIR}/viewer/web/*.js ${PROJECT_SOURCE_DIR}/viewer/web/*.css)
list(SORT POINTVIS_VIEWER_ASSETS)
string(REPLACE ";" "|" assets_arg "${POINTVIS_VIEWER_ASSETS}")
set(assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp)
add_custom_command(OUTPUT ${assets_cpp}
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${assets_arg}" -DOUTPUT=${assets_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${POINTVIS_VIEWER_ASSETS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the viewer page (viewer/web)" VERBATIM)

add_library(pointvis_viewer ${POINTVIS_VIEWER_SOURCES} ${assets_cpp})
add_library(pointvis::viewer ALIAS pointvis_viewer)
target_link_libraries(pointvis_viewer
  PUBLIC pointvis::pointvis
  PRIVATE pointvis_warnings nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB)
