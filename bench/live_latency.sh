#!/usr/bin/env bash
# Latency of the studio's live path (docs/PERFORMANCE.md): a take streamed at RATE Hz over the loopback
# (`facewarp stream`) into `facewarp studio --listen`, each frame from its arrival to the frame drawn with
# it, median and 99th percentile over the last 600 frames drawn, and how many frames were drawn.
#   bench/live_latency.sh [SCENE [TAKE [RATE [SIZE]]]]    (default: the default scene and take, 120 Hz, 1280x720)
# FACEWARP_WINDOW=1 draws in a window (under Xvfb when there is no display) instead of headless (EGL).
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-scenes/default.json}
take=${2:-scenes/default_take.trc}
rate=${3:-120}
size=${4:-1280x720}
python=/usr/bin/python3
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT

port=$($python -c 'import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
last=$(build/facewarp mocap info "$take" --json | $python -c 'import json, sys; t = json.load(sys.stdin); print(t["first_frame"] + t["frames"] - 1)')
printf 'wait_live {"frame": %s, "seconds": 600}\n' "$last" > "$work/live.txt"
mode=(--headless)
if [[ "${FACEWARP_WINDOW:-0}" == 1 ]]; then
  mode=(--exit)
  if [[ -z "${DISPLAY:-}" ]]; then
    Xvfb :97 -screen 0 "${size}x24" -nolisten tcp & export DISPLAY=:97
    sleep 1
  fi
fi
build/facewarp studio "$scene" "${mode[@]}" --size "$size" --listen "osc.udp://:$port" --script "$work/live.txt" \
  --probe "$work/probe.json" > "$work/studio.log" 2>&1 &
studio=$!
for _ in $(seq 100); do grep -q "^listening on" "$work/studio.log" && break; sleep 0.2; done
sleep 2  # the scene bound and the first frames drawn
build/facewarp stream "$take" --to "osc.udp://127.0.0.1:$port" --rate "$rate" > "$work/stream.log" 2>&1
wait $studio || { cat "$work/studio.log"; exit 1; }
$python - "$work/probe.json" "$scene" "$rate" "$size" "${mode[0]}" <<'PY'
import json, sys
probe = json.load(open(sys.argv[1]))
live = probe["live"]
latencies = sorted(live["latencies_ms"])
def at(share):
    return latencies[min(len(latencies) - 1, int(share * (len(latencies) - 1)))]
print(f"{sys.argv[2]} at {sys.argv[3]} Hz, {sys.argv[4]} {sys.argv[5].lstrip('-')}: {live['frames']} frames received, "
      f"{live['frames'] - live['skipped']} drawn; latency arrival to frame drawn: median {at(0.5):.1f} ms, "
      f"99th percentile {at(0.99):.1f} ms (last {len(latencies)} frames drawn)")
PY
