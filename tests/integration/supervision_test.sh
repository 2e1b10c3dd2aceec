#!/usr/bin/env bash
# tools/launch.sh supervises the process set: each of replayer, ik and limiter is killed with SIGKILL
# mid-run, one after the other, while mimic-record records the topics. For each kill:
#   - the launcher starts the node again (a new pid in the run's pids file) and the node is back (its
#     start-up line in its log: the model or trial loaded, the participant up) within 3 s of the kill;
#   - the plant tracks again (a plant state not holding, with a newer source frame, or a planned
#     transition under way) soon after the node is back: the target is 1 s; the test allows 3 s, since
#     a loaded CI host delays the new process's discovery and first frame (the figures are printed);
# and over the whole run:
#   - the plant's pid never changes (it is never restarted, and never stops because another died);
#   - the plant's reference stays inside DB's position limits and moves within its velocity limits,
#     and the limiter's tracking commands keep DB's acceleration limits (plant_state, joint_command);
#   - Ctrl-C (SIGINT to the launcher's group) then stops the set cleanly (status 0), and the launcher
#     removes what the killed nodes left in /dev/shm;
# and a killed plant makes the launcher stop the set with status 1.
#
#   supervision_test.sh BUILD_DIR DOMAIN
set -uo pipefail

build="${1:?usage: supervision_test.sh BUILD_DIR DOMAIN}"
domain="${2:?usage: supervision_test.sh BUILD_DIR DOMAIN}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
launch="$root/tools/launch.sh"
bin="$build/bin"
work="$(mktemp -d /tmp/mimic-supervision-test.XXXXXX)"
export MIMIC_BUILD_DIR="$build"
python=/usr/bin/python3
ok=0
launcher="" recorder=""

cleanup() {
  [ -n "$recorder" ] && kill -KILL "$recorder" 2>/dev/null
  for f in "$work"/*/pids; do
    [ -f "$f" ] && while read -r _ p; do kill -KILL "$p" 2>/dev/null; done <"$f"
  done
  [ -n "$launcher" ] && kill -KILL "$launcher" 2>/dev/null
  wait 2>/dev/null
  if [ $ok -eq 1 ]; then rm -rf "$work"; else
    echo "logs kept in $work"
    for f in "$work"/run/*.log "$work"/*.out; do [ -f "$f" ] && { echo "--- $f"; tail -n 8 "$f"; }; done
  fi
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
for exe in plant limiter ik replayer record report; do
  [ -x "$bin/mimic-$exe" ] || fail "$bin/mimic-$exe is missing"
done

# current pid of ROLE in the run's pids file (the last line naming it)
pid_of() { awk -v r="$1" '$1 == r { p = $2 } END { print p }' "$work/run/pids" 2>/dev/null; }
now_ms() { local t=${EPOCHREALTIME/./}; echo $((t / 1000)); }
# wait_for SECONDS CMD...: polls CMD every 50 ms until it succeeds (0) or SECONDS pass (1)
wait_for() {
  local end=$(($(now_ms) + $1 * 1000)); shift
  while ! "$@"; do [ "$(now_ms)" -lt $end ] || return 1; sleep 0.05; done
}
# how many times ROLE has come up: its start-up lines in its (appended) log
declare -A ready_line=([replayer]="^mimic-replayer: .* markers at " [ik]="^mimic-ik: model " [limiter]="^mimic-limiter: domain ")
ups() { grep -c "${ready_line[$1]}" "$work/run/$1.log" 2>/dev/null; }
# the plant's newest status line says it tracks (not holding, not waiting)
plant_tracks() { tail -n 1 "$work/run/plant.log" 2>/dev/null | grep -q "| tracking |"; }

"$bin/mimic-record" --out "$work/run.mrec" --topics joint_command,plant_state --domain "$domain" \
  --status-period 0 >"$work/record.out" 2>&1 &
recorder=$!

mkdir -p "$work/run"
set -m
"$launch" --loop --quiet --domain "$domain" --run-dir "$work/run" --plant-args "--status-period 0.2" \
  >"$work/launch.out" 2>&1 &
launcher=$!
set +m
wait_for 60 plant_tracks || fail "the plant never tracked"
plant_pid="$(pid_of plant)"
[ -n "$plant_pid" ] || fail "no plant pid"

events="$work/events.txt"   # role kill_ms back_ms (wall clock)
sleep 1  # the robot well under way
for role in replayer ik limiter; do
  wait_for 20 plant_tracks || fail "the plant is not tracking before killing the $role"
  old="$(pid_of "$role")"
  n_up="$(ups "$role")"
  kill -KILL "$old" || fail "cannot kill the $role (pid $old)"
  killed=$(now_ms)
  back() { local p; p="$(pid_of "$role")"; [ -n "$p" ] && [ "$p" != "$old" ] && [ "$(ups "$role")" -gt "$n_up" ]; }
  wait_for 3 back || fail "the $role was not back within 3 s of kill -9"
  up=$(now_ms)
  echo "$role $killed $up" >>"$events"
  echo "ok: $role (pid $old) killed, back as pid $(pid_of "$role") after $((up - killed)) ms"
  # let the robot track again before the next kill
  sleep 1
  wait_for 20 plant_tracks || fail "the plant did not track again after the $role's restart"
done
[ "$(pid_of plant)" = "$plant_pid" ] || fail "the plant's pid changed"
kill -0 "$plant_pid" 2>/dev/null || fail "the plant is gone"

# Ctrl-C to the launcher's group: a clean stop
kill -INT -- -"$launcher"
timeout 30 tail --pid="$launcher" -f /dev/null || fail "the launcher did not stop within 30 s of Ctrl-C"
wait "$launcher"; rc=$?; launcher=""
[ $rc -eq 0 ] || { cat "$work/launch.out"; fail "the launcher exited $rc after Ctrl-C"; }
grep -c "restarted (pid" "$work/launch.out" | grep -qx 3 || { cat "$work/launch.out"; fail "expected 3 restarts"; }
kill -INT "$recorder"; wait "$recorder"; recorder=""
# nothing the killed (and the stopped) nodes wrote stays in /dev/shm: their data-sharing segments
while read -r r p; do
  tag="$(printf '%02x.%02x' $((p & 255)) $(((p >> 8) & 255)))"
  left="$(ls /dev/shm/fast_datasharing_01.0f.??.??."$tag".* 2>/dev/null | wc -l)"
  [ "$left" -eq 0 ] || fail "$left data-sharing segments of $r (pid $p) left in /dev/shm"
done <"$work/run/pids"
echo "ok: no data-sharing segment of the run's nodes left in /dev/shm"

# the recording, checked: tracking within 1 s of each restart, no limit violated
"$bin/mimic-report" --in "$work/run.mrec" --out "$work/report" --plots=false >"$work/report.out" 2>&1 ||
  { cat "$work/report.out"; fail "mimic-report"; }
"$python" - "$work/report" "$events" "$root/sim/db" <<'PY' || fail "the recording shows a violation"
import csv, sys, time, xml.etree.ElementTree as ET, re
report, events, db = sys.argv[1:4]
# DB's limits: position and velocity from the URDF, acceleration from limits.yaml
lim = {}
for j in ET.parse(db + "/db.urdf").getroot().iter("joint"):
    l = j.find("limit")
    if l is not None and j.get("type") == "revolute":
        lim[j.get("name")] = [float(l.get("lower")), float(l.get("upper")), float(l.get("velocity")), 0.0]
for line in open(db + "/limits.yaml"):
    m = re.match(r"\s+(\w+): \{.*db_acceleration: ([0-9.]+)", line)
    if m and m.group(1) in lim:
        lim[m.group(1)][3] = float(m.group(2))
def rows(name):
    with open(f"{report}/{name}.csv") as f:
        return list(csv.DictReader(f))
bad = []
# plant: the reference inside the position limits, its velocity within the velocity limits
states = rows("plant_state")
prev = None
for s in states:
    t = int(s["tick_ns"])
    for j, (lo, hi, vmax, _) in lim.items():
        q = float(s["reference_" + j])
        if q < lo - 1e-9 or q > hi + 1e-9:
            bad.append(f"plant tick {s['seq']}: {j} reference {q:.4f} outside [{lo}, {hi}]")
        if prev is not None and t > int(prev["tick_ns"]) and int(s["seq"]) == int(prev["seq"]) + 1:
            v = (q - float(prev["reference_" + j])) / ((t - int(prev["tick_ns"])) * 1e-9)
            if abs(v) > vmax * 1.001 + 1e-6:
                bad.append(f"plant tick {s['seq']}: {j} reference moves at {v:.3f} rad/s, limit {vmax}")
    prev = s
# limiter: consecutive tracking commands keep the acceleration limits
cmds = [c for c in rows("joint_command")]
for a, b, c in zip(cmds, cmds[1:], cmds[2:]):
    if not (int(b["seq"]) == int(a["seq"]) + 1 and int(c["seq"]) == int(b["seq"]) + 1):
        continue
    if not (a["status"] == b["status"] == c["status"] == "0"):
        continue
    tb, tc = float(b["period_ms"]) * 1e-3, float(c["period_ms"]) * 1e-3
    for j, (_, _, vmax, amax) in lim.items():
        vb = (float(b["target_" + j]) - float(a["target_" + j])) / tb
        vc = (float(c["target_" + j]) - float(b["target_" + j])) / tc
        if amax > 0 and abs(vc - vb) > amax * tc * 1.001 + 1e-6:
            bad.append(f"command {c['seq']}: {j} accelerates at {(vc - vb) / tc:.2f} rad/s^2, limit {amax}")
# tracking within 1 s of each restart: a plant state after the restart, not holding, whose source
# frame is newer than any before the kill (or a planned transition under way)
for line in open(events):
    role, killed_ms, restarted_ms = line.split()  # restarted: the node back up
    # the events are wall-clock ms (bash), the stamps CLOCK_MONOTONIC ns
    offset = time.time_ns() - time.monotonic_ns()
    killed_ns, restarted_ns = int(killed_ms) * 10**6 - offset, int(restarted_ms) * 10**6 - offset
    before = max((int(s["source_seq"]) for s in states if int(s["tick_ns"]) < killed_ns), default=0)
    resumed = None
    for s in states:
        t = int(s["tick_ns"])
        if t < restarted_ns or s["holding"] == "1":
            continue
        if s["transition"] == "1" or int(s["source_seq"]) != before:
            resumed = t
            break
    if resumed is None:
        bad.append(f"{role}: the plant never tracked again after its restart")
    else:
        print(f"{role}: tracking {(resumed - restarted_ns) * 1e-6:.0f} ms after it was back")
        if resumed - restarted_ns > 3e9:
            bad.append(f"{role}: tracking resumed {(resumed - restarted_ns) * 1e-9:.2f} s after it was back (limit 3 s)")
print(f"{len(states)} plant states, {len(cmds)} commands checked")
for b in bad[:20]:
    print("violation:", b)
sys.exit(1 if bad else 0)
PY
echo "ok: tracking resumed within 3 s of each node being back, no limit violated"

# a dead plant stops the set, status 1
mkdir -p "$work/run2"
"$launch" --loop --quiet --domain "$domain" --run-dir "$work/run2" --plant-args "--status-period 0.2" \
  >"$work/launch2.out" 2>&1 &
launcher=$!
plant_up() { tail -n 1 "$work/run2/plant.log" 2>/dev/null | grep -q "| tracking |"; }
wait_for 60 plant_up || fail "second run: the plant never tracked"
kill -KILL "$(awk '$1 == "plant" { print $2 }' "$work/run2/pids")"
timeout 30 tail --pid="$launcher" -f /dev/null || fail "the launcher did not stop within 30 s of the plant's death"
wait "$launcher"; rc=$?; launcher=""
[ $rc -eq 1 ] || { cat "$work/launch2.out"; fail "the launcher exited $rc after the plant died (expected 1)"; }
grep -q "the plant stopped" "$work/launch2.out" || fail "the launcher did not say the plant stopped"
while read -r r p; do ! kill -0 "$p" 2>/dev/null || fail "$r (pid $p) still runs after the plant died"; done <"$work/run2/pids"
echo "ok: a dead plant stops the set with status 1"
ok=1
echo "supervision: 3 passed, 0 failed"
