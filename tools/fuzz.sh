#!/usr/bin/env bash
# Builds the fuzz targets (fuzz/) with clang, libFuzzer, AddressSanitizer and UBSan into build-fuzz/,
# then runs each for FUZZ_SECONDS (default 25) from seed corpora: the real C3D and TRC samples in the
# test data (FACEWARP_DATA_DIR, default ../shared/data), the project's own takes and the seeds in
# fuzz/seeds. Fails on any crash, sanitizer report, leak or time-out; the input that caused it is left
# in build-fuzz/ (crash-*, leak-*, timeout-*) to replay with build-fuzz/fuzz_NAME FILE.
#   tools/fuzz.sh [c3d] [trc] [csv] [mesh] [scene] [script]     (default: all six)
# The mesh target fuzzes OBJ/PLY/OFF/STL reading, which goes through OpenMesh after facewarp's own
# validating scan (OpenMesh's PLY header parser loops forever on some malformed headers, which the scan
# rejects; OFF goes to OpenMesh rewritten as exactly what the scan checked).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${FUZZ_SECONDS:-25}"
data="${FACEWARP_DATA_DIR:-../shared/data}"
targets=("$@")
((${#targets[@]})) || targets=(c3d trc csv mesh scene script)

mkdir -p build-fuzz
CC=clang CXX=clang++ cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo > build-fuzz/configure.log 2>&1 ||
  { cat build-fuzz/configure.log; exit 1; }
cmake --build build-fuzz -j "$(nproc)"

# Seeds: files no larger than 1 MB (libFuzzer cuts longer ones to -max_len anyway).
seed_dir() {
  local dir="build-fuzz/seeds/$1"
  rm -rf "$dir"
  mkdir -p "$dir"
  shift
  for source in "$@"; do
    [[ -e "$source" ]] || continue
    find "$source" -type f -size -1024k \( -iname '*.c3d' -o -iname '*.trc' -o -iname '*.csv' -o -iname '*.obj' \
      -o -iname '*.ply' -o -iname '*.off' -o -iname '*.json' -o -iname '*.txt' \) -print0 | while IFS= read -r -d '' file; do
      cp "$file" "$dir/$(echo "$file" | md5sum | cut -c1-12)-$(basename "$file")"
    done
  done
  echo "$dir"
}

status=0
for target in "${targets[@]}"; do
  case "$target" in
    c3d) seeds=$(seed_dir c3d "$data/c3d/btkdata/Input/C3DSamples"); max_len=200000 ;;
    trc) seeds=$(seed_dir trc "$data/c3d/btkdata/Input/TRCSamples" "$data/mocap/animface" scenes); max_len=100000 ;;
    csv) seeds=$(seed_dir csv fuzz/seeds/csv); max_len=20000 ;;
    mesh) seeds=$(seed_dir mesh fuzz/seeds/mesh); max_len=20000 ;;
    scene) seeds=$(seed_dir scene scenes fuzz/seeds/scene); max_len=20000 ;;
    script) seeds=$(seed_dir script fuzz/seeds/script); max_len=4000 ;;
    *) echo "tools/fuzz.sh: unknown target '$target' (c3d, trc, csv, mesh, scene, script)" >&2; exit 2 ;;
  esac
  corpus="build-fuzz/corpus/$target"
  mkdir -p "$corpus"
  echo "fuzz: $target for ${seconds}s ($(ls "$seeds" | wc -l) seed files)"
  if ! (cd build-fuzz && UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ./"fuzz_$target" \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len" -print_final_stats=1 \
        "corpus/$target" "seeds/$target" > "fuzz-$target.log" 2>&1); then
    echo "fuzz: $target FAILED; the end of build-fuzz/fuzz-$target.log:" >&2
    tail -40 "build-fuzz/fuzz-$target.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_runs|cov:" "build-fuzz/fuzz-$target.log" | tail -2
  fi
done
exit $status
