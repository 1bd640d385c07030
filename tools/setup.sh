#!/usr/bin/env bash
# Installs the Debian 12 packages facewarp needs (only those missing), then configures and builds it
# in build/. Run as root on a fresh machine; later runs only rebuild what changed.
#   FACEWARP_WERROR=ON   treat compiler warnings as errors (CI does)
#   FACEWARP_BUILD_TYPE  CMake build type (default RelWithDebInfo)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config   # compiler and build tools
  libopenmesh-dev                                # mesh reading (OBJ, PLY, OFF, STL)
  libcgal-dev libgmp-dev libmpfr-dev             # Delaunay triangulations
  libeigen3-dev libglm-dev                       # linear algebra, small vectors
  libsuitesparse-dev                             # sparse Cholesky (CHOLMOD) for the thin-shell deformer
  libopenblas0-pthread                           # an optimised BLAS under CHOLMOD (replaces the reference one)
  nlohmann-json3-dev libfmt-dev zlib1g-dev       # scene files, formatting, .gz meshes
  libcli11-dev                                   # the command line's options (header-only CLI11)
  libtinygltf-dev                                # binary glTF export
  liblo-dev python3-liblo                        # live marker streams (Open Sound Control); the Python sender example
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev  # pictures
  libgtest-dev libbenchmark-dev                  # tests and benchmarks
  libepoxy-dev libegl-dev libegl-mesa0 libgl1-mesa-dri  # OpenGL 4.3 through EGL (llvmpipe without a GPU)
  libglfw3-dev libimgui-dev                      # the studio's window and panels
  xvfb xdotool xauth ffmpeg                      # studio tests in a real X window; render --video
  clang libclang-rt-14-dev                       # fuzz targets (libFuzzer)
  blender python3-numpy                          # bake tests: Blender imports the baked files (its glTF importer needs numpy)
)
# Node.js and npm for the glTF validator below, from Debian unless the machine has its own.
if ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if ((${#missing[@]})); then
  echo "facewarp setup: installing ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    echo "facewarp setup: run as root (or install these packages first)" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Khronos glTF validator, which the glTF export's tests run (build/node/node_modules).
if [[ ! -d build/node/node_modules/gltf-validator ]]; then
  mkdir -p build/node
  npm install --prefix build/node --no-audit --no-fund gltf-validator@2.0.0-dev.3.10
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="${FACEWARP_BUILD_TYPE:-RelWithDebInfo}" \
  -DFACEWARP_WERROR="${FACEWARP_WERROR:-OFF}" > build-configure.log 2>&1 || { cat build-configure.log; exit 1; }
rm -f build-configure.log
cmake --build build -j "$(nproc)"
