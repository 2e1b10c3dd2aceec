#!/usr/bin/env bash
# mimic-record and mimic-report on the real pipeline (mimic-plant, mimic-limiter, mimic-ik,
# mimic-replayer on the bundled synthetic clip):
#   1. the recorder is killed (SIGKILL) while recording, and a partial record is left at the end of
#      the file as a crash in the middle of a write leaves it: the file still reads, up to its last
#      whole record, and says how many bytes it ignored;
#   2. --append cuts the partial record off and adds a second session;
#   3. the report writes the CSV tables, every plot and an index.html that shows them, with the
#      samples of both sessions, and a clip of the plant beside the performer (mimic-render, where it is
#      built and ffmpeg is installed: H.264, its frames) or, without mimic-render, why there is none;
#   4. the report's fidelity figures (robot vs performer at lag 0 and at the best lag, the marker error
#      of the robot's posture) are in its summary, its page and fidelity.json, agree with mimic-fidelity
#      on the same recording, and with the RMS recomputed here from the report's own CSV tables
#      (numpy, independent of core/fidelity).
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
check_executables record report fidelity plant limiter ik replayer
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
"$bin/mimic-report" --in "$rec" --out "$work/report" --joints l_elbow,r_knee --clip-seconds 3 >"$work/report.log" 2>&1 ||
  fail "mimic-report: $(cat "$work/report.log")"
cat "$work/report.log"
page="$work/report/index.html"
[ -f "$page" ] || fail "no index.html"
for png in latency_cdf latency_series residual iterations joints fidelity_joints fidelity_cdf; do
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

# the clip: mimic-render's video of the plant beside the performer, shown on the page; or the page
# says why there is none
if [ -x "$bin/mimic-render" ] && command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null; then
  clip="$work/report/clip.mp4"
  [ -s "$clip" ] || fail "no clip.mp4 (mimic-render and ffmpeg are here): $(grep 'clip' "$work/report.log")"
  probe="$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=codec_name,width,height,nb_read_frames \
    -of csv=p=0 "$clip")"
  [ "$probe" = "h264,640,480,91" ] || fail "clip.mp4: codec, size, frames '$probe', expected h264,640,480,91 (3 s at 30 fps)"
  grep -q "<video src='clip.mp4'" "$page" || fail "index.html does not show clip.mp4"
  grep -q "mimic-report: clip.mp4: the recording's first 3 s" "$work/report.log" || fail "the summary does not name the clip"
  echo "ok: clip.mp4 ($probe) on the page"
else
  grep -q "No clip: " "$page" || fail "no mimic-render or ffmpeg here, and the page does not say why there is no clip"
  echo "ok: no mimic-render or ffmpeg here: the page says why there is no clip"
fi
# without mimic-render: no clip, and the page and the summary say why
"$bin/mimic-report" --in "$rec" --out "$work/report-noclip" --render "$work/none/mimic-render" >"$work/noclip.log" 2>&1 ||
  fail "mimic-report without mimic-render: $(cat "$work/noclip.log")"
grep -q "mimic-report: no clip: --render $work/none/mimic-render: not an executable" "$work/noclip.log" ||
  fail "the summary does not say why there is no clip: $(cat "$work/noclip.log")"
grep -q "No clip: --render $work/none/mimic-render: not an executable" "$work/report-noclip/index.html" ||
  fail "the page does not say why there is no clip"
[ -e "$work/report-noclip/clip.mp4" ] && fail "a clip.mp4 without mimic-render"
echo "ok: without mimic-render the page says why there is no clip"

# 4. the fidelity figures
grep -q "mimic-report: fidelity: lag 0: RMS [0-9.]* deg, max [0-9.]* deg" "$work/report.log" ||
  fail "no fidelity figures in the report's summary"
grep -q "mimic-report: fidelity: best lag [0-9.]* ms" "$work/report.log" || fail "no best lag in the report's summary"
grep -q "mimic-report: fidelity: marker error of the robot's posture" "$work/report.log" ||
  fail "no marker error in the report's summary"
grep -q "Fidelity: the robot against the performer" "$page" || fail "no fidelity table on the page"
"$bin/mimic-fidelity" --in "$rec" --joints-out "$work/joints.csv" >"$work/fidelity.txt" 2>&1 ||
  fail "mimic-fidelity: $(cat "$work/fidelity.txt")"
cat "$work/fidelity.txt"
/usr/bin/python3 - "$work/report" "$work/fidelity.txt" "$work/joints.csv" <<'EOF' || fail "fidelity figures"
import csv, json, re, sys
import numpy as np
d, tool, joints_csv = sys.argv[1:4]
fid = json.load(open(f"{d}/fidelity.json"))
assert fid["available"], fid
line = [l for l in open(tool) if l.startswith("fidelity:")][-1]
num = lambda name: float(re.search(name + r" ([-0-9.naif]+)", line).group(1))
# mimic-fidelity and mimic-report read the recording alike
assert abs(num("rms0") - fid["rms0_deg"]) < 1e-3, (line, fid["rms0_deg"])
assert abs(num("lag") - fid["lag_ms"]) < 0.1, (line, fid["lag_ms"])
assert abs(num("rms_best") - fid["rms_best_deg"]) < 1e-3
assert fid["markers"] is not None, fid.get("markers_missing")
m = fid["markers"]
assert abs(num("marker_median0") - m["median0_mm"]) < 0.01
assert 0 < m["median0_mm"] < 500 and m["ik_median_mm"] > 0, m
assert 0 <= fid["lag_ms"] <= fid["lag_max_ms"] and fid["rms_best_deg"] <= fid["rms0_deg"] + 1e-9, fid
assert len(fid["joints"]) == 22, len(fid["joints"])

# the RMS recomputed from the CSV tables: the performer (body poses, capture clock) interpolated
# linearly at the robot's ticks from its first tracking tick, over the ticks fidelity.h compares
def table(name):
    with open(f"{d}/{name}.csv", newline="") as f:
        return list(csv.DictReader(f))
poses = [r for r in table("body_pose") if r["status"] != "3" and r["capture_ns"] not in ("", "0")]
t_p, idx = np.unique(np.array([int(r["capture_ns"]) for r in poses]), return_index=True)
names = [j["name"] for j in fid["joints"]]
q_p = {n: np.array([float(poses[i]["angle_" + n]) for i in idx]) for n in names}
plant = table("plant_state")
first = next(k for k, r in enumerate(plant) if r["command_capture_ns"] != "0" and r["transition"] == "0")
plant = sorted(plant[first:], key=lambda r: int(r["tick_ns"]))
t_r = np.array([int(r["tick_ns"]) for r in plant])
lag_max = int(round(fid["lag_max_ms"] * 1e6))
gaps = [(a, b) for a, b in zip(t_p[:-1], t_p[1:]) if b - a > 100_000_000]
ok = (t_r - lag_max >= t_p[0]) & (t_r <= t_p[-1])
for a, b in gaps:
    ok &= ~((a < t_r) & (b > t_r - lag_max))
assert ok.sum() == fid["compared"], (ok.sum(), fid["compared"])
q_r = {n: np.array([float(r["position_" + n]) for r in plant])[ok] for n in names}
def rms(lag_ms):
    s = sum(np.sum((q_r[n] - np.interp(t_r[ok] - lag_ms * 1e6, t_p, q_p[n])) ** 2) for n in names)
    return np.degrees(np.sqrt(s / (ok.sum() * len(names))))
r0, rb = rms(0.0), rms(fid["lag_ms"])
print(f"recomputed from the CSV tables: RMS {r0:.4f} deg at lag 0, {rb:.4f} deg at {fid['lag_ms']:.2f} ms")
assert abs(r0 - fid["rms0_deg"]) < 1e-3 * max(1.0, r0), (r0, fid["rms0_deg"])
assert abs(rb - fid["rms_best_deg"]) < 1e-3 * max(1.0, rb), (rb, fid["rms_best_deg"])
# the best lag is a minimum: 3 ms either side is worse
assert rms(fid["lag_ms"] + 3) > rb and (fid["lag_ms"] < 3 or rms(fid["lag_ms"] - 3) > rb)

# the performer's stream as a joint trajectory, uniform in time, in mimic-convert's columns
with open(joints_csv, newline="") as f:
    rows = list(csv.reader(f))
assert rows[0][:8] == ["frame", "time", "rx", "ry", "rz", "dx", "dy", "dz"] and len(rows[0]) == 38, rows[0][:10]
t = np.array([float(r[1]) for r in rows[1:]])
assert len(t) > 100 and np.ptp(np.diff(t)) < 2e-6, "not uniform in time"
print(f"fidelity: agrees with mimic-fidelity and the tables; joints.csv {len(t)} frames")
EOF
echo "ok: fidelity figures in the summary, the page and fidelity.json, checked against the tables"
ok=1
echo "PASS: record and report"
