# The Python module `pointvis` (pybind11 from Debian), built against Debian's /usr/bin/python3,
# the interpreter that has numpy and pytest; a pyenv or venv python earlier on PATH is not used.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the pointvis module is built for")
set(PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE FILEPATH "Python the pointvis module is built for (pybind11's name)")

find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: the Python module is not built (apt install pybind11-dev)")
  return()
endif()
if(POINTVIS_SANITIZE)
  # An ASan-instrumented extension only loads into a python started with the ASan runtime preloaded.
  message(STATUS "POINTVIS_SANITIZE is on: the Python module is not built")
  return()
endif()

pybind11_add_module(pointvis_python pointvis_module.cpp)
set_target_properties(pointvis_python PROPERTIES OUTPUT_NAME pointvis
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(pointvis_python PRIVATE pointvis::pointvis pointvis_warnings)
target_compile_definitions(pointvis_python PRIVATE POINTVIS_VERSION="${PROJECT_VERSION}")

if(POINTVIS_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
