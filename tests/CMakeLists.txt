find_package(GTest REQUIRED)
include(GoogleTest)

# Where tests find third-party data and the project's own scene files.
set(FACEWARP_TEST_DEFINITIONS
  FACEWARP_DATA_DIR="${FACEWARP_DATA_DIR}"
  FACEWARP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FACEWARP_BINARY="$<TARGET_FILE:facewarp>")

add_executable(geometry_tests
  geometry/mesh_io_test.cpp
  geometry/symmetry_test.cpp
  geometry/template_fit_test.cpp
  geometry/marker_matching_test.cpp
  geometry/region_fade_test.cpp
  geometry/bvh_test.cpp
  geometry/projection_test.cpp
  geometry/control_topology_test.cpp
  geometry/control_surface_test.cpp
  geometry/procedural_head_test.cpp
  geometry/take_formats_test.cpp
  geometry/trc_test.cpp
  geometry/c3d_test.cpp
  geometry/mocap_csv_test.cpp
  geometry/gap_fill_test.cpp
  geometry/head_stabilisation_test.cpp
  geometry/retarget_test.cpp
  geometry/rbf_deformer_test.cpp
  geometry/shell_deformer_test.cpp
  geometry/medial_surface_test.cpp
  geometry/strain_test.cpp
  geometry/photometric_stereo_test.cpp
  geometry/wrinkle_model_test.cpp
  geometry/mesh_setup_test.cpp
  geometry/openings_test.cpp
  geometry/piece_motions_test.cpp
  geometry/example_shapes_test.cpp
  geometry/parallel_test.cpp
)
target_link_libraries(geometry_tests PRIVATE facewarp_geometry nlohmann_json::nlohmann_json Eigen3::Eigen GTest::gtest_main)
target_compile_definitions(geometry_tests PRIVATE ${FACEWARP_TEST_DEFINITIONS})
target_include_directories(geometry_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facewarp_warnings(geometry_tests)
gtest_discover_tests(geometry_tests DISCOVERY_TIMEOUT 60)

add_executable(app_tests
  app/scene_test.cpp
  app/scene_topology_test.cpp
  app/cli_test.cpp
  app/real_data_test.cpp
  app/deformation_test.cpp
  app/mouth_interior_test.cpp
  app/deformer_choice_test.cpp
  app/bake_test.cpp
  app/commands_test.cpp
  app/studio_setup_test.cpp
  app/unprepared_head_test.cpp
  app/mocap_scene_test.cpp
  app/jawmocap_test.cpp
  app/mocap_cli_test.cpp
  app/live_stream_test.cpp
  app/farm_test.cpp
  app/wrinkles_test.cpp
  app/example_shapes_test.cpp
  app/photometric_real_data_test.cpp
)
target_link_libraries(app_tests PRIVATE facewarp_app PkgConfig::LIBLO fmt::fmt nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(app_tests PRIVATE ${FACEWARP_TEST_DEFINITIONS})
target_include_directories(app_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facewarp_warnings(app_tests)
add_dependencies(app_tests facewarp)
gtest_discover_tests(app_tests DISCOVERY_TIMEOUT 60)

# Other applications read what a bake writes: Blender, the Khronos glTF validator (installed by
# tools/setup.sh under the build folder's node/), tinygltf, and a USD text reader of the tests' own.
add_executable(consumer_tests
  app/blender_import_test.cpp
  app/gltf_export_test.cpp
  app/usda_reader.cpp
  app/usda_test.cpp
)
target_link_libraries(consumer_tests PRIVATE facewarp_app TinyGLTF::TinyGLTF fmt::fmt nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(consumer_tests PRIVATE ${FACEWARP_TEST_DEFINITIONS}
  FACEWARP_NODE_MODULES="${PROJECT_BINARY_DIR}/node/node_modules")
target_include_directories(consumer_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facewarp_warnings(consumer_tests)
gtest_discover_tests(consumer_tests DISCOVERY_TIMEOUT 60)

add_executable(gpu_tests
  gpu/gpu_deformer_test.cpp
  gpu/gpu_shell_test.cpp
  gpu/gpu_examples_test.cpp
  gpu/render_test.cpp
  gpu/render_cli_test.cpp
  gpu/wrinkle_gpu_test.cpp
  gpu/wrinkle_cli_test.cpp
)
target_link_libraries(gpu_tests PRIVATE facewarp_scene_gpu opencv::core opencv::imgcodecs fmt::fmt GTest::gtest_main)
target_compile_definitions(gpu_tests PRIVATE ${FACEWARP_TEST_DEFINITIONS})
target_include_directories(gpu_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facewarp_warnings(gpu_tests)
add_dependencies(gpu_tests facewarp)
gtest_discover_tests(gpu_tests DISCOVERY_TIMEOUT 60)

add_executable(ui_tests
  ui/studio_test.cpp
  ui/new_face_test.cpp
  ui/unprepared_head_window_test.cpp
  ui/live_window_test.cpp
)
target_link_libraries(ui_tests PRIVATE facewarp_app opencv::core opencv::imgproc opencv::imgcodecs nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(ui_tests PRIVATE ${FACEWARP_TEST_DEFINITIONS})
target_include_directories(ui_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facewarp_warnings(ui_tests)
add_dependencies(ui_tests facewarp)
gtest_discover_tests(ui_tests DISCOVERY_TIMEOUT 60)

# The dependency rule between folders (tests/dependency_rule.cmake), on the tree and on a tree that breaks it.
add_test(NAME DependencyRule.TheTreeKeepsIt
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule.cmake)
add_test(NAME DependencyRule.AnIncludeThatReachesUpFails
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule.cmake)
set_tests_properties(DependencyRule.AnIncludeThatReachesUpFails PROPERTIES WILL_FAIL TRUE)
add_test(NAME DependencyRule.TheFailureNamesEachInclude
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/dependency_rule.cmake)
set_tests_properties(DependencyRule.TheFailureNamesEachInclude PROPERTIES
  PASS_REGULAR_EXPRESSION "geometry/reaches_up.h:3: geometry/ includes ui/.*ui/reaches_up.cpp:3: ui/ includes cli/")
