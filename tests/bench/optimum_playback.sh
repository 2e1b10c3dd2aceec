#!/usr/bin/env bash
# The offline optimum played to DB (DESIGN section 10, issue 12): the bundled dance converted to the
# performer's joint trajectory (mimic-convert), the trajectory nearest it inside DB's limits with the
# whole clip known (mimic-feasible --from-rest --braking: the offline bound), played in real time
# (tools/launch.sh --joints, the limiter as its plain braking tracker, --horizon 0, which passes a
# trajectory inside DB's limits unchanged) for SECONDS (default 40) while mimic-record records it.
# Then mimic-fidelity, twice: the robot against the optimum it was given (the PD's tracking), and
# against the performer (--performer, --played), beside the optimum's own distance from the
# performer over the same poses (the bound there) and the ratio of the two.
#
#   tests/bench/optimum_playback.sh [SECONDS]     (tools/mimic bench optimum_playback [SECONDS])
#
# Needs a build (tools/mimic build); the work folder it names keeps the logs and the recording.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
bin="$build/bin"
seconds="${1:-40}"
domain="${MIMIC_BENCH_DOMAIN:-152}"
[[ "$seconds" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "optimum playback: SECONDS must be a number, got '$seconds'"; exit 2; }
for exe in convert feasible record fidelity plant limiter replayer; do
  [ -x "$bin/mimic-$exe" ] || { echo "optimum playback: $bin/mimic-$exe is missing: build first (tools/mimic build)"; exit 2; }
done
work="$(mktemp -d /tmp/mimic-optimum.XXXXXX)"
synthetic="$build/data/synthetic"
echo "optimum playback: ${seconds} s of the bundled dance on $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), work in $work"

"$bin/mimic-convert" --model "$synthetic/performer.yaml" --in "$synthetic/dance.c3d" --out "$work/joints.csv" \
  --max-rms-mm 200 >"$work/convert.txt" 2>&1 || { echo "mimic-convert failed: $(tail -n 3 "$work/convert.txt")"; exit 1; }
"$bin/mimic-feasible" --in "$work/joints.csv" --out "$work/feasible.csv" --from-rest --braking >"$work/feasible.txt" 2>&1 ||
  { echo "mimic-feasible failed: $(tail -n 3 "$work/feasible.txt")"; exit 1; }
echo "  offline optimum, whole clip: $(grep '^feasible: ' "$work/feasible.txt" | tail -n 1)"

recorder=""
trap '[ -n "$recorder" ] && kill -INT "$recorder" 2>/dev/null; exit 1' INT TERM
"$bin/mimic-record" --out "$work/run.mrec" --domain "$domain" --topics body_pose,joint_command,plant_state \
  --status-period 0 >"$work/record.log" 2>&1 &
recorder=$!
"$root/tools/launch.sh" --quiet --domain "$domain" --seconds "$seconds" --joints "$work/feasible.csv" \
  --limiter-args "--horizon 0" --run-dir "$work/run" >"$work/launch.txt" 2>&1
launch_status=$?
kill -INT "$recorder" 2>/dev/null
wait "$recorder"
recorder=""
if [ $launch_status -ne 0 ]; then
  echo "  the launch failed (status $launch_status): $(tail -n 5 "$work/launch.txt")"
  exit 1
fi
grep -hE "ticks,|[0-9]+ poses,|commands \(" "$work/run"/*.log | sed 's/^/  /'

status=0
echo "== the robot against the optimum it was played (the PD's tracking)"
"$bin/mimic-fidelity" --in "$work/run.mrec" >"$work/fidelity_optimum.txt" 2>&1 || status=1
grep -E "lag 0:|best lag" "$work/fidelity_optimum.txt" | sed 's/^ */  /'
echo "== the robot against the performer"
"$bin/mimic-fidelity" --in "$work/run.mrec" --performer "$work/joints.csv" --played "$work/feasible.csv" \
  --per-joint >"$work/fidelity_performer.txt" 2>&1 || status=1
grep -E "lag 0:|best lag|played trajectory|robot / played|playback of" "$work/fidelity_performer.txt" | sed 's/^ */  /'
[ $status -eq 0 ] || echo "  mimic-fidelity failed: $(tail -n 3 "$work"/fidelity_*.txt)"
exit $status
