#!/usr/bin/env bash
# Starts mimic's process set (or the roles named), writes each node's log to a run folder, stops
# every process it started on Ctrl-C or when the trial ends, and exits non-zero if any node failed.
#
#   tools/launch.sh [options] [ROLE ...]      roles: plant limiter ik replayer (default: all four)
#
# Options:
#   --model FILE        performer model (default: the synthetic performer calibrated at build time)
#   --trial FILE        C3D/TRC trial to replay (default: the bundled synthetic dance)
#   --joints FILE       instead of a trial: play a joint trajectory CSV (mimic-convert, mimic-concat)
#                       to the limiter and plant; roles default to plant limiter replayer (no ik).
#                       The replayer's --lead-in (default 2 s) lets the limiter move the robot to
#                       the first frame; pass --replayer-args "--lead-in 0" for a clip that starts
#                       at zero (mimic-concat --from-zero)
#   --seconds S         stop after S seconds of replay (default: the whole trial)
#   --loop              replay the trial in a loop (until Ctrl-C or --seconds)
#   --transport T       shm (one host, default) or udp (across hosts)
#   --domain N          DDS domain id (default 0)
#   --run-dir DIR       where the logs go (default runs/YYYYmmdd-HHMMSS)
#   --build-dir DIR     where the executables are (default build)
#   --noise-mm X, --occlusion F     measurement errors the replayer adds (default 0.2 mm, 0.02)
#   --ik-args "...", --limiter-args "...", --plant-args "...", --replayer-args "..."
#                       extra flags for one node (see mimic-<node> --help)
#   --quiet             no status lines on the terminal (logs only)
#   --dashboard         show the live dashboard (mimic-dashboard) instead of the nodes' status lines
#   -h, --help          this text
#
# A set split across hosts: run the roles of each host with --transport udp and the same --domain;
# cross-host latency figures then need synchronised clocks (PTP/chrony).
set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
model="" trial="" joints="" seconds="" loop=0 transport="shm" domain=0 run_dir="" quiet=0 dashboard=0
noise=0.2 occlusion=0.02
declare -A extra=([ik]="" [limiter]="" [plant]="" [replayer]="")
roles=()

usage() { sed -n '2,29p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "launch: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --model) model="${2:?--model needs a file}"; shift 2 ;;
    --trial) trial="${2:?--trial needs a file}"; shift 2 ;;
    --joints) joints="${2:?--joints needs a file}"; shift 2 ;;
    --seconds) seconds="${2:?--seconds needs a number}"; shift 2 ;;
    --loop) loop=1; shift ;;
    --transport) transport="${2:?}"; shift 2 ;;
    --domain) domain="${2:?}"; shift 2 ;;
    --run-dir) run_dir="${2:?}"; shift 2 ;;
    --build-dir) build="${2:?}"; shift 2 ;;
    --noise-mm) noise="${2:?}"; shift 2 ;;
    --occlusion) occlusion="${2:?}"; shift 2 ;;
    --ik-args) extra[ik]="${2?}"; shift 2 ;;
    --limiter-args) extra[limiter]="${2?}"; shift 2 ;;
    --plant-args) extra[plant]="${2?}"; shift 2 ;;
    --replayer-args) extra[replayer]="${2?}"; shift 2 ;;
    --quiet) quiet=1; shift ;;
    --dashboard) dashboard=1; shift ;;
    -h|--help) usage; exit 0 ;;
    plant|limiter|ik|replayer) roles+=("$1"); shift ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
if [ -n "$joints" ]; then
  [ -z "$trial" ] || die "--joints plays a joint trajectory instead of a trial: drop --trial"
  for r in "${roles[@]}"; do [ "$r" != ik ] || die "--joints: the ik has nothing to solve (no markers)"; done
  [ ${#roles[@]} -gt 0 ] || roles=(plant limiter replayer)
fi
[ ${#roles[@]} -gt 0 ] || roles=(plant limiter ik replayer)
case "$transport" in shm|udp) ;; *) die "--transport must be shm or udp, got '$transport'" ;; esac
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || die "--domain must be 0-232, got '$domain'"
[ -z "$seconds" ] || [[ "$seconds" =~ ^[0-9]+([.][0-9]+)?$ ]] || die "--seconds must be a number, got '$seconds'"

synthetic="$build/data/synthetic"
[ -n "$model" ] || model="$synthetic/performer.yaml"
[ -n "$trial" ] || trial="$synthetic/dance.c3d"
for r in "${roles[@]}"; do
  [ -x "$build/bin/mimic-$r" ] || die "$build/bin/mimic-$r is missing: build first (tools/mimic build)"
done
if [ -n "$joints" ]; then inputs=("$joints"); else inputs=("$model" "$trial"); fi
for f in "${inputs[@]}"; do
  [ -f "$f" ] || die "$f: no such file"
done
[ -n "$run_dir" ] || run_dir="$root/runs/$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run_dir" || die "cannot create $run_dir"

common=(--transport "$transport" --domain "$domain")
declare -A args
# real-time priorities (SCHED_FIFO; needs root, else the nodes say so and run normally): the PD loop
# highest and its command receipt just below it, then the replayer's clock, then ik and limiter
args[plant]="--rt-priority 80 --dds-rt-priority 75"
args[limiter]=""
args[ik]="--model $model --rt-priority 60 --strobe-correction"
if [ -n "$joints" ]; then
  args[replayer]="--joints $joints --wait 10 --rt-priority 70"
else
  args[replayer]="--trial $trial --model $model --noise-mm $noise --occlusion $occlusion --wait 10 --rt-priority 70"
fi
[ $loop -eq 1 ] && args[replayer]+=" --loop"
[ -n "$seconds" ] && args[replayer]+=" --seconds $seconds"

declare -A pid
status=0
started=()

# stop_all [GRACE]: SIGINT to every node still running (after GRACE seconds in which they may stop by
# themselves), SIGKILL to any still running 5 s later
stop_all() {
  local r grace=${1:-0}
  local deadline=$((SECONDS + grace))
  for r in "${started[@]}"; do
    while kill -0 "${pid[$r]}" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.1; done
  done
  for r in "${started[@]}"; do
    kill -0 "${pid[$r]}" 2>/dev/null && kill -INT "${pid[$r]}" 2>/dev/null
  done
  deadline=$((SECONDS + 5))
  for r in "${started[@]}"; do
    while kill -0 "${pid[$r]}" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.1; done
    if kill -0 "${pid[$r]}" 2>/dev/null; then
      echo "launch: $r did not stop on SIGINT; killing it" >&2
      kill -KILL "${pid[$r]}" 2>/dev/null
    fi
  done
}

collect() {
  local r rc
  for r in "${started[@]}"; do
    wait "${pid[$r]}"
    rc=$?
    if [ $rc -ne 0 ]; then
      echo "launch: $r exited with status $rc (log: $run_dir/$r.log)" >&2
      status=1
    fi
  done
}

# Ctrl-C in a terminal reaches the nodes too (one process group): they are given 3 s to stop on it
# before the launcher sends its own SIGINT (a node takes a second SIGINT as "leave now"); a SIGTERM
# to the launcher alone is passed on at once
on_signal() {
  echo "launch: stopping" >&2
  stop_all "$1"
  collect
  exit $status
}
trap 'on_signal 3' INT
trap 'on_signal 0' TERM

# subscribers first, the replayer last (it waits for its subscriber)
order=()
for r in plant limiter ik replayer; do
  for want in "${roles[@]}"; do [ "$want" = "$r" ] && order+=("$r"); done
done
if [ -n "$joints" ]; then what="joints $joints"; else what="model $model | trial $trial"; fi
echo "launch: $(printf '%s ' "${order[@]}")| $what | $transport domain $domain | logs $run_dir"
# the limiter has no real-time option of its own: run it under SCHED_FIFO where that is allowed
declare -A prefix=([plant]="" [limiter]="" [ik]="" [replayer]="")
if [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null 2>&1; then prefix[limiter]="chrt -f 60"; fi
for r in "${order[@]}"; do
  # shellcheck disable=SC2086
  ${prefix[$r]} "$build/bin/mimic-$r" ${args[$r]} ${extra[$r]} "${common[@]}" >"$run_dir/$r.log" 2>&1 &
  pid[$r]=$!
  started+=("$r")
  echo "$r ${pid[$r]}" >>"$run_dir/pids"
done
if [ $dashboard -eq 1 ] && [ -x "$build/bin/mimic-dashboard" ] && [ -t 1 ]; then
  # the dashboard owns the terminal (foreground); a watcher ends it when a node stops
  (
    while :; do
      for r in "${started[@]}"; do
        if ! kill -0 "${pid[$r]}" 2>/dev/null; then
          sleep 1
          [ -f "$run_dir/dashboard.pid" ] && kill -TERM "$(cat "$run_dir/dashboard.pid")" 2>/dev/null
          exit 0
        fi
      done
      sleep 0.2
    done
  ) &
  watcher=$!
  bash -c 'echo $$ >"$0"; exec "$@"' "$run_dir/dashboard.pid" "$build/bin/mimic-dashboard" "${common[@]}"
  kill "$watcher" 2>/dev/null
  wait "$watcher" 2>/dev/null
  dashboard_quit=1
elif [ $quiet -eq 0 ]; then
  logs=()
  for r in "${started[@]}"; do logs+=("$run_dir/$r.log"); done
  tail -q -n +1 -F "${logs[@]}" --pid=$$ 2>/dev/null | sed -u 's/^/  /' &
  tail_pid=$!
fi

# the run ends when the replayer ends (the trial is over), or any node dies, or on Ctrl-C (or
# when the user quits the dashboard)
while [ -z "${dashboard_quit:-}" ]; do
  alive=0
  for r in "${started[@]}"; do
    if kill -0 "${pid[$r]}" 2>/dev/null; then
      alive=$((alive + 1))
    elif [ "$r" != "replayer" ]; then
      echo "launch: $r stopped early (log: $run_dir/$r.log)" >&2
      status=1
      break 2
    else
      break 2
    fi
  done
  [ $alive -gt 0 ] || break
  sleep 0.2
done
stop_all
collect
[ -n "${tail_pid:-}" ] && kill "$tail_pid" 2>/dev/null
echo "launch: done, status $status, logs in $run_dir"
exit $status
