#!/usr/bin/env bash
# Soak: the whole pipeline on the bundled clip, looped, for MINUTES (default 30), through
# tools/launch.sh as a user runs it. Prints per process the resident set size 30 s in and at the end
# (growth), the plant's missed PD deadlines and lost commands, each node's final summary, and the
# files in /dev/shm before the run and after the launcher stopped.
#   tests/bench/soak.sh [MINUTES]     (tools/mimic bench soak)
# Targets (issue "Survive faults"): RSS growth <= 1 MB per process over 30 minutes; no file left in
# /dev/shm by the run.
set -uo pipefail

minutes="${1:-30}"
[[ "$minutes" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "usage: soak.sh [MINUTES]" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
domain="${MIMIC_SOAK_DOMAIN:-151}"
run="$(mktemp -d /tmp/mimic-soak.XXXXXX)"
seconds=$(awk -v m="$minutes" 'BEGIN { printf "%d", m * 60 }')
[ "$seconds" -ge 40 ] || { echo "soak: at least 40 s (MINUTES >= 0.67)" >&2; exit 2; }

rss_kb() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status" 2>/dev/null; }
shm_before="$(ls /dev/shm | sort)"
echo "soak: ${minutes} min of the looped bundled clip, domain $domain, logs in $run"
MIMIC_BUILD_DIR="$build" "$root/tools/launch.sh" --loop --quiet --seconds "$seconds" --domain "$domain" \
  --run-dir "$run/run" >"$run/launch.out" 2>&1 &
launcher=$!
sleep 30
declare -A start_rss pids
while read -r r p; do pids[$r]=$p; start_rss[$r]=$(rss_kb "$p"); done <"$run/run/pids"
# the last RSS seen before the launcher stops the set
declare -A end_rss
while kill -0 "$launcher" 2>/dev/null; do
  for r in "${!pids[@]}"; do
    v=$(rss_kb "${pids[$r]}"); [ -n "$v" ] && end_rss[$r]=$v
  done
  sleep 5
done
wait "$launcher"; rc=$?
shm_after="$(ls /dev/shm | sort)"

printf '%-10s %12s %12s %10s\n' process "RSS 30 s, kB" "RSS end, kB" "growth kB"
for r in plant limiter ik replayer; do
  [ -n "${pids[$r]:-}" ] || continue
  printf '%-10s %12s %12s %10s\n' "$r" "${start_rss[$r]:-?}" "${end_rss[$r]:-?}" \
    "$(( ${end_rss[$r]:-0} - ${start_rss[$r]:-0} ))"
done
for r in plant limiter ik replayer; do
  grep -h "^mimic-$r: .*\(ticks\|commands (\|poses,\|published\)" "$run/run/$r.log" | tail -n 1
done
new_files="$(comm -13 <(echo "$shm_before") <(echo "$shm_after") | grep -c .)"
echo "/dev/shm: $(echo "$shm_before" | grep -c .) files before, $(echo "$shm_after" | grep -c .) after, $new_files new"
echo "soak: launcher status $rc"
exit $rc
