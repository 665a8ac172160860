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

# The socket loop is a module of its own, loaded only when a server starts (http_backend.h: linking
# libcpp-httplib, with its OpenSSL, cost every command ~7 ms of start-up). It goes to
# <build>/<libdir>/pointvis, as installed to <prefix>/<libdir>/pointvis, and the programs find it
# at the same path relative to their own folder (<build>/cli, <build>/tests; <prefix>/bin).
add_library(pointvis_http MODULE http_backend_httplib.cpp)
target_include_directories(pointvis_http PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pointvis_http PRIVATE PkgConfig::CPP_HTTPLIB)
set_target_properties(pointvis_http PROPERTIES PREFIX lib OUTPUT_NAME pointvis_http
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY "$<1:${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/pointvis>")
pointvis_use_build_flags(pointvis_http)
file(RELATIVE_PATH http_module_from_bin "/root/${CMAKE_INSTALL_BINDIR}"
  "/root/${CMAKE_INSTALL_LIBDIR}/pointvis/libpointvis_http${CMAKE_SHARED_MODULE_SUFFIX}")

add_library(pointvis_viewer STATIC ${sources} http_backend_load.cpp ${assets_cpp})
add_library(pointvis::viewer ALIAS pointvis_viewer)
# The library's internal headers (src/core: name tables), as the MPI driver's.
target_include_directories(pointvis_viewer PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(pointvis_viewer PRIVATE POINTVIS_HTTP_MODULE="${http_module_from_bin}")
target_link_libraries(pointvis_viewer
  PUBLIC pointvis::pointvis
  PRIVATE nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# Whatever links the viewer runs its server: the module is built with it.
add_dependencies(pointvis_viewer pointvis_http)
pointvis_use_build_flags(pointvis_viewer)
if(POINTVIS_INSTALL AND POINTVIS_BUILD_CLI)
  install(TARGETS pointvis_http LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/pointvis COMPONENT runtime)
endif()
