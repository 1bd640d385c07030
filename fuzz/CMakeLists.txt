# libFuzzer targets for the readers of untrusted files: C3D, TRC and CSV takes, OBJ/PLY/OFF/STL meshes,
# scene files and studio scripts (the scene commands). A project of its own, built with clang (tools/fuzz.sh), from the reader sources only.
cmake_minimum_required(VERSION 3.20)
project(facewarp_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with CXX=clang++")
endif()

find_package(fmt REQUIRED)
find_package(glm REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(ZLIB REQUIRED)

set(FACEWARP_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

add_library(fuzz_readers STATIC
  ${FACEWARP_ROOT}/geometry/file_io.cpp
  ${FACEWARP_ROOT}/geometry/axes.cpp
  ${FACEWARP_ROOT}/geometry/trc.cpp
  ${FACEWARP_ROOT}/geometry/c3d.cpp
  ${FACEWARP_ROOT}/geometry/mocap_csv.cpp
  ${FACEWARP_ROOT}/geometry/take_formats.cpp
  ${FACEWARP_ROOT}/geometry/mesh_io.cpp
  ${FACEWARP_ROOT}/geometry/mesh.cpp
  ${FACEWARP_ROOT}/geometry/mesh_setup.cpp
)
target_include_directories(fuzz_readers PUBLIC ${FACEWARP_ROOT})
target_compile_options(fuzz_readers PUBLIC ${SANITIZERS} -fsanitize=fuzzer-no-link)
target_link_libraries(fuzz_readers PUBLIC fmt::fmt glm::glm OpenMeshCore ZLIB::ZLIB)

# The scene file and the scene commands (studio scripts), which need nlohmann_json as well.
find_package(nlohmann_json REQUIRED)
add_library(fuzz_scenes STATIC
  ${FACEWARP_ROOT}/app/scene.cpp
  ${FACEWARP_ROOT}/app/json_locations.cpp
  ${FACEWARP_ROOT}/app/name_table.cpp
  ${FACEWARP_ROOT}/app/commands.cpp
  ${FACEWARP_ROOT}/app/command_arguments.cpp
)
target_link_libraries(fuzz_scenes PUBLIC fuzz_readers nlohmann_json::nlohmann_json)

foreach(reader c3d trc csv mesh scene script)
  add_executable(fuzz_${reader} ${reader}_fuzz.cpp)
  target_link_libraries(fuzz_${reader} PRIVATE fuzz_readers fuzz_scenes)
  target_link_options(fuzz_${reader} PRIVATE ${SANITIZERS} -fsanitize=fuzzer)
endforeach()
target_compile_definitions(fuzz_script PRIVATE FACEWARP_DEFAULT_SCENE="${FACEWARP_ROOT}/scenes/default.json")
