find_package(GTest REQUIRED)
# Many tests run the built CLI end to end; without it they could only skip, and a test that skips
# when what it tests is missing cannot fail.
if(NOT TARGET pointvis_cli)
  message(FATAL_ERROR "POINTVIS_BUILD_TESTS needs POINTVIS_BUILD_CLI=ON (the suite runs the pointvis binary)")
endif()
include(GoogleTest)

# One test file per library source, in the folder of its stage (tests/ mirrors src/); each is
# listed here (scripts/check-sources-listed.sh fails CI on a tracked test file left out, which
# would otherwise never run).
set(sources
  test_support.cpp test_support_test.cpp
  cli/cli_test.cpp cli/georeferenced_cli_test.cpp cli/output_safety_cli_test.cpp cli/progress_cli_test.cpp
  cli/render_color_cli_test.cpp cli/unusable_input_cli_test.cpp cli/visible_batch_cli_test.cpp
  cli/visible_cli_test.cpp cli/sensors_cli_test.cpp cli/visible_stream_cli_test.cpp
  colorize/colorize_test.cpp
  core/camera_test.cpp core/gather_test.cpp core/georeferenced_test.cpp core/huge_array_test.cpp core/huge_pages_test.cpp core/median_test.cpp core/prefault_test.cpp core/radix_sort_test.cpp core/unusable_points_test.cpp
  eval/accuracy_regression_test.cpp eval/bench_clouds_test.cpp eval/error_image_test.cpp
  eval/eval_cli_test.cpp eval/mask_file_test.cpp eval/ray_cast_test.cpp eval/run_eval_test.cpp
  eval/scan_simulation_test.cpp eval/scores_test.cpp eval/views_test.cpp
  io/camera_json_test.cpp io/colmap_test.cpp io/dispatch_test.cpp io/file_io_test.cpp
  io/file_write_test.cpp io/file_write_queue_test.cpp io/las_test.cpp io/obj_test.cpp io/output_paths_test.cpp io/pcd_test.cpp
  io/nerf_transforms_test.cpp io/open3d_camera_test.cpp io/ply_layout_test.cpp io/ply_test.cpp
  io/read_cameras_test.cpp io/sensor_positions_test.cpp io/text_columns_test.cpp io/xyz_test.cpp
  normals/estimate_normals_test.cpp normals/normals_for_visibility_test.cpp normals/orient_toward_sensors_test.cpp
  normals/neighbour_grid_test.cpp normals/normal_field_test.cpp normals/orient_by_views_test.cpp
  normals/propagate_signs_test.cpp
  pipeline/given_cloud_test.cpp pipeline/uneven_spacing_test.cpp pipeline/visible_masks_test.cpp
  render/draw_points_test.cpp render/frame_view_test.cpp render/image_io_test.cpp render/paper_figures_test.cpp
  render/close_holes_test.cpp render/color_by_test.cpp render/color_map_test.cpp render/legend_test.cpp render/mask_preview_test.cpp
  render/screen_scale_test.cpp render/shade_test.cpp
  report/eval_report_test.cpp
  sample/mesh_sample_test.cpp sample/sample_to_ply_test.cpp sample/vertex_normals_test.cpp
  stream/point_stream_test.cpp stream/stream_visible_masks_test.cpp
  visibility/back_points_test.cpp visibility/compute_visibility_test.cpp
  visibility/depth_buffer_test.cpp visibility/fill_gaps_test.cpp visibility/point_spacing_test.cpp
  visibility/splat_depth_test.cpp visibility/surface_rule_test.cpp
  visibility/visible_mask_test.cpp visibility/window_filter_test.cpp
  viewer/progressive_order_test.cpp viewer/viewer_export_test.cpp viewer/viewer_requests_test.cpp
  viewer/viewer_server_test.cpp
)
# tests/mpi run `mpirun ... pointvis`: only in builds with the MPI driver (POINTVIS_MPI).
if(POINTVIS_MPI)
  list(APPEND sources mpi/mpi_stream_cli_test.cpp)
endif()
add_executable(pointvis_tests ${sources})
target_include_directories(pointvis_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(pointvis_tests PRIVATE pointvis::pointvis pointvis::viewer GTest::gtest_main
  nlohmann_json::nlohmann_json)
pointvis_use_build_flags(pointvis_tests)
# Data paths come from CMake, never from the working directory (STYLE.md habit 7).
target_compile_definitions(pointvis_tests PRIVATE
  POINTVIS_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  POINTVIS_TEST_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus"
  POINTVIS_CLI_PATH="$<$<TARGET_EXISTS:pointvis_cli>:$<TARGET_FILE:pointvis_cli>>")
if(POINTVIS_MPI)
  target_compile_definitions(pointvis_tests PRIVATE POINTVIS_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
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

# bench/accuracy/run.py (tests/bench/accuracy_run_test.py): it runs Open3D's HPR through Debian's
# /usr/bin/python3, which scripts/install-deps.sh gives python3-open3d and python3-pytest.
if(TARGET pointvis_cli)
  add_test(NAME accuracy_script
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/bench/accuracy_run_test.py)
  set_tests_properties(accuracy_script PROPERTIES
    ENVIRONMENT "POINTVIS_CLI=$<TARGET_FILE:pointvis_cli>;PYTHONDONTWRITEBYTECODE=1" TIMEOUT 600)
endif()
