#!/usr/bin/env bash
# Fidelity benchmark (DESIGN section 10, issue 12): how closely DB follows the performer. For each take
# (the bundled synthetic dance, and the shared real takes when present: HDM05 HDM_bd_05-01_01_120,
# CMU 135_02 karate), runs the pipeline (tools/launch.sh) for SECONDS of the take (default 60) while
# mimic-record records it, then prints, from mimic-fidelity: the robot's joint angles against the
# performer's (the ik's body poses) at lag 0 and at the best constant lag, RMS and max, the lag, the
# marker error of the robot's posture (per-frame median); and the offline bound of mimic-feasible on
# the performer's stream (what DB could do at best within its limits) with the ratio of the two.
#
#   tests/bench/fidelity.sh [SECONDS]          (tools/mimic bench fidelity [SECONDS])
#
# The real takes are calibrated as the README says (mimic-calibrate --markerset cmu --zero T --pose
# tpose --rom T --symmetric --robust 15; --pose zero for a take that holds no T-pose); the models are
# kept in $MIMIC_BENCH_CACHE (default BUILD/bench/fidelity) and made again when the trial or
# mimic-calibrate is newer. $MIMIC_BENCH_LIMITER_ARGS, when set, are extra mimic-limiter flags (e.g.
# "--preview 0.1", "--collision-guard"): the robot is then compared with the performer as it comes,
# and the best lag includes the preview; $MIMIC_BENCH_PLANT_ARGS likewise for mimic-plant (e.g.
# "--playout-blend-ms 60"). The offline bound is BUILD/bin/mimic-feasible, or $MIMIC_FEASIBLE. A take
# whose file is absent is skipped with a message. Needs a build (tools/mimic build); the logs and
# recordings stay in the work folder it names.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
seconds="${1:-60}"
domain="${MIMIC_BENCH_DOMAIN:-151}"
shared="${MIMIC_SHARED_DATA_DIR:-$root/../shared/data}"
cache="${MIMIC_BENCH_CACHE:-$build/bench/fidelity}"
bin="$build/bin"
feasible="${MIMIC_FEASIBLE:-$bin/mimic-feasible}"
[[ "$seconds" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "fidelity: SECONDS must be a number, got '$seconds'"; exit 2; }
for exe in plant limiter ik replayer record fidelity calibrate; do
  [ -x "$bin/mimic-$exe" ] || { echo "fidelity: $bin/mimic-$exe is missing: build first (tools/mimic build)"; exit 2; }
done
work="$(mktemp -d /tmp/mimic-fidelity.XXXXXX)"
mkdir -p "$cache"
limiter_args="${MIMIC_BENCH_LIMITER_ARGS:-}"
plant_args="${MIMIC_BENCH_PLANT_ARGS:-}"
echo "fidelity: ${seconds} s of each take on $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), work in $work${limiter_args:+, limiter flags: $limiter_args}${plant_args:+, plant flags: $plant_args}"

recorder=""
trap '[ -n "$recorder" ] && kill -INT "$recorder" 2>/dev/null; exit 1' INT TERM

# model_for NAME TRIAL: a calibrated model of TRIAL in the cache (made when missing or older than its
# inputs). The README's calibration holds a T-pose (--pose tpose); a take that holds none (CMU 135_02
# starts with the arms hanging) is calibrated on DB's zero pose instead, and the bench says so.
model_for() {
  local name=$1 trial=$2 model="$cache/$1.yaml" pose
  if [ -s "$model" ] && [ "$model" -nt "$trial" ] && [ "$model" -nt "$bin/mimic-calibrate" ]; then
    echo "  $name: calibrated model $model ($(cat "$cache/$name.pose" 2>/dev/null) pose)" >&2
    echo "$model"
    return 0
  fi
  for pose in tpose zero; do
    echo "  calibrating $name: mimic-calibrate --markerset cmu --zero $trial --pose $pose --rom $trial --symmetric --robust 15" >&2
    "$bin/mimic-calibrate" --markerset cmu --zero "$trial" --pose "$pose" --rom "$trial" --symmetric --robust 15 \
      --out "$model" >"$cache/$name-calibration.txt" 2>&1
    local rc=$?
    if [ $rc -eq 4 ]; then
      # judged implausible (exit 4): the bench still measures the pipeline on it, and says so
      echo "  $name: mimic-calibrate judged the model implausible ($(sed -n '/the model is implausible/{n;s/^ *- //p;q}' "$cache/$name-calibration.txt" | cut -c1-110)...); measuring with --allow-implausible" >&2
      "$bin/mimic-calibrate" --markerset cmu --zero "$trial" --pose "$pose" --rom "$trial" --symmetric --robust 15 \
        --allow-implausible --out "$model" >"$cache/$name-calibration.txt" 2>&1
      rc=$?
      [ $rc -eq 4 ] && [ -s "$model" ] && rc=0 && pose="$pose, implausible"
    fi
    if [ $rc -eq 0 ]; then
      echo "$pose" >"$cache/$name.pose"
      echo "$model"
      return 0
    fi
    echo "  calibration with --pose $pose failed: $(tail -n 1 "$cache/$name-calibration.txt")" >&2
  done
  return 1
}

# field LINE NAME: the number after NAME in mimic-fidelity's "fidelity: ..." line
field() { echo "$1" | grep -oE "$2 [-0-9.naif]+" | awk '{ print $2 }'; }

summary=()
# run_take NAME LABEL MODEL TRIAL
run_take() {
  local name=$1 label=$2 model=$3 trial=$4
  local rec="$work/$name.mrec" run="$work/$name"
  mkdir -p "$run"
  echo
  echo "== $label: $(basename "$trial"), ${seconds} s"
  # the recorder first (it needs no writer to start); the pipeline; the recorder stopped after it
  "$bin/mimic-record" --out "$rec" --domain "$domain" --topics markers,body_pose,joint_command,plant_state,model \
    --status-period 0 >"$run/record.log" 2>&1 &
  recorder=$!
  "$root/tools/launch.sh" --quiet --domain "$domain" --seconds "$seconds" --model "$model" --trial "$trial" \
    --run-dir "$run" --limiter-args "$limiter_args" --plant-args "$plant_args" >"$run/launch.txt" 2>&1
  local launch_status=$?
  kill -INT "$recorder" 2>/dev/null
  wait "$recorder"
  recorder=""
  if [ $launch_status -ne 0 ]; then
    echo "  the launch failed (status $launch_status): $(tail -n 5 "$run/launch.txt")"
    summary+=("$(printf '%-10s launch failed' "$name")")
    return 1
  fi
  grep -hE "ticks,|published [0-9]+ frames|[0-9]+ poses,|commands \(" "$run"/*.log | sed 's/^/  /'
  if ! "$bin/mimic-fidelity" --in "$rec" --joints-out "$run/joints.csv" --table "$run/fidelity_joints.csv" \
      >"$run/fidelity.txt" 2>&1; then
    echo "  mimic-fidelity failed: $(cat "$run/fidelity.txt")"
    summary+=("$(printf '%-10s mimic-fidelity failed' "$name")")
    return 1
  fi
  sed -n '2,$p' "$run/fidelity.txt" | grep -v '^fidelity:' | sed 's/^  /  /'
  local line rms0 max0 lag rmsb maxb mk0 mkb
  line="$(grep '^fidelity:' "$run/fidelity.txt" | tail -n 1)"
  rms0="$(field "$line" rms0)"; max0="$(field "$line" max0)"; lag="$(field "$line" lag)"
  rmsb="$(field "$line" rms_best)"; maxb="$(field "$line" max_best)"
  mk0="$(field "$line" marker_median0)"; mkb="$(field "$line" marker_median_best)"

  # the offline bound on the performer's stream, and the ratio
  local bound="--" bound_text ratio0="--" ratiob="--"
  if [ -x "$feasible" ]; then
    if "$feasible" --in "$run/joints.csv" --out "$run/feasible.csv" >"$run/feasible.txt" 2>&1; then
      bound_text="$(grep '^feasible: ' "$run/feasible.txt" | tail -n 1)"
      bound="$(echo "$bound_text" | sed -nE 's/.*bound RMS ([0-9.]+) deg.*/\1/p')"
      if [ -n "$bound" ]; then
        ratio0="$(awk -v a="$rms0" -v b="$bound" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "--" }')"
        ratiob="$(awk -v a="$rmsb" -v b="$bound" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "--" }')"
        echo "  offline bound: $bound_text"
        echo "  ratio robot / bound: ${ratio0} at lag 0, ${ratiob} at the best lag"
      else
        bound="--"
        echo "  offline bound: mimic-feasible printed no 'feasible: ... bound RMS X deg' line: $(tail -n 2 "$run/feasible.txt")"
      fi
    else
      echo "  offline bound: mimic-feasible failed: $(tail -n 3 "$run/feasible.txt")"
    fi
  else
    echo "  offline bound: mimic-feasible not built"
  fi
  summary+=("$(printf '%-10s %8s %8s %8s %8s %8s %9s %9s %8s %7s %7s' "$name" "$rms0" "$max0" "$lag" "$rmsb" "$maxb" \
    "$mk0" "$mkb" "$bound" "$ratio0" "$ratiob")")
}

# the bundled clip: the synthetic performer's dance with the model calibrated at build time
synthetic="$build/data/synthetic"
if [ -f "$synthetic/dance.c3d" ] && [ -f "$synthetic/performer.yaml" ]; then
  run_take bundled "bundled synthetic dance" "$synthetic/performer.yaml" "$synthetic/dance.c3d"
else
  echo "fidelity: skipping the bundled clip: $synthetic/dance.c3d or performer.yaml missing (build first)"
fi
# the shared real takes
declare -A takes=([hdm05]="$shared/mocap/hdm05/HDM_bd_05-01_01_120.c3d" [cmu135_02]="$shared/mocap/cmu/135_02.c3d")
declare -A labels=([hdm05]="HDM05 HDM_bd_05-01_01 (real, 120 Hz)" [cmu135_02]="CMU 135_02 karate (real, 120 Hz)")
for name in hdm05 cmu135_02; do
  trial="${takes[$name]}"
  if [ ! -f "$trial" ]; then
    echo
    echo "fidelity: skipping ${labels[$name]}: $trial not found (shared data absent)"
    continue
  fi
  model="$(model_for "$name" "$trial")" || { summary+=("$(printf '%-10s calibration failed' "$name")"); continue; }
  run_take "$name" "${labels[$name]}" "$model" "$trial"
done

echo
echo "fidelity summary (deg, ms, mm; marker error: per-frame median, median over frames; bound: mimic-feasible)"
printf '%-10s %8s %8s %8s %8s %8s %9s %9s %8s %7s %7s\n' take "RMS lag0" "max lag0" "lag ms" "RMS best" "max best" \
  "mark0 mm" "markB mm" "bound" "ratio0" "ratioB"
for s in "${summary[@]}"; do echo "$s"; done
