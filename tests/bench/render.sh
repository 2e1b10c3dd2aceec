#!/usr/bin/env bash
# Render benchmark (issue 16): frames per second of mimic-render at 640x480 on the bundled synthetic
# dance. Converts the dance once (mimic-convert, kept in $MIMIC_BENCH_CACHE, default
# BUILD/bench/render, made again when the trial or mimic-convert is newer), then renders SECONDS of
# it (default 20) at 60 fps: the overlay layout as it is by default (GL chosen by --backend auto),
# through each backend (EGL, OSMesa), with two llvmpipe rasteriser threads, with shadows, with 4x
# multisampling, and side by side.
# For each it prints mimic-render's figures:
#   render:  the render rate alone (the issue's target): the frames over the wall time of the scene,
#            GL's draw calls, the rasterisation and the pixel read-back, with each step per frame;
#   overall: end to end, the frames over the whole loop's wall time, ffmpeg's H.264 encoding included;
#   CPU per frame, from the first frame: the render process and its threads (mimic-render's main
#            thread, llvmpipe's rasteriser threads, the frame writer), and ffmpeg;
# and the load average before the run. The rates are wall-clock: on a loaded host the render gets a
# share of the CPUs only, and the CPU times say more.
#
#   tests/bench/render.sh [SECONDS]          (tools/mimic bench render [SECONDS])
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
seconds="${1:-20}"
cache="${MIMIC_BENCH_CACHE:-$build/bench/render}"
bin="$build/bin"
data="$build/data/synthetic"
[[ "$seconds" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "render: SECONDS must be a number, got '$seconds'"; exit 2; }
for exe in render convert; do
  [ -x "$bin/mimic-$exe" ] || { echo "render: $bin/mimic-$exe is missing: build first (tools/mimic build)"; exit 2; }
done
[ -f "$data/dance.c3d" ] && [ -f "$data/performer.yaml" ] || { echo "render: $data lacks the synthetic data: build first"; exit 2; }
mkdir -p "$cache"
joints="$cache/dance_joints.csv"
if [ ! -f "$joints" ] || [ "$data/dance.c3d" -nt "$joints" ] || [ "$bin/mimic-convert" -nt "$joints" ]; then
  echo "render: converting $data/dance.c3d (once)"
  "$bin/mimic-convert" --model "$data/performer.yaml" --in "$data/dance.c3d" --out "$joints" > "$cache/convert.txt" 2>&1 ||
    { echo "render: mimic-convert failed:"; tail -5 "$cache/convert.txt"; exit 1; }
fi
# the dance's first SECONDS: its frames at its rate (the header's second row, time column)
rate="$(awk -F, 'NR == 3 { printf "%.6f", 1 / $2; exit }' "$joints")"
last="$(awk -v s="$seconds" -v r="$rate" 'BEGIN { printf "%d", s * r }')"
work="$(mktemp -d /tmp/mimic-render-bench.XXXXXX)"
trap 'rm -rf "$work"' EXIT
echo "render: $seconds s of the dance (frames 1-$last) rendered at 60 fps, 640x480 ($(printf %.1f "$rate") Hz trial); $(nproc) CPUs, load $(cut -d' ' -f1 /proc/loadavg)"
echo "render: 'render' is the render rate alone (scene, draw, raster, read-back; wall-clock), 'overall' end to end with the encoding"
status=0
run() {
  local name="$1"
  shift
  local out load
  load="$(cut -d' ' -f1 /proc/loadavg)"
  if out="$("$bin/mimic-render" --model "$data/performer.yaml" --trial "$data/dance.c3d:1-$last" --joints "$joints" \
      --out "$work/$name.mp4" --fps 60 --width 640 --height 480 "$@" 2>&1)"; then
    printf '  %-27s load %s; %s\n' "$name" "$load" "$(grep -E '^  render:' <<< "$out" | sed 's/^  //')"
    printf '  %-27s %s\n' "" "$(grep -E '^  CPU per frame:' <<< "$out" | sed 's/^  //')"
  else
    echo "  $name: failed"
    sed 's/^/    /' <<< "$out"
    status=1
  fi
}
run overlay
run overlay-egl --backend egl
run overlay-osmesa --backend osmesa
run overlay-2-raster-threads --raster-threads 2
run overlay-shadows --shadows
run overlay-4-samples --samples 4
run side --layout side
exit $status
