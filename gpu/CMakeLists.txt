find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_package(glfw3 REQUIRED)

# Shader sources are files under shaders/, embedded into the library when they change.
file(GLOB shader_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl
     ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.vert ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.frag)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/shader_sources.cpp)
string(REPLACE ";" "|" shader_list "${shader_files}")
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} "-DSOURCES=${shader_list}" -DOUTPUT=${embedded} -P
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${shader_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders"
  VERBATIM)

add_library(facewarp_gpu
  gl_context.cpp
  shader.cpp
  gpu_deformer.cpp
  renderer.cpp
  gpu_timer.cpp
  ${embedded}
)
target_include_directories(facewarp_gpu PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facewarp_gpu PUBLIC facewarp_geometry PRIVATE PkgConfig::EPOXY glfw fmt::fmt)
facewarp_warnings(facewarp_gpu)
