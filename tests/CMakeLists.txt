find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE POINTVIS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(pointvis_tests ${POINTVIS_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)
target_include_directories(pointvis_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pointvis_tests PRIVATE pointvis::pointvis pointvis::viewer pointvis_warnings GTest::gtest_main
  nlohmann_json::nlohmann_json)
# Data paths come from CMake, never from the working directory (STYLE.md habit 7).
target_compile_definitions(pointvis_tests PRIVATE
  POINTVIS_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  POINTVIS_TEST_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus"
  POINTVIS_CLI_PATH="$<$<TARGET_EXISTS:pointvis_cli>:$<TARGET_FILE:pointvis_cli>>")
if(TARGET pointvis_cli)
  add_dependencies(pointvis_tests pointvis_cli)
endif()
gtest_discover_tests(pointvis_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The viewer in a real browser (tests/viewer/browser): Debian's chromium driven by puppeteer-core,
# both installed by scripts/install-deps.sh. Exit 77 (a skip, with the reason printed) only where
# chromium cannot start.
find_program(POINTVIS_NODE node)
if(POINTVIS_NODE AND TARGET pointvis_cli)
  add_test(NAME viewer_browser
    COMMAND ${POINTVIS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/browser/viewer_browser_test.mjs
            --pointvis $<TARGET_FILE:pointvis_cli> --data ${PROJECT_SOURCE_DIR}/data)
  set_tests_properties(viewer_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
else()
  message(WARNING "node not found: the viewer's browser test (tests/viewer/browser) is not registered; "
                  "scripts/install-deps.sh installs nodejs")
endif()
