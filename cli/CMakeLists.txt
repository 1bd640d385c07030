# The facewarp executable, and the commands that put a scene on the GPU (scene_gpu/) without any user
# interface: render and wrinkles compare.
add_library(facewarp_cli
  render_command.cpp
  wrinkle_compare.cpp
)
target_link_libraries(facewarp_cli
  PUBLIC facewarp_scene_gpu
  PRIVATE opencv::core opencv::imgproc opencv::imgcodecs fmt::fmt nlohmann_json::nlohmann_json)
facewarp_warnings(facewarp_cli)

add_executable(facewarp main.cpp)
target_link_libraries(facewarp PRIVATE facewarp_cli facewarp_ui)
target_compile_definitions(facewarp PRIVATE FACEWARP_DEFAULT_SCENE="${PROJECT_SOURCE_DIR}/scenes/default.json")
facewarp_warnings(facewarp)
set_target_properties(facewarp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
