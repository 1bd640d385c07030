add_library(facewarp_app
  json_locations.cpp
  scene.cpp
  markers.cpp
  scene_topology.cpp
  take_matching.cpp
  name_table.cpp
  scene_surface.cpp
  scene_binding.cpp
  scene_animation.cpp
  scene_bake.cpp
  bake_setup.cpp
  mesh_caches.cpp
  gltf_export.cpp
  scene_deformer.cpp
  scene_pieces.cpp
  scene_examples.cpp
  pipeline.cpp
  topology_picture.cpp
  mesh_picture.cpp
  default_scene.cpp
  command_arguments.cpp
  commands.cpp
  studio_session.cpp
  cli_support.cpp
  cli.cpp
  cli_mocap.cpp
  image_files.cpp
  scene_wrinkles.cpp
  cli_wrinkles.cpp
  live_stream.cpp
  cli_live.cpp
)
target_link_libraries(facewarp_app
  PUBLIC facewarp_geometry
  PRIVATE TinyGLTF::TinyGLTF PkgConfig::LIBLO Eigen3::Eigen nlohmann_json::nlohmann_json CLI11::CLI11 opencv::core opencv::imgproc opencv::imgcodecs)
target_include_directories(facewarp_app PRIVATE "${PROJECT_BINARY_DIR}/generated")  # app/version.h
facewarp_warnings(facewarp_app)
