#!/usr/bin/env bash
# The live limiter's fidelity, offline: each take converted to the performer's joint stream
# (mimic-convert), then played through mimic-limiter's core at the frames' own times
# (mimic-limiter-eval): the commands against the performer, RMS at lag 0 and at the best lag, per
# joint, for previews 0, 0.05, 0.1, 0.2 and 0.5 s, beside the plain braking tracker (horizon 0) and
# the planned tracker without prediction, each against the take's offline bound (mimic-feasible on
# the same stream) as a ratio. Takes: the bundled dance, and the shared real takes HDM05
# HDM_bd_05-01_01_120 and CMU 135_02 (karate), calibrated as the README says; a take that is absent
# is skipped with a message. Run by `tools/mimic bench limiter_offline`; needs a build
# (mimic-convert, mimic-calibrate, mimic-limiter-eval, mimic-feasible). Outputs (CSV, models,
# logs) in $MIMIC_LIMITER_OFFLINE_DIR (default a temp dir).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
shared="${MIMIC_SHARED_DATA_DIR:-$root/../shared/data}"
out="${MIMIC_LIMITER_OFFLINE_DIR:-$(mktemp -d /tmp/mimic-limiter-offline.XXXXXX)}"
mkdir -p "$out"
status=0
for exe in mimic-convert mimic-calibrate mimic-limiter-eval mimic-feasible; do
  [ -x "$build/bin/$exe" ] || { echo "limiter offline: $build/bin/$exe is missing (tools/mimic build)"; exit 1; }
done
echo "limiter offline: outputs in $out"

evaluate() {  # name csv: the offline bound of the stream, then the limiter against it
  local name="$1" csv="$2" bound
  local b=()
  if "$build/bin/mimic-feasible" --in "$csv" --out "$csv.feasible.csv" >"$csv.feasible.txt" 2>&1; then
    bound="$(sed -nE 's/^feasible: .*bound RMS ([0-9.]+) deg.*/\1/p' "$csv.feasible.txt" | tail -n 1)"
  fi
  if [ -n "${bound:-}" ]; then
    echo "== $name: offline bound (mimic-feasible) $bound deg RMS"
    b=(--bound "$bound")
  else
    echo "== $name: no offline bound (mimic-feasible: $(tail -n 2 "$csv.feasible.txt"))"; status=1
  fi
  echo "== $name: the limiter (planned tracker with prediction)"
  "$build/bin/mimic-limiter-eval" --in "$csv" "${b[@]}" || status=1
  echo "== $name: the plain braking tracker (--horizon 0), live"
  "$build/bin/mimic-limiter-eval" --in "$csv" "${b[@]}" --horizon 0 --previews 0 || status=1
  echo "== $name: the planned tracker without prediction (--prediction-window 0), live"
  "$build/bin/mimic-limiter-eval" --in "$csv" "${b[@]}" --prediction-window 0 --previews 0 || status=1
}

convert() {  # model trial csv [markerset]
  local args=(--model "$1" --in "$2" --out "$3" --max-rms-mm 200)
  [ -n "${4:-}" ] && args+=(--markerset "$4")
  "$build/bin/mimic-convert" "${args[@]}" >"$3.log" 2>&1 || { echo "mimic-convert failed:"; tail -5 "$3.log"; return 1; }
}

# the bundled dance and the bundled performer model
synthetic="$build/data/synthetic"
if convert "$synthetic/performer.yaml" "$synthetic/dance.c3d" "$out/dance.csv"; then
  evaluate "bundled dance" "$out/dance.csv"
else
  status=1
fi

# the shared real takes: zero pose and range of motion from the take itself (README)
real_take() {  # name file pose
  local name="$1" file="$2"
  if [ ! -f "$file" ]; then
    echo "== $name: skipped, $file is absent"
    return
  fi
  if ! "$build/bin/mimic-calibrate" --markerset cmu --zero "$file" --pose "$3" --rom "$file" --symmetric --robust 15 \
      --out "$out/$name.yaml" >"$out/$name.calibration.log" 2>&1; then
    echo "== $name: calibration failed:"; tail -5 "$out/$name.calibration.log"; status=1; return
  fi
  if convert "$out/$name.yaml" "$file" "$out/$name.csv" cmu; then
    evaluate "$name" "$out/$name.csv"
  else
    status=1
  fi
}
real_take hdm05_bd "$shared/mocap/hdm05/HDM_bd_05-01_01_120.c3d" tpose
real_take cmu_135_02 "$shared/mocap/cmu/135_02.c3d" zero  # starts with the arms down: no T-pose
exit $status
