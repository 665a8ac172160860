# One algorithm per file, grouped by pipeline stage; new files are picked up by the glob.
file(GLOB_RECURSE POINTVIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# src/mpi/ is the separate library pointvis_mpi below (only with POINTVIS_MPI).
list(FILTER POINTVIS_SOURCES EXCLUDE REGEX "/src/mpi/")

add_library(pointvis ${POINTVIS_SOURCES})
add_library(pointvis::pointvis ALIAS pointvis)
target_include_directories(pointvis
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(pointvis PUBLIC cxx_std_20)
set_target_properties(pointvis PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(pointvis
  PRIVATE pointvis_warnings nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader PkgConfig::STB
  PUBLIC pointvis_sanitizers Threads::Threads)
# Normal estimation (src/normals): KD-tree and 3x3 eigen solver, both header-only, private.
find_package(nanoflann REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(pointvis PRIVATE nanoflann::nanoflann Eigen3::Eigen)
# Ray-cast ground truth (src/eval): Embree 3 from Debian's libembree-dev, private.
find_package(embree 3 REQUIRED)
target_link_libraries(pointvis PRIVATE embree)
# Threads for the per-view passes (src/visibility/parallel_for.h): oneTBB, private.
find_package(TBB REQUIRED)
target_link_libraries(pointvis PRIVATE TBB::tbb)

# The MPI driver: its own library, so that pointvis itself never needs MPI.
if(POINTVIS_MPI)
  file(GLOB POINTVIS_MPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
  add_library(pointvis_mpi ${POINTVIS_MPI_SOURCES})
  add_library(pointvis::mpi ALIAS pointvis_mpi)
  target_include_directories(pointvis_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(pointvis_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(pointvis_mpi PUBLIC pointvis MPI::MPI_CXX PRIVATE pointvis_warnings)
endif()
