#!/usr/bin/env bash
# tools/launch.sh as a user runs it, without a terminal:
#   1. the four roles on the bundled clip for a few seconds: exit 0, each node's status lines on the
#      launcher's output and in its log in the run folder, every node's summary at the end;
#   2. --joints FILE (a clip made by mimic-concat): plant, limiter and the replayer's joint playback
#      only, exit 0, and the plant's command count covers the file;
#   3. Ctrl-C (SIGINT to the launcher) stops every node it started, cleanly (status 0);
#   4. bad arguments exit 2 naming the problem: --joints with the ik role, a missing file, an
#      unknown role, --standby without the ik;
#   5. --standby: two iks of strengths 2 and 1; while the primary is frozen (SIGSTOP: alive to the
#      launcher, silent on DDS) the limiter goes on at the frame rate on the standby's poses, and
#      the primary takes over again when it resumes; the plant, an observer of body_pose, reads the
#      exclusive poses (its status lines give fidelity); the run ends with status 0.
#
#   launch_test.sh BUILD_DIR DOMAIN
set -uo pipefail

build="${1:?usage: launch_test.sh BUILD_DIR DOMAIN}"
domain="${2:?usage: launch_test.sh BUILD_DIR DOMAIN}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
launch="$root/tools/launch.sh"
data="$build/data/synthetic"
work="$(mktemp -d /tmp/mimic-launch-test.XXXXXX)"
export MIMIC_BUILD_DIR="$build"
fail() { echo "FAIL: $*"; exit 1; }
cleanup() {
  # nothing the launcher started may outlive the test
  for f in "$work"/*/pids; do
    [ -f "$f" ] && while read -r _ p; do kill -CONT "$p" 2>/dev/null; kill -KILL "$p" 2>/dev/null; done <"$f"
  done
  rm -rf "$work"
}
trap cleanup EXIT

# 1. the whole set on the bundled clip, 4 s (plus start-up), no terminal
sp=(--status-period 1)
timeout 90 "$launch" --seconds 4 --domain "$domain" --run-dir "$work/all" --plant-args "${sp[*]}" \
  --limiter-args "${sp[*]}" --ik-args "${sp[*]}" --replayer-args "${sp[*]}" >"$work/all.out" 2>&1
rc=$?
[ $rc -eq 0 ] || { cat "$work/all.out"; fail "launch on the bundled clip exited $rc"; }
for r in plant limiter ik replayer; do
  [ -s "$work/all/$r.log" ] || fail "no log of $r in the run folder"
  grep -q "^  mimic-$r: [0-9.]* Hz" "$work/all.out" || { cat "$work/all.out"; fail "no status line of $r on the output"; }
done
grep -q "^  mimic-plant: [0-9]* ticks, " "$work/all.out" || fail "no plant summary on the output"
grep -q "^  mimic-limiter: [0-9]* commands " "$work/all.out" || fail "no limiter summary on the output"
grep -q "^  mimic-replayer: published [0-9]* frames" "$work/all.out" || fail "no replayer summary on the output"
echo "ok: the bundled clip, every node's status and summary shown"

# 2. joint playback of a joined clip: the T-pose truth and the ROM truth with a planned transition
"$build/bin/mimic-concat" "$data/tpose_truth.csv" "$data/rom_truth.csv" --out "$work/show.csv" --seed 1 \
  >"$work/concat.out" 2>&1 || { cat "$work/concat.out"; fail "mimic-concat"; }
timeout 90 "$launch" --joints "$work/show.csv" --seconds 4 --replayer-args "--lead-in 1" --domain "$domain" \
  --run-dir "$work/joints" >"$work/joints.out" 2>&1
rc=$?
[ $rc -eq 0 ] || { cat "$work/joints.out"; fail "launch --joints exited $rc"; }
[ ! -e "$work/joints/ik.log" ] || fail "--joints started the ik"
grep -q "joint playback of" "$work/joints/replayer.log" || fail "the replayer did not play the joint file"
commands=$(sed -n 's/.* ticks, [0-9]* missed deadlines, \([0-9]*\) commands .*/\1/p' "$work/joints/plant.log")
[ -n "$commands" ] && [ "$commands" -ge 400 ] || { cat "$work/joints/plant.log"; fail "the plant got ${commands:-no} commands in 4 s at 120 Hz"; }
echo "ok: --joints played $commands commands to the plant"

# 3. Ctrl-C: the terminal sends SIGINT to the launcher's whole process group (the nodes too); the
# launcher stops all it started, each cleanly. Job control gives the launcher its own group, as a
# shell does for a foreground command (and keeps SIGINT from being ignored in the background).
mkdir -p "$work/sigint"
set -m
"$launch" --loop --domain "$domain" --run-dir "$work/sigint" --quiet >"$work/sigint.out" 2>&1 &
launcher=$!
set +m
for _ in $(seq 1 300); do
  grep -q " Hz" "$work/sigint/plant.log" 2>/dev/null && break
  sleep 0.1
done
kill -INT -- -"$launcher"
timeout 30 tail --pid="$launcher" -f /dev/null || fail "the launcher did not stop within 30 s of Ctrl-C"
wait "$launcher"
rc=$?
[ $rc -eq 0 ] || { cat "$work/sigint.out"; fail "the launcher exited $rc after Ctrl-C"; }
grep -q "exited with status" "$work/sigint.out" && { cat "$work/sigint.out"; fail "a node did not stop cleanly"; }
while read -r r p; do
  ! kill -0 "$p" 2>/dev/null || fail "$r (pid $p) still runs after Ctrl-C"
  grep -q "^mimic-$r: .*\(ticks\|commands\|poses\|published\)" "$work/sigint/$r.log" || fail "$r printed no summary"
done <"$work/sigint/pids"
echo "ok: Ctrl-C stopped every node cleanly"

# 4. bad arguments
expect_refusal() {  # expect_refusal TEXT ARGS...: exit 2 and TEXT in the message
  local text=$1
  shift
  "$launch" "$@" >"$work/bad.out" 2>&1
  local rc=$?
  [ $rc -eq 2 ] && grep -qF -- "$text" "$work/bad.out" || { cat "$work/bad.out"; fail "launch $* exited $rc"; }
}
expect_refusal "--joints: the ik has nothing to solve" --joints "$work/show.csv" ik
expect_refusal "$work/none.csv: no such file" --joints "$work/none.csv"
expect_refusal "unknown argument 'planner'" planner
expect_refusal "--standby is a second ik: name the ik role too" --standby plant limiter replayer
echo "ok: bad arguments refused with their names"

# 5. a hot standby for the ik
now_ms() { local t=${EPOCHREALTIME/./}; echo $((t / 1000)); }
wait_for() {  # wait_for SECONDS CMD...: polls CMD every 50 ms until it succeeds or SECONDS pass
  local end=$(($(now_ms) + $1 * 1000)); shift
  while ! "$@"; do [ "$(now_ms)" -lt $end ] || return 1; sleep 0.05; done
}
status_lines() {  # status_lines LOG NODE: the status lines of NODE in the standby run's LOG.log so far
  local n
  n=$(grep -c "^mimic-$2: [0-9.]* Hz" "$work/standby/$1.log" 2>/dev/null)
  echo "${n:-0}"
}
more_status_lines() { [ "$(status_lines "$1" "$2")" -ge "$3" ]; }
mkdir -p "$work/standby"
"$launch" --standby --loop --seconds 60 --domain "$domain" --run-dir "$work/standby" --quiet \
  --limiter-args "${sp[*]}" --ik-args "${sp[*]}" >"$work/standby.out" 2>&1 &
launcher=$!
wait_for 60 more_status_lines ik-standby ik 2 || { cat "$work/standby.out"; fail "the standby ik never solved"; }
grep -q "exclusive poses of strength 2" "$work/standby/ik.log" || fail "the primary ik is not exclusive of strength 2"
grep -q "exclusive poses of strength 1" "$work/standby/ik-standby.log" || fail "the standby is not of strength 1"
primary=$(awk '$1 == "ik" { p = $2 } END { print p }' "$work/standby/pids")
kill -STOP "$primary"
frozen_at=$(status_lines limiter limiter)
# the limiter's status lines while the primary is frozen: poses at the frame rate, from the standby
wait_for 30 more_status_lines limiter limiter $((frozen_at + 4)) || fail "the limiter printed no status while the primary was frozen"
kill -CONT "$primary"
rates=$(grep "^mimic-limiter: [0-9.]* Hz" "$work/standby/limiter.log" | sed -n "$((frozen_at + 2)),$((frozen_at + 4))p" |
  sed 's/^mimic-limiter: \([0-9.]*\) Hz.*/\1/')
for r in $rates; do
  awk -v r="$r" 'BEGIN { exit !(r > 50) }' ||
    { grep "^mimic-limiter:" "$work/standby/limiter.log" | tail -8; fail "the limiter ran at $r Hz on the standby (expected the frame rate, 95.8 Hz)"; }
done
# observers of body_pose see the exclusive stream too: the plant's status lines give its fidelity
grep -q "^mimic-plant: .*fidelity lag 0 RMS" "$work/standby/plant.log" ||
  { grep "^mimic-plant:" "$work/standby/plant.log" | tail -4; fail "the plant saw no body pose of the exclusive iks (no fidelity in its status)"; }
kill -TERM "$launcher"  # (a background job of a script ignores SIGINT)
timeout 30 tail --pid="$launcher" -f /dev/null || fail "the launcher did not stop within 30 s of SIGTERM"
wait "$launcher"
rc=$?
[ $rc -eq 0 ] || { cat "$work/standby.out"; fail "launch --standby exited $rc"; }
grep -q "restarted" "$work/standby.out" && { cat "$work/standby.out"; fail "a node was restarted (none died)"; }
echo "ok: --standby: the limiter went on at $(echo $rates) Hz on the standby's poses while the primary was frozen; the plant read the poses"
echo "PASS"
