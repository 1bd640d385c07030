cmake_minimum_required(VERSION 3.25)
project(facewarp VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(FACEWARP_WERROR "Treat warnings as errors" OFF)
option(FACEWARP_BUILD_TESTS "Build the test suite" ON)
set(FACEWARP_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Third-party test data (see ../shared/data/README.md); tests that need it skip when absent")

# Warnings are set per target through this function.
function(facewarp_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(FACEWARP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

find_package(OpenMesh REQUIRED)
find_package(CGAL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 CONFIG REQUIRED)  # command-line parsing (header-only), app/cli_support.cpp only
find_package(TinyGLTF CONFIG REQUIRED)  # binary glTF export (app/gltf_export.cpp only)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)  # live OSC streams (app/live_stream.cpp only)

# The version `facewarp --version` prints: the project's, and the commit when built from a git checkout.
set(FACEWARP_GIT_COMMIT "")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --short HEAD WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
                  OUTPUT_VARIABLE FACEWARP_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
configure_file(app/version.h.in "${PROJECT_BINARY_DIR}/generated/app/version.h" @ONLY)

# Debian ships the split OpenCV modules without a CMake package unless libopencv-dev is
# installed whole; the three modules used here are found directly.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv::${module} UNKNOWN IMPORTED)
  set_target_properties(opencv::${module} PROPERTIES IMPORTED_LOCATION "${OPENCV_${module}_LIBRARY}"
                                                     INTERFACE_INCLUDE_DIRECTORIES "${OPENCV_INCLUDE_DIR}")
endforeach()

add_subdirectory(geometry)
add_subdirectory(app)
add_subdirectory(gpu)
add_subdirectory(scene_gpu)
add_subdirectory(cli)
add_subdirectory(ui)
add_subdirectory(bench)

if(FACEWARP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
