#!/usr/bin/env bash
# Throughput of the farm (docs/FARM.md, docs/PERFORMANCE.md): TAKES takes of FRAMES frames baked to
# FORMAT one after another with `facewarp bake`, then as one batch with `facewarp farm submit --local 2`,
# then through the one-machine Slurm cluster (tools/slurm.sh start; skipped when none answers), in the
# same run; the farm's outputs compared with the plain bakes' file by file. The farm's overhead per task:
# the CPU time it takes beyond the plain bakes', shared over its tasks (2 workers × its wall time, less
# the plain bakes' time).
#   bench/farm_throughput.sh [SCENE [TAKES [FRAMES [FORMAT [CHUNK]]]]]
#   (default: scenes/ict_jawmocap.json, 6 takes of JawMoCap's first 300 frames, obj, chunks of 100 frames)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=$(realpath "${1:-scenes/ict_jawmocap.json}")
takes=${2:-6}
frames=${3:-300}
format=${4:-obj}
chunk=${5:-100}
facewarp=$(realpath build/facewarp)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
seconds() { echo "$2 - $1" | bc; }

# The takes: the scene's take cut to FRAMES frames, once per take (the farm does not look at the content).
source_take=$(/usr/bin/python3 -c 'import json, os, sys
scene = json.load(open(sys.argv[1]))
animation = scene["animation"]
name = next(animation[k] for k in ("trc", "c3d", "csv") if k in animation)
print(os.path.normpath(os.path.join(os.path.dirname(sys.argv[1]), name)))' "$scene")
mkdir -p "$work/takes"
for k in $(seq 1 "$takes"); do
  "$facewarp" mocap convert "$source_take" "$work/takes/take_$k.trc" --frames "1:$frames" > /dev/null
done

start=$(now)
for k in $(seq 1 "$takes"); do
  "$facewarp" bake "$scene" --take "$work/takes/take_$k.trc" --format "$format" --out "$work/plain/take_$k" \
    > /dev/null 2>&1
done
plain=$(seconds "$start" "$(now)")

write_batch() {  # OUTPUT
  /usr/bin/python3 - "$1" "$scene" "$work/takes" "$takes" "$format" "$chunk" > "$1.json" <<'PY'
import json, sys
out, scene, takes, count, fmt, chunk = sys.argv[1:]
print(json.dumps({"format": "facewarp-batch", "version": 1, "output": out, "formats": [fmt],
                  "frames_per_chunk": int(chunk),
                  "jobs": [{"scene": scene, "takes": [f"{takes}/take_{k}.trc" for k in range(1, int(count) + 1)]}]}))
PY
}
# Every take's output equal to its plain bake's.
compare() {  # OUTPUT
  local scene_name
  scene_name=$(basename "$scene" .json)
  for k in $(seq 1 "$takes"); do
    diff -rq "$work/plain/take_$k" "$1/$scene_name/take_$k/$format" > /dev/null || {
      echo "farm_throughput: $1/$scene_name/take_$k/$format differs from the plain bake" >&2
      exit 1
    }
  done
}

tasks=$(( takes * ( (frames + chunk - 1) / chunk ) ))
write_batch "$work/local"
start=$(now)
"$facewarp" farm submit "$work/local.json" --local 2 > /dev/null 2>&1
local_seconds=$(seconds "$start" "$(now)")
compare "$work/local"
rm -rf "$work/local"

slurm_seconds=""
if sinfo --noheader --format=%T 2>/dev/null | grep -Eq "idle|mixed"; then
  write_batch "$work/slurm"
  start=$(now)
  "$facewarp" farm submit "$work/slurm.json" > /dev/null
  # Until none of the farm's jobs is queued or running (squeue is cheap; `farm status` would take CPU
  # from the tasks it watches).
  sleep 0.5
  while [ -n "$(squeue --noheader --name=facewarp-bake,facewarp-collect)" ]; do sleep 0.5; done
  slurm_seconds=$(seconds "$start" "$(now)")
  compare "$work/slurm"
fi

/usr/bin/python3 - "$plain" "$local_seconds" "$slurm_seconds" "$takes" "$frames" "$format" "$chunk" "$tasks" <<'PY'
import sys
plain, local, slurm = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
takes, frames, fmt, chunk, tasks = sys.argv[4], sys.argv[5], sys.argv[6], sys.argv[7], int(sys.argv[8])
print(f"{takes} takes of {frames} frames to {fmt}, chunks of {chunk} frames ({tasks} tasks), 2 workers:")
print(f"  facewarp bake, one take after another: {plain:.1f} s")
def row(name, wall):
    print(f"  {name}: {wall:.1f} s, {plain / wall:.2f}x; overhead {(2 * wall - plain) / tasks:.2f} s of CPU per task")
row("farm submit --local 2", local)
if slurm:
    row("farm submit (Slurm, one node of 2 CPUs)", float(slurm))
else:
    print("  Slurm: no cluster answers (tools/slurm.sh start)")
print("  outputs: equal to the plain bakes', file by file")
PY
