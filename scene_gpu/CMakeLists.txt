# The room between the scene pipeline (app/) and the screen (gpu/): a scene's GPU deformer, renderer,
# textures and overlays, for the command line (cli/) and the studio (ui/).
add_library(facewarp_scene_gpu
  gpu_scene.cpp
)
target_link_libraries(facewarp_scene_gpu
  PUBLIC facewarp_app facewarp_gpu
  PRIVATE opencv::core opencv::imgproc opencv::imgcodecs fmt::fmt)
facewarp_warnings(facewarp_scene_gpu)
