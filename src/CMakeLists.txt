# The library: one algorithm per file, grouped by pipeline stage. Each source is listed here; a new
# file goes into its stage's line (scripts/check-sources-listed.sh fails CI on a tracked .cpp that
# no CMakeLists.txt names).
set(sources
  colorize/colorize.cpp colorize/colorize_colmap.cpp colorize/colorize_views.cpp
  core/camera.cpp core/error.cpp core/huge_array.cpp core/point_cloud.cpp core/prefault.cpp
  eval/bench_clouds.cpp eval/error_image.cpp eval/mask_file.cpp eval/ray_cast.cpp eval/scores.cpp
  eval/views.cpp eval/run_eval.cpp eval/depth_images.cpp eval/fused_scan.cpp eval/lidar_scan.cpp
  eval/scan_case.cpp
  io/camera_json.cpp io/sensor_positions.cpp io/colmap_binary.cpp io/colmap_model.cpp io/colmap_read.cpp io/dispatch.cpp
  io/file_io.cpp io/file_write.cpp io/file_write_queue.cpp io/open_file_limit.cpp io/json_fields.cpp io/las_read.cpp io/las_write.cpp
  io/nerf_transforms.cpp io/obj_read.cpp io/open3d_camera.cpp io/output_paths.cpp io/pcd_read.cpp
  io/pcd_write.cpp io/ply_read.cpp io/ply_write.cpp io/point_stream.cpp io/read_cameras.cpp
  io/read_file.cpp io/streamed_file.cpp io/text_columns.cpp
  io/text_scan.cpp io/write_checks.cpp io/xyz.cpp
  normals/estimate_normals.cpp normals/layer_thickness.cpp normals/normals_for_visibility.cpp normals/orient_by_views.cpp normals/orient_toward_sensors.cpp
  normals/height_field.cpp normals/neighbour_grid.cpp normals/propagate_signs.cpp normals/surface_positions.cpp
  pipeline/given_cloud.cpp pipeline/neighbour_majority.cpp pipeline/render_views.cpp pipeline/uneven_spacing.cpp pipeline/visible_masks.cpp
  render/draw_points.cpp render/frame_view.cpp render/image_io.cpp render/paper_figures.cpp render/render_visibility.cpp
  render/bitmap_font.cpp render/color_by.cpp render/color_map.cpp render/legend.cpp render/mask_preview.cpp
  render/close_holes.cpp render/render_closed_views.cpp render/screen_scale.cpp render/shade.cpp
  report/eval_report.cpp report/figures_report.cpp report/html_escape.cpp report/names.cpp
  sample/mesh_sample.cpp sample/sample_to_ply.cpp sample/vertex_normals.cpp
  stream/stream_mask_files.cpp stream/stream_point_spacing.cpp stream/stream_visible_masks.cpp
  visibility/back_points.cpp visibility/compute_visibility.cpp visibility/depth_buffer.cpp
  visibility/fill_gaps.cpp visibility/pixel_sequences.cpp visibility/point_spacing.cpp
  visibility/project_block.cpp visibility/spatial_order.cpp visibility/splat_depth.cpp visibility/visible_mask.cpp
  visibility/window_filter.cpp
)
list(TRANSFORM sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set_property(GLOBAL PROPERTY POINTVIS_LIBRARY_SOURCES ${sources})

# Defines the library target `name` (extra arguments go to add_library: STATIC, SHARED) from the
# sources above, with their include folders and dependencies. `pointvis` is made here; fuzz/ makes
# an instrumented copy with its own flags rather than changing this one from outside.
# Dependencies are PRIVATE: no public header includes them. For a static library CMake still puts
# the linked ones on a consumer's link line; the installed config finds them again
# (cmake/pointvisDependencies.cmake). The header-only ones are build-tree only.
function(pointvis_add_library name)
  get_property(library_sources GLOBAL PROPERTY POINTVIS_LIBRARY_SOURCES)
  add_library(${name} ${ARGN} ${library_sources})
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_compile_features(${name} PUBLIC cxx_std_20)
  set_target_properties(${name} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(${name} PRIVATE
    Threads::Threads TBB::tbb tinyobjloader::tinyobjloader pointvis::embree pointvis::stb
    liblzf::liblzf
    $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:nanoflann::nanoflann>
    $<BUILD_INTERFACE:Eigen3::Eigen>)
  # The block loop of the splat slopes (splat_depth.cpp, splat_slopes) vectorises only when the
  # compiler may run a division or square root whose result a select then drops: no errno from
  # math functions and no trapping floating point (clang's default already). Neither changes a
  # value (test SplatSlope.BlockLanesMatchTheScalarSlopeBitForBit, and the fast path's masks are
  # compared with compute_visibility's entry by entry).
  set_source_files_properties(${CMAKE_CURRENT_FUNCTION_LIST_DIR}/visibility/splat_depth.cpp
    TARGET_DIRECTORY ${name}
    PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno;-fno-trapping-math>")
endfunction()

pointvis_add_library(pointvis)
add_library(pointvis::pointvis ALIAS pointvis)
pointvis_use_build_flags(pointvis)
# Static by default; with BUILD_SHARED_LIBS=ON libpointvis.so.0.1 (SONAME): in 0.x a minor version
# may break the ABI, so the SONAME carries it.
set_target_properties(pointvis PROPERTIES VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

# The MPI driver (src/mpi): a library of its own, so that pointvis itself never needs MPI.
if(POINTVIS_MPI)
  add_library(pointvis_mpi mpi/mpi_stream.cpp)
  add_library(pointvis::mpi ALIAS pointvis_mpi)
  target_include_directories(pointvis_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(pointvis_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(pointvis_mpi PUBLIC pointvis MPI::MPI_CXX)
  pointvis_use_build_flags(pointvis_mpi)
endif()

# The browser viewer behind `pointvis view`: a library of its own (cpp-httplib), built for the CLI
# and its tests only, so that the core library and a parent project need no HTTP server.
if(POINTVIS_BUILD_CLI OR POINTVIS_BUILD_TESTS)
  add_subdirectory(viewer)
endif()
