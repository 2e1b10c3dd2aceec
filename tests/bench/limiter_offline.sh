#!/usr/bin/env bash
# The live limiter's fidelity, offline: each take converted to the performer's joint stream
# (mimic-convert), then played through mimic-limiter's core at the frames' own times
# (mimic-limiter-eval): the commands against the performer, RMS at lag 0 and at the best lag, per
# joint, for previews 0, 0.05, 0.1, 0.2 and 0.5 s, beside the plain braking tracker (horizon 0) and
# the planned tracker without prediction. Takes: the bundled dance (its offline bound, 1.45 deg, is
# DESIGN section 10's figure), and the shared real takes HDM05 HDM_bd_05-01_01_120 and CMU 135_02
# (karate), calibrated as the README says; a take that is absent is skipped with a message.
# Run by `tools/mimic bench limiter_offline`; needs a build (mimic-convert, mimic-calibrate,
# mimic-limiter-eval). Outputs (CSV, models, logs) in $MIMIC_LIMITER_OFFLINE_DIR (default a temp dir).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
shared="${MIMIC_SHARED_DATA_DIR:-$root/../shared/data}"
[ -d "$shared" ] || shared=/work/shared/data
out="${MIMIC_LIMITER_OFFLINE_DIR:-$(mktemp -d /tmp/mimic-limiter-offline.XXXXXX)}"
mkdir -p "$out"
status=0
for exe in mimic-convert mimic-calibrate mimic-limiter-eval; do
  [ -x "$build/bin/$exe" ] || { echo "limiter offline: $build/bin/$exe is missing (tools/mimic build)"; exit 1; }
done
echo "limiter offline: outputs in $out"

evaluate() {  # name csv [bound]
  local name="$1" csv="$2" bound="${3:-}"
  local b=()
  [ -n "$bound" ] && b=(--bound "$bound")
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
  evaluate "bundled dance" "$out/dance.csv" 1.45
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
