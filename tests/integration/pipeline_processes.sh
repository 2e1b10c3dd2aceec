# Sourced by the shell integration tests: start and stop the real pipeline's processes, one by one,
# and clean every one of them up however the test ends. Before sourcing, set:
#   bin     <build>/bin           data    <build>/data/synthetic
#   domain  the test's DDS domain work    the test's scratch folder (logs go there)
# and call pipeline_cleanup from the test's EXIT trap.

declare -A pid=()

# start ROLE: one node (plant, limiter, ik, replayer), in the background, its log in $work/ROLE.log;
# flags as tools/launch.sh gives them, without real-time priorities (a test shares the machine)
start() {
  local role=$1 args=()
  case "$role" in
    plant) args=(--rt-priority 0) ;;
    limiter) args=() ;;
    ik) args=(--model "$data/performer.yaml" --strobe-correction --rt-priority 0) ;;
    replayer) args=(--trial "$data/dance.c3d" --model "$data/performer.yaml" --loop --wait 10
                    --noise-mm 0.2 --occlusion 0.02 --rt-priority 0) ;;
    *) echo "start: unknown role $role"; return 1 ;;
  esac
  "$bin/mimic-$role" "${args[@]}" --domain "$domain" --status-period 0 >>"$work/$role.log" 2>&1 &
  pid[$role]=$!
}

# start_pipeline: the four nodes, subscribers first as tools/launch.sh starts them
start_pipeline() {
  local role
  for role in plant limiter ik replayer; do start "$role"; done
}

# stop NAME [SIGNAL]: signal a process started here (TERM by default) and wait until it is gone
# (SIGKILL after 5 s)
stop() {
  local name=$1 sig=${2:-TERM} i
  [ -n "${pid[$name]:-}" ] || return 0
  kill -"$sig" "${pid[$name]}" 2>/dev/null
  for i in $(seq 50); do kill -0 "${pid[$name]}" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "${pid[$name]}" 2>/dev/null
  wait "${pid[$name]}" 2>/dev/null
  unset "pid[$name]"
}

stop_pipeline() {
  local role
  for role in replayer ik limiter plant; do stop "$role"; done
}

# pipeline_cleanup OK: kill whatever is left; keep $work with the logs unless OK is 1
pipeline_cleanup() {
  local name f
  for name in "${!pid[@]}"; do kill -KILL "${pid[$name]}" 2>/dev/null; done
  wait 2>/dev/null
  if [ "${1:-0}" -eq 1 ]; then
    rm -rf "$work"
  else
    echo "logs kept in $work"
    for f in "$work"/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 5 "$f"; }; done
  fi
}

# check_executables NAME...: each <bin>/mimic-NAME exists, and the bundled clip and model
check_executables() {
  local exe f
  for exe in "$@"; do
    [ -x "$bin/mimic-$exe" ] || { echo "FAIL: $bin/mimic-$exe is missing"; exit 1; }
  done
  for f in "$data/performer.yaml" "$data/dance.c3d"; do
    [ -f "$f" ] || { echo "FAIL: $f is missing"; exit 1; }
  done
}
