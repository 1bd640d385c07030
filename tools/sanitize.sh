#!/usr/bin/env bash
# The geometry test suite built with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) into
# build-asan/ and run: the mesh and take readers, the projection, topology, control surface, binding,
# medial surface, the deformers, strain and the wrinkle model. Leaks are reported and UBSan halts on its
# first finding; any report fails the run. The app, GPU and studio suites are not in it: the app suite
# drives the CLI binary, whose sanitized build would double CI's build time, and the GPU and studio suites
# run on Mesa's llvmpipe, which is not built with the sanitizers. Run after tools/setup.sh.
#   tools/sanitize.sh [ctest arguments...]      e.g. tools/sanitize.sh -R MeshIo
set -euo pipefail
cd "$(dirname "$0")/.."
# -O1 and line tables only: the CGAL and Eigen units compile several times faster than at -O2 -g. No
# NDEBUG, so that CGAL's and the standard library's assertions are checked too.
flags="-O1 -g1 -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  > build-asan-configure.log 2>&1 || { cat build-asan-configure.log; exit 1; }
cmake --build build-asan -j "$(nproc)" --target geometry_tests
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Only the suite built here: the other suites' executables are absent (ctest lists them as NOT_BUILT).
ctest --test-dir build-asan --output-on-failure -j "$(nproc)" -E '_NOT_BUILT$' "$@"
