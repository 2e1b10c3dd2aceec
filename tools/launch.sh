#!/usr/bin/env bash
# Starts mimic's process set (or the roles named), writes each node's log to a run folder, stops
# every process it started on Ctrl-C or when the trial ends, and exits non-zero if any node failed.
#
# Supervision: a node other than the plant that dies (a crash, kill -9, a non-zero exit) is started
# again after a back-off (0.5 s, doubling to 4 s) while the robot holds its posture, at most
# --max-restarts times per node in 60 s (then the set stops, status 1); the replayer starts its trial
# again from the beginning, and the limiter ramps (or plans a transition) from where DB stands. The
# plant is never restarted: when it dies the launcher stops the set and exits 1 (a real robot would
# be in its own safe stop). --no-respawn turns supervision off: any node that dies ends the run.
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
#   --peers LIST        with udp: discover by unicast to these hosts (comma-separated IPv4[:PORT], e.g.
#                       every host of the set) instead of multicast; writes the run's QoS file. Each
#                       node names a peer at which no participant is discovered within 5 s, and a
#                       peer port or participant of another domain (shown here also with --quiet)
#   --domain N          DDS domain id (default 0)
#   --run-dir DIR       where the logs go (default runs/YYYYmmdd-HHMMSS)
#   --build-dir DIR     where the executables are (default build)
#   --noise-mm X, --occlusion F     measurement errors the replayer adds (default 0.2 mm, 0.02)
#   --ik-args "...", --limiter-args "...", --plant-args "...", --replayer-args "..."
#                       extra flags for one node (see mimic-<node> --help)
#   --quiet             no status lines on the terminal (logs only)
#   --dashboard         show the live dashboard (mimic-dashboard) instead of the nodes' status lines
#   --no-respawn        a node that dies is not started again: the run ends (status 1)
#   --max-restarts N    restarts of one node within 60 s before the launcher gives up (default 5)
#   --standby           a hot standby for the ik: a second mimic-ik (role ik-standby, log
#                       ik-standby.log) solves every frame too; both write mimic/body_pose with
#                       exclusive ownership (strengths 2 and 1) and the limiter follows the stronger
#                       live one, so killing the ik hands over within about 30 ms (its deadline).
#                       mimic's observers of body_pose (the dashboard, mimic-record, the plant's
#                       fidelity) read either ownership; another subscriber must ask for EXCLUSIVE
#                       ownership to see the poses in this mode (shared readers match no exclusive writer)
#   --secure [DIR]      DDS Security (authentication, access control, encryption): every node (and
#                       the dashboard) loads its certificate and permissions from DIR, made there by
#                       tools/security/make_certs.sh if absent (default <build dir>/security); a set
#                       across hosts needs the same DIR on every host
#   -h, --help          this text
#
# A set split across hosts: run the roles of each host with --transport udp and the same --domain;
# cross-host latency figures then need synchronised clocks (PTP/chrony).
set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
model="" trial="" joints="" seconds="" loop=0 transport="shm" domain=0 run_dir="" quiet=0 dashboard=0
noise=0.2 occlusion=0.02 respawn=1 max_restarts=5 peers="" secure=0 secure_dir="" standby=0
declare -A extra=([ik]="" [limiter]="" [plant]="" [replayer]="" [ik-standby]="")
# the executable of each role (the standby is a second mimic-ik)
declare -A exe=([plant]=plant [limiter]=limiter [ik]=ik [replayer]=replayer [ik-standby]=ik)
roles=()

# the comment block at the top of this file
usage() { sed -n '2,/^[^#]/p' "${BASH_SOURCE[0]}" | sed '/^[^#]/d; s/^# \{0,1\}//'; }
die() { echo "launch: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --model) model="${2:?--model needs a file}"; shift 2 ;;
    --trial) trial="${2:?--trial needs a file}"; shift 2 ;;
    --joints) joints="${2:?--joints needs a file}"; shift 2 ;;
    --seconds) seconds="${2:?--seconds needs a number}"; shift 2 ;;
    --loop) loop=1; shift ;;
    --transport) transport="${2:?}"; shift 2 ;;
    --peers) peers="${2:?--peers needs a list of hosts}"; shift 2 ;;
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
    --no-respawn) respawn=0; shift ;;
    --max-restarts) max_restarts="${2:?--max-restarts needs a number}"; shift 2 ;;
    --standby) standby=1; shift ;;
    --secure)
      secure=1
      case "${2:-}" in ""|-*|plant|limiter|ik|replayer) shift ;; *) secure_dir="$2"; shift 2 ;; esac ;;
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
if [ $standby -eq 1 ]; then
  [ -z "$joints" ] || die "--standby is a second ik: there is none with --joints"
  has_ik=0
  for r in "${roles[@]}"; do [ "$r" != ik ] || has_ik=1; done
  [ $has_ik -eq 1 ] || die "--standby is a second ik: name the ik role too"
  roles+=(ik-standby)
fi
case "$transport" in shm|udp) ;; *) die "--transport must be shm or udp, got '$transport'" ;; esac
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || die "--domain must be 0-232, got '$domain'"
[[ "$max_restarts" =~ ^[0-9]+$ ]] || die "--max-restarts must be a whole number, got '$max_restarts'"
[ -z "$seconds" ] || [[ "$seconds" =~ ^[0-9]+([.][0-9]+)?$ ]] || die "--seconds must be a number, got '$seconds'"

synthetic="$build/data/synthetic"
[ -n "$model" ] || model="$synthetic/performer.yaml"
[ -n "$trial" ] || trial="$synthetic/dance.c3d"
for r in "${roles[@]}"; do
  [ -x "$build/bin/mimic-${exe[$r]}" ] || die "$build/bin/mimic-${exe[$r]} is missing: build first (tools/mimic build)"
done
if [ -n "$joints" ]; then inputs=("$joints"); else inputs=("$model" "$trial"); fi
for f in "${inputs[@]}"; do
  [ -f "$f" ] || die "$f: no such file"
done
[ -n "$run_dir" ] || run_dir="$root/runs/$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run_dir" || die "cannot create $run_dir"

if [ -n "$peers" ]; then
  [ "$transport" = udp ] || die "--peers goes with --transport udp"
  IFS=, read -r -a peer_list <<<"$peers"
  /usr/bin/python3 "$root/tools/qos_with_peers.py" "${MIMIC_QOS_FILE:-$root/nodes/qos/mimic_qos.xml}" \
    "$run_dir/mimic_qos.xml" "${peer_list[@]}" || die "--peers '$peers': see above"
  export MIMIC_QOS_FILE="$run_dir/mimic_qos.xml"
fi
if [ $secure -eq 1 ]; then
  [ -n "$secure_dir" ] || secure_dir="$build/security"
  bash "$root/tools/security/make_certs.sh" "$secure_dir" >"$run_dir/make_certs.log" 2>&1 ||
    die "--secure: cannot make the security files in $secure_dir (see $run_dir/make_certs.log)"
  export MIMIC_SECURITY_DIR="$(cd "$secure_dir" && pwd)"
fi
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
if [ $standby -eq 1 ]; then
  args[ik-standby]="${args[ik]} --ownership-strength 1"
  args[ik]+=" --ownership-strength 2"
  args[limiter]+=" --exclusive-poses"
  extra[ik-standby]="${extra[ik]}"
fi
[ $loop -eq 1 ] && args[replayer]+=" --loop"
[ -n "$seconds" ] && args[replayer]+=" --seconds $seconds"

declare -A pid reaped restarts_at due
status=0
started=()
dash_pid=""

# deciseconds on the monotonic-enough wall clock (for back-off deadlines)
now_ds() { local t=${EPOCHREALTIME/./}; echo $((t / 100000)); }

# stop_all [GRACE]: SIGINT to every node still running (after GRACE seconds in which they may stop by
# themselves), SIGKILL to any still running 5 s later
stop_all() {
  local r grace=${1:-0}
  local deadline=$((SECONDS + grace))
  for r in "${started[@]}"; do
    [ -n "${reaped[$r]:-}" ] && continue
    while kill -0 "${pid[$r]}" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.1; done
  done
  for r in "${started[@]}"; do
    [ -n "${reaped[$r]:-}" ] && continue
    kill -0 "${pid[$r]}" 2>/dev/null && kill -INT "${pid[$r]}" 2>/dev/null
  done
  deadline=$((SECONDS + 5))
  for r in "${started[@]}"; do
    [ -n "${reaped[$r]:-}" ] && continue
    while kill -0 "${pid[$r]}" 2>/dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.1; done
    if kill -0 "${pid[$r]}" 2>/dev/null; then
      echo "launch: $r did not stop on SIGINT; killing it" >&2
      kill -KILL "${pid[$r]}" 2>/dev/null
    fi
  done
}

# collect: the exit status of every node not yet reaped
collect() {
  local r rc
  for r in "${started[@]}"; do
    [ -n "${reaped[$r]:-}" ] && continue
    wait "${pid[$r]}"
    rc=$?
    reaped[$r]=1
    if [ $rc -ne 0 ]; then
      echo "launch: $r exited with status $rc (log: $run_dir/$r.log)" >&2
      status=1
    fi
  done
}

# clean_shm: what Fast DDS leaves in /dev/shm when a node dies without closing its participant (a
# crash, kill -9), for this run's nodes only: their data-sharing segments (named after the writer's
# GUID, whose bytes 4-5 are the low 16 bits of the writer's pid, little-endian), then the transport's
# zombie ports and segments (those no live process holds: `fastdds shm clean`)
clean_shm() {
  local r p f removed=0
  [ -d /dev/shm ] && [ -f "$run_dir/pids" ] || return 0
  while read -r r p; do
    kill -0 "$p" 2>/dev/null && continue
    local tag
    tag="$(printf '%02x.%02x' $((p & 255)) $(((p >> 8) & 255)))"
    for f in /dev/shm/fast_datasharing_01.0f.??.??."$tag".*; do  # (vendor 01.0f: eProsima)
      [ -e "$f" ] || continue
      rm -f "$f" && removed=$((removed + 1))
    done
  done <"$run_dir/pids"
  if command -v fastdds >/dev/null 2>&1; then fastdds shm clean >/dev/null 2>&1; fi
  # the shared-memory transport's port files of this run's domain (ports 7400 + 250 domain + 0-249,
  # as RTPS maps them), once no process maps them
  local base=$((7400 + 250 * domain)) port name mapped
  mapped="$(cat /proc/[0-9]*/maps 2>/dev/null | grep -o 'fastrtps_port[0-9]*' | sort -u)"
  for f in /dev/shm/fastrtps_port* /dev/shm/sem.fastrtps_port*; do
    [ -e "$f" ] || continue
    name="$(basename "$f")"
    port="${name#sem.}"; port="${port#fastrtps_port}"; port="${port%%[!0-9]*}"
    [ -n "$port" ] && [ "$port" -ge $base ] && [ "$port" -lt $((base + 250)) ] || continue
    echo "$mapped" | grep -qx "fastrtps_port$port" && continue
    rm -f "$f" && removed=$((removed + 1))
  done
  [ $removed -eq 0 ] || echo "launch: removed $removed files the stopped nodes left in /dev/shm" >&2
}

stop_dashboard() {
  if [ -n "$dash_pid" ] && kill -0 "$dash_pid" 2>/dev/null; then
    kill -TERM "$dash_pid" 2>/dev/null
    wait "$dash_pid" 2>/dev/null
  fi
}

# Ctrl-C in a terminal reaches the nodes too (one process group): they are given 3 s to stop on it
# before the launcher sends its own SIGINT (a node takes a second SIGINT as "leave now"); a SIGTERM
# to the launcher alone is passed on at once
on_signal() {
  echo "launch: stopping" >&2
  stop_all "$1"
  collect
  stop_dashboard
  clean_shm
  exit $status
}
trap 'on_signal 3' INT
trap 'on_signal 0' TERM

# subscribers first, the replayer last (it waits for its subscriber)
order=()
for r in plant limiter ik ik-standby replayer; do
  for want in "${roles[@]}"; do [ "$want" = "$r" ] && order+=("$r"); done
done
if [ -n "$joints" ]; then what="joints $joints"; else what="model $model | trial $trial"; fi
echo "launch: $(printf '%s ' "${order[@]}")| $what | $transport domain $domain${MIMIC_SECURITY_DIR:+ | DDS Security $MIMIC_SECURITY_DIR} | logs $run_dir"
# the limiter has no real-time option of its own: run it under SCHED_FIFO where that is allowed
declare -A prefix=([plant]="" [limiter]="" [ik]="" [replayer]="" [ik-standby]="")
if [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null 2>&1; then prefix[limiter]="chrt -f 60"; fi

# start_node ROLE: (re)starts one node, its output appended to its log; "ROLE PID" goes to the pids file
start_node() {
  local r=$1
  # shellcheck disable=SC2086
  ${prefix[$r]} "$build/bin/mimic-${exe[$r]}" ${args[$r]} ${extra[$r]} "${common[@]}" >>"$run_dir/$r.log" 2>&1 &
  pid[$r]=$!
  unset "reaped[$r]"
  echo "$r ${pid[$r]}" >>"$run_dir/pids"
}
for r in "${order[@]}"; do
  start_node "$r"
  started+=("$r")
done
if [ $dashboard -eq 1 ] && [ -x "$build/bin/mimic-dashboard" ] && [ -t 1 ]; then
  # the dashboard reads the terminal (a script has no job control: it stays in the terminal's
  # foreground group) while this shell supervises the nodes
  exec 3<&0
  "$build/bin/mimic-dashboard" "${common[@]}" <&3 &
  dash_pid=$!
  echo "$dash_pid" >"$run_dir/dashboard.pid"
elif [ $quiet -eq 0 ]; then
  logs=()
  for r in "${started[@]}"; do logs+=("$run_dir/$r.log"); done
  tail -q -n +1 -F "${logs[@]}" --pid=$$ 2>/dev/null | sed -u 's/^/  /' &
  tail_pid=$!
fi
if [ -n "$peers" ] && { [ $quiet -eq 1 ] || [ -n "$dash_pid" ]; }; then
  # what the nodes find about the --peers (nodes/peer_watch.h) is said here too: a peer with no
  # participant after 5 s, a domain mismatch, a late discovery
  peer_logs=()
  for r in "${started[@]}"; do peer_logs+=("$run_dir/$r.log"); done
  tail -q -n +1 -F "${peer_logs[@]}" --pid=$$ 2>/dev/null |
    grep --line-buffered -E ": (no participant discovered at|peer .*: (domain mismatch|port)|participant '.*' (at .*: domain mismatch|discovered at))" |
    sed -u 's/^/launch: /' >&2 &
  peer_tail_pid=$!
fi

# The run ends when the replayer ends by itself (the trial is over), the plant dies, a node dies once
# too often (or at all with --no-respawn), the user quits the dashboard, or on Ctrl-C.
ended=""
while [ -z "$ended" ]; do
  if [ -n "$dash_pid" ] && ! kill -0 "$dash_pid" 2>/dev/null; then ended="the dashboard was closed"; break; fi
  alive=0
  for r in "${started[@]}"; do
    if [ -n "${due[$r]:-}" ]; then
      # dead, waiting for its back-off to pass
      alive=$((alive + 1))
      if [ "$(now_ds)" -ge "${due[$r]}" ]; then
        unset "due[$r]"
        start_node "$r"
        echo "launch: $r restarted (pid ${pid[$r]})" >&2
      fi
      continue
    fi
    if kill -0 "${pid[$r]}" 2>/dev/null; then
      alive=$((alive + 1))
      continue
    fi
    wait "${pid[$r]}"
    rc=$?
    reaped[$r]=1
    if [ "$r" = replayer ] && [ $rc -eq 0 ]; then ended="the trial is over"; break; fi
    if [ "$r" = plant ]; then
      echo "launch: the plant stopped (status $rc; log: $run_dir/plant.log): stopping the set" >&2
      status=1; ended="the plant stopped"; break
    fi
    if [ $respawn -eq 0 ]; then
      echo "launch: $r stopped early (status $rc; log: $run_dir/$r.log)" >&2
      status=1; ended="$r stopped"; break
    fi
    # restarts of this node within the last 60 s
    recent=""
    n=0
    for t in ${restarts_at[$r]:-}; do
      if [ $((SECONDS - t)) -lt 60 ]; then recent+=" $t"; n=$((n + 1)); fi
    done
    if [ $n -ge "$max_restarts" ]; then
      echo "launch: $r died $((n + 1)) times within 60 s (status $rc; log: $run_dir/$r.log): giving up, stopping the set" >&2
      status=1; ended="$r died too often"; break
    fi
    restarts_at[$r]="$recent $SECONDS"
    delay=$((5 << n))            # deciseconds: 0.5 s, 1 s, 2 s, then 4 s
    [ $delay -le 40 ] || delay=40
    due[$r]=$(($(now_ds) + delay))
    echo "launch: $r died (status $rc; log: $run_dir/$r.log): restarting in $((delay / 10)).$((delay % 10)) s" >&2
    alive=$((alive + 1))
  done
  [ -n "$ended" ] && break
  [ $alive -gt 0 ] || break
  sleep 0.1
done
if [ -n "$dash_pid" ] && kill -0 "$dash_pid" 2>/dev/null; then
  sleep 1  # the dashboard's last view of the run
  stop_dashboard
fi
stop_all
collect
clean_shm
[ -n "${tail_pid:-}" ] && kill "$tail_pid" 2>/dev/null
[ -n "${peer_tail_pid:-}" ] && kill "$peer_tail_pid" 2>/dev/null
echo "launch: done (${ended:-all nodes stopped}), status $status, logs in $run_dir"
exit $status
