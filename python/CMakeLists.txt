# The Python module `pointvis` (pybind11), built for one interpreter: -DPython3_EXECUTABLE=... when
# given (`pip install .` passes the python pip runs under), else the first python3 on PATH that
# imports numpy (an active virtual environment comes first on PATH). Any interpreter found lacking
# numpy is named.
if(POINTVIS_SANITIZE)
  # An ASan-instrumented extension only loads into a python started with the ASan runtime preloaded.
  message(STATUS "POINTVIS_SANITIZE is on: the Python module is not built")
  return()
endif()

if(NOT DEFINED Python3_EXECUTABLE AND NOT DEFINED Python3_ROOT_DIR AND NOT DEFINED CACHE{_Python3_EXECUTABLE})
  string(REPLACE ":" ";" path_dirs "$ENV{PATH}")
  set(lacking_numpy)
  foreach(dir IN LISTS path_dirs)
    set(candidate "${dir}/python3")
    if(NOT dir OR NOT EXISTS "${candidate}" OR IS_DIRECTORY "${candidate}")
      continue()
    endif()
    execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE no_numpy OUTPUT_QUIET ERROR_QUIET)
    if(no_numpy EQUAL 0)
      set(Python3_EXECUTABLE "${candidate}" CACHE FILEPATH "Python the pointvis module is built for")
      break()
    endif()
    list(APPEND lacking_numpy "${candidate}")
  endforeach()
  if(lacking_numpy)
    list(JOIN lacking_numpy ", " lacking_numpy)
    if(DEFINED Python3_EXECUTABLE)
      message(STATUS "pointvis: ${lacking_numpy} cannot import numpy; the Python module is built for "
        "${Python3_EXECUTABLE}, the next python3 on PATH, which can")
    endif()
  endif()
endif()

find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
set(turn_off "or configure with -DPOINTVIS_BUILD_PYTHON=OFF to build without the Python module")
if(NOT Python3_Interpreter_FOUND)
  message(FATAL_ERROR "pointvis: no Python 3 interpreter found for the Python module: install python3 "
    "(Debian: python3, python3-dev, python3-numpy), ${turn_off}")
endif()
if(NOT Python3_Development.Module_FOUND)
  message(FATAL_ERROR "pointvis: ${Python3_EXECUTABLE} (Python ${Python3_VERSION}) has no C headers to "
    "build a module against: install them (Debian: python3-dev), point CMake at another interpreter "
    "with -DPython3_EXECUTABLE=..., ${turn_off}")
endif()
if(NOT Python3_NumPy_FOUND)
  message(FATAL_ERROR "pointvis: ${Python3_EXECUTABLE} (Python ${Python3_VERSION}) cannot import numpy, "
    "which the Python module needs: install numpy for it (Debian's /usr/bin/python3: python3-numpy), "
    "point CMake at an interpreter that has it with -DPython3_EXECUTABLE=..., ${turn_off}")
endif()

# Found after Python3, so pybind11 uses that interpreter (its FindPython mode).
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "pointvis: pybind11 not found: install it (Debian: pybind11-dev), ${turn_off}")
endif()

# No link-time optimisation: the work is in libpointvis (not LTO-built); LTO of the bindings
# only costs build time.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(pointvis_python pointvis_module.cpp)
set_target_properties(pointvis_python PROPERTIES OUTPUT_NAME pointvis
  LIBRARY_OUTPUT_DIRECTORY "$<1:${CMAKE_CURRENT_BINARY_DIR}>")
target_link_libraries(pointvis_python PRIVATE pointvis::pointvis)
pointvis_use_build_flags(pointvis_python)
target_compile_definitions(pointvis_python PRIVATE POINTVIS_VERSION="${PROJECT_VERSION}")
# Where the built module is, for setup.py (which copies it into the wheel).
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/module_path.txt CONTENT "$<TARGET_FILE:pointvis_python>")

if(POINTVIS_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
