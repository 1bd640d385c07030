# The dependency rule between the project's folders (docs/DESIGN.md): a folder includes only itself and
# the folders below it. Run as `cmake -DSOURCE=DIR -P dependency_rule.cmake`; fails naming each include
# that reaches up (file:line, the folder it reaches).
#
#   cli/        the facewarp executable: every command, the studio's too
#   ui/         the studio (Dear ImGui)
#   scene_gpu/  a scene's pipeline on the GPU (deformer, renderer, textures, overlays)
#   app/  gpu/  the scene and its pipeline; OpenGL on plain buffers (neither includes the other)
#   geometry/   the algorithms on plain data
cmake_minimum_required(VERSION 3.16)
if(NOT SOURCE)
  message(FATAL_ERROR "dependency_rule.cmake: pass -DSOURCE=<the source tree>")
endif()

set(below_geometry "geometry")
set(below_app "app;geometry")
set(below_gpu "gpu;geometry")
set(below_scene_gpu "scene_gpu;app;gpu;geometry")
set(below_ui "ui;scene_gpu;app;gpu;geometry")
set(below_cli "cli;ui;scene_gpu;app;gpu;geometry")
set(folders geometry app gpu scene_gpu ui cli)

set(violations "")
set(checked 0)
foreach(folder IN LISTS folders)
  file(GLOB_RECURSE files RELATIVE "${SOURCE}" "${SOURCE}/${folder}/*.h" "${SOURCE}/${folder}/*.cpp"
       "${SOURCE}/${folder}/*.inc")
  foreach(file IN LISTS files)
    math(EXPR checked "${checked} + 1")
    file(STRINGS "${SOURCE}/${file}" lines)
    set(number 0)
    foreach(line IN LISTS lines)
      math(EXPR number "${number} + 1")
      if(line MATCHES "^[ \t]*#[ \t]*include[ \t]+\"([a-z_]+)/")
        set(included "${CMAKE_MATCH_1}")
        if(included IN_LIST folders AND NOT included IN_LIST below_${folder})
          string(APPEND violations "${file}:${number}: ${folder}/ includes ${included}/, which is above it\n")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()

if(checked EQUAL 0)
  message(FATAL_ERROR "dependency_rule.cmake: no source files under ${SOURCE}")
endif()
if(violations)
  message(FATAL_ERROR "the dependency rule is broken:\n${violations}")
endif()
message(STATUS "dependency rule kept in ${checked} files")
