#!/usr/bin/env bash
# mimic-dashboard under tmux while the real pipeline runs (mimic-plant, mimic-limiter, mimic-ik,
# mimic-replayer on the bundled synthetic clip), checked on the captured screen text:
#   1. started before the pipeline, it shows the nodes as not seen;
#   2. with the pipeline running, every field is filled with live values (no "--" left, every stream
#      has a rate, all seven latency stages come from mimic/latency, all four nodes alive);
#   3. after the ik is killed (SIGKILL) it shows the ik as GONE and the limiter HOLDING;
#   4. after the ik is restarted it shows it alive again (back 1), the limiter tracking, and the
#      restart of the pose numbers;
#   5. after the whole pipeline is stopped and started again, every stream shows a restart and every
#      field is filled again;
#   6. a resize of the window redraws at the new size (SIGWINCH);
#   7. 'q' ends it with status 0;
#   8. with stdout not a terminal it prints one summary line per second.
#
#   dashboard_tmux_test.sh BUILD_DIR DOMAIN        (exit 77: tmux missing, the test is skipped)
set -uo pipefail

build="${1:?usage: dashboard_tmux_test.sh BUILD_DIR DOMAIN}"
domain="${2:?usage: dashboard_tmux_test.sh BUILD_DIR DOMAIN}"
bin="$build/bin"
data="$build/data/synthetic"
timeout_s=60  # bound on each wait for the screen to show a state (the machine may be loaded)

command -v tmux >/dev/null || { echo "SKIP: tmux is not installed (Debian package tmux)"; exit 77; }
work="$(mktemp -d /tmp/mimic-dashboard-test.XXXXXX)"
# shellcheck source=pipeline_processes.sh
source "$(dirname "${BASH_SOURCE[0]}")/pipeline_processes.sh"
check_executables dashboard plant limiter ik replayer

sock="mimic-dashboard-test-$$"
ok=0
cleanup() {
  tmux -L "$sock" kill-server 2>/dev/null
  pipeline_cleanup $ok
}
trap cleanup EXIT
trap 'exit 1' INT TERM

screen() { tmux -L "$sock" capture-pane -p -t dash 2>/dev/null; }

fail() {
  echo "FAIL: $*"
  echo "--- the screen:"
  screen
  exit 1
}

# wait_for "what" CHECK [ARGS]: until CHECK succeeds on the screen, or fail after $timeout_s
wait_for() {
  local what=$1
  shift
  local deadline=$((SECONDS + timeout_s))
  until "$@"; do
    [ $SECONDS -lt $deadline ] || fail "no $what within ${timeout_s} s"
    sleep 0.25
  done
  echo "ok: $what"
}

# checks on the screen text
shows() { screen | grep -q -- "$1"; }
# the value of column N of the row of TOPIC
column_of() { screen | awk -v t="$1" -v n="$2" '$1 == t { print $n; exit }'; }
rate_above_zero() { awk -v r="$(column_of "$1" 2)" 'BEGIN { exit !(r > 0) }'; }
restarts_at_least() { awk -v r="$(column_of "$1" 6)" -v m="$2" 'BEGIN { exit !(r >= m) }'; }
streams=(mimic/markers mimic/body_pose mimic/joint_command mimic/plant_state mimic/latency)
all_filled() {
  local s
  screen | grep -q -- '--' && return 1
  shows "nodes:  replayer alive.*  ik alive.*  limiter alive.*  plant alive" || return 1
  shows "limiter  tracking" || return 1
  shows "fidelity robot vs performer, last [0-9]* s: lag 0 RMS [0-9.]* deg" || return 1
  for s in "${streams[@]}"; do rate_above_zero "$s" || return 1; done
  # every stage's row takes its numbers from mimic/latency (the whole chain)
  [ "$(screen | grep -cE '^(capture->publish|publish->ik start|ik solve|ik done->limiter done|limiter->plant receive|receive->PD apply|end to end) .* latency ')" -eq 7 ]
}
all_restarted() {
  local s
  for s in "${streams[@]}"; do restarts_at_least "$s" 1 || return 1; done
}
all_gone() { shows "replayer GONE.*ik GONE.*limiter GONE.*plant GONE"; }
ik_gone_and_holding() { shows "  ik GONE" && shows "limiter  HOLDING"; }
ik_back() { shows "  ik alive (back 1)" && shows "limiter  tracking" && rate_above_zero mimic/body_pose &&
            restarts_at_least mimic/body_pose 1; }
# the dashboard's exit status, written by the pane's shell (tmux 3.3 may leave the pane's process a
# zombie without a status)
ended() { [ -s "$work/dashboard.status" ]; }

# 1. the dashboard first, in a 160x45 window; the pane's shell keeps its exit status
tmux -L "$sock" -f /dev/null new-session -d -s dash -x 160 -y 45 \
  "$bin/mimic-dashboard --domain $domain --refresh 5; echo \$? >$work/dashboard.status; sleep 600" ||
  fail "tmux did not start"
wait_for "dashboard before the pipeline, nodes not seen" shows "replayer not seen  ik not seen  limiter not seen  plant not seen"

# 2. the pipeline
start_pipeline
wait_for "every field filled with live values" all_filled
shows "cross-host figures need synchronised" || fail "no note on cross-host clocks"
screen >"$work/screen-running.txt"

# 3. the ik dies
stop ik KILL
wait_for "ik shown GONE and the limiter HOLDING" ik_gone_and_holding
shows "replayer alive" && shows "limiter alive" && shows "plant alive" || fail "other nodes not shown alive"

# 4. the ik comes back
start ik
wait_for "ik back, limiter tracking, pose numbers restarted" ik_back
wait_for "every field filled after the ik's restart" all_filled

# 5. the whole pipeline restarts
stop_pipeline
wait_for "all nodes shown GONE" all_gone
start_pipeline
wait_for "every stream's numbers restarted" all_restarted
wait_for "every field filled after the pipeline's restart" all_filled

# 6. resize
tmux -L "$sock" resize-window -t dash -x 120 -y 40
wait_for "redrawn at 120x40 after the resize" shows "  120x40  "
[ "$(screen | awk '{ if (length($0) > 120) n++ } END { print n + 0 }')" -eq 0 ] || fail "lines wider than 120"

# 7. 'q' quits, status 0
tmux -L "$sock" send-keys -t dash q
wait_for "dashboard ended by 'q'" ended
status="$(cat "$work/dashboard.status")"
[ "$status" = "0" ] || fail "dashboard exit status $status after 'q'"

# 8. not a terminal: one summary line per second, with live values
"$bin/mimic-dashboard" --domain "$domain" --duration 4.5 >"$work/lines.txt" 2>"$work/lines.err" </dev/null ||
  fail "dashboard --duration failed: $(cat "$work/lines.err")"
lines=$(wc -l <"$work/lines.txt")
[ "$lines" -eq 4 ] || fail "$lines summary lines in 4.5 s, expected 4: $(cat "$work/lines.txt")"
grep -q $'\x1b' "$work/lines.txt" && fail "escape sequences in the summary lines"
tail -n 1 "$work/lines.txt" | grep -qE "Hz markers [1-9][0-9.]* pose [1-9][0-9.]* cmd [1-9][0-9.]* plant [1-9][0-9.]*" ||
  fail "last summary line without live rates: $(tail -n 1 "$work/lines.txt")"
tail -n 1 "$work/lines.txt" | grep -q "nodes replayer:alive ik:alive limiter:alive plant:alive" ||
  fail "last summary line without the live nodes: $(tail -n 1 "$work/lines.txt")"
echo "ok: summary lines when stdout is not a terminal"

stop_pipeline
ok=1
echo "PASS: dashboard under tmux"
