# Debian's libimgui-dev: a static library with the GLFW and OpenGL 3 backends, using libstb.
find_library(IMGUI_LIBRARY imgui REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui REQUIRED)

add_library(facewarp_ui
  studio.cpp
  studio_actions.cpp
  key_taps.cpp
  viewport.cpp
  menus.cpp
  domain_view.cpp
  panel_setup.cpp
  panel_markers.cpp
  panel_boundaries.cpp
  panel_topology.cpp
  panel_surface.cpp
  panel_binding.cpp
  panel_pieces.cpp
  panel_animation.cpp
)
target_include_directories(facewarp_ui PRIVATE ${IMGUI_INCLUDE_DIR})
target_compile_definitions(facewarp_ui PRIVATE FACEWARP_DEFAULT_SCENE="${PROJECT_SOURCE_DIR}/scenes/default.json")
target_link_libraries(facewarp_ui
  PUBLIC facewarp_scene_gpu
  PRIVATE ${IMGUI_LIBRARY} ${STB_LIBRARY} glfw ${CMAKE_DL_LIBS} opencv::core opencv::imgproc opencv::imgcodecs fmt::fmt
          nlohmann_json::nlohmann_json)
facewarp_warnings(facewarp_ui)
