#!/usr/bin/env bash
# mimic-record and mimic-report on the real pipeline (mimic-plant, mimic-limiter, mimic-ik,
# mimic-replayer on the bundled synthetic clip):
#   1. the recorder is killed (SIGKILL) while recording, and a partial record is left at the end of
#      the file as a crash in the middle of a write leaves it: the file still reads, up to its last
#      whole record, and says how many bytes it ignored;
#   2. --append cuts the partial record off and adds a second session;
#   3. the report writes the CSV tables, every plot and an index.html that shows them, with the
#      samples of both sessions.
#
#   record_report_test.sh BUILD_DIR DOMAIN
set -uo pipefail

build="${1:?usage: record_report_test.sh BUILD_DIR DOMAIN}"
domain="${2:?usage: record_report_test.sh BUILD_DIR DOMAIN}"
bin="$build/bin"
data="$build/data/synthetic"
timeout_s=60  # bound on each wait for the pipeline or the recorder to reach a state

work="$(mktemp -d /tmp/mimic-record-test.XXXXXX)"
# shellcheck source=pipeline_processes.sh
source "$(dirname "${BASH_SOURCE[0]}")/pipeline_processes.sh"
check_executables record report plant limiter ik replayer
[ -x /usr/bin/python3 ] && /usr/bin/python3 -c "import matplotlib" 2>/dev/null ||
  { echo "FAIL: /usr/bin/python3 with matplotlib (Debian python3-matplotlib) is needed"; exit 1; }

ok=0
trap 'pipeline_cleanup $ok' EXIT
trap 'exit 1' INT TERM

fail() { echo "FAIL: $*"; exit 1; }
rec="$work/run.mrec"

# the recorder's newest status line has every topic recording
recording_all() {
  local line
  line="$(grep '^mimic-record: [0-9.]* s,' "$work/record.log" | tail -n 1)"
  for t in markers body_pose joint_command plant_state latency model; do
    echo "$line" | grep -qE " $t [1-9][0-9]*( |,)" || return 1
  done
}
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
# the number of samples --info reports for TOPIC
samples_of() { awk -v t="$2" '$1 == t { print $(NF - 1) }' "$1"; }

# 1. record the running pipeline, then crash the recorder
start_pipeline
"$bin/mimic-record" --out "$rec" --domain "$domain" --status-period 0.5 >"$work/record.log" 2>&1 &
pid[record]=$!
wait_for "the recorder receiving every topic" recording_all
sleep 2  # a few seconds of the pipeline on record
stop record KILL
printf '\xc8\x00\x00\x00\x01\x02\x03\x04\x03\x00\x00\x09\x09' >>"$rec"  # a record cut short: 13 bytes
"$bin/mimic-report" --in "$rec" --info >"$work/info1.txt" || fail "--info on the crashed recording"
cat "$work/info1.txt"
grep -q "1 sessions" "$work/info1.txt" || fail "not 1 session"
grep -q "ignored 13 bytes at the end" "$work/info1.txt" || fail "the partial record not reported"
for t in mimic/markers mimic/body_pose mimic/joint_command mimic/plant_state mimic/latency mimic/model; do
  n="$(samples_of "$work/info1.txt" "$t")"
  [ "${n:-0}" -gt 0 ] || fail "no samples of $t in the crashed recording"
done
echo "ok: the crashed recording reads up to its last whole record"

# 2. append a second session (long enough for discovery after the crash: a few seconds on shm)
"$bin/mimic-record" --out "$rec" --append --domain "$domain" --duration 6 --status-period 0 >"$work/record2.log" 2>&1 ||
  fail "--append: $(cat "$work/record2.log")"
grep -q "cut 13 bytes of a partial record" "$work/record2.log" || fail "--append did not cut the partial record"
"$bin/mimic-report" --in "$rec" --info >"$work/info2.txt" || fail "--info after --append"
cat "$work/info2.txt"
grep -q "2 sessions" "$work/info2.txt" || fail "not 2 sessions after --append"
grep -q "ignored" "$work/info2.txt" && fail "bytes ignored after --append"
m1="$(samples_of "$work/info1.txt" mimic/markers)"
m2="$(samples_of "$work/info2.txt" mimic/markers)"
[ "$m2" -gt "$m1" ] || fail "no markers appended ($m1 then $m2)"
echo "ok: --append cut the partial record and added a session"
stop_pipeline

# 3. the report
"$bin/mimic-report" --in "$rec" --out "$work/report" --joints l_elbow,r_knee >"$work/report.log" 2>&1 ||
  fail "mimic-report: $(cat "$work/report.log")"
cat "$work/report.log"
page="$work/report/index.html"
[ -f "$page" ] || fail "no index.html"
for png in latency_cdf latency_series residual iterations joints; do
  f="$work/report/$png.png"
  [ -s "$f" ] || fail "no $png.png"
  [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || fail "$png.png is not a PNG"
  grep -q "src='$png.png'" "$page" || fail "index.html does not show $png.png"
done
grep -q "Not drawn" "$page" && fail "index.html says a plot was not drawn"
# the tables hold both sessions and every stage of the latency records
/usr/bin/python3 - "$work/report" <<'EOF' || fail "report tables"
import csv, sys
d = sys.argv[1]
def rows(name):
    with open(f"{d}/{name}.csv", newline="") as f:
        return list(csv.DictReader(f))
lat = rows("latency")
assert {r["session"] for r in rows("markers")} == {"0", "1"}, "markers of both sessions"
assert len(lat) > 50, f"{len(lat)} latency records"
for col in ["capture_publish_ms", "publish_ikstart_ms", "ik_solve_ms", "ik_limiter_ms", "limiter_plant_ms",
            "receive_apply_ms", "end_to_end_ms"]:
    assert all(r[col] != "" for r in lat), f"{col} missing in a latency record"
for r in lat:
    stages = sum(float(r[c]) for c in ["capture_publish_ms", "publish_ikstart_ms", "ik_solve_ms", "ik_limiter_ms",
                                       "limiter_plant_ms", "receive_apply_ms"])
    assert abs(stages - float(r["end_to_end_ms"])) < 1e-5, "stages do not add up to end to end"
plant = rows("plant_state")
assert "position_l_elbow" in plant[0] and "reference_r_knee" in plant[0], "joint columns"
print(f"tables: {len(lat)} latency records, {len(plant)} plant states")
EOF
echo "ok: report with every plot and the page"
ok=1
echo "PASS: record and report"
