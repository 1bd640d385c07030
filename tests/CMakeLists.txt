find_package(GTest REQUIRED)
include(GoogleTest)

# Where tests find third-party data and the project's own scene files.
set(FACEWARP_TEST_DEFINITIONS
  FACEWARP_DATA_DIR="${FACEWARP_DATA_DIR}"
  FACEWARP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FACEWARP_BINARY="$<TARGET_FILE:facewarp>")

add_executable(geometry_tests
  geometry/mesh_io_test.cpp
  geometry/bvh_test.cpp
  geometry/projection_test.cpp
  geometry/control_topology_test.cpp
  geometry/control_surface_test.cpp
  geometry/procedural_head_test.cpp
  geometry/trc_test.cpp
  geometry/c3d_test.cpp
  geometry/rbf_deformer_test.cpp
  geometry/medial_surface_test.cpp
)
target_link_libraries(geometry_tests PRIVATE facewarp_geometry GTest::gtest_main)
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
  app/bake_test.cpp
)
target_link_libraries(app_tests PRIVATE facewarp_app GTest::gtest_main)
target_compile_definitions(app_tests PRIVATE ${FACEWARP_TEST_DEFINITIONS})
target_include_directories(app_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facewarp_warnings(app_tests)
add_dependencies(app_tests facewarp)
gtest_discover_tests(app_tests DISCOVERY_TIMEOUT 60)
