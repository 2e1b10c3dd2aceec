#!/usr/bin/env bash
# Latency benchmark of the whole pipeline: replayer -> ik -> limiter -> plant on the bundled clip at
# the OPTOTRAK rate of its marker count (46 markers on a Certus: 95.8 Hz), for SECONDS (default 60),
# and prints p50 / p99 / p99.9 / max of every stage and end to end, and the PD loop's jitter.
# Run by `tools/mimic bench pipeline_latency`; needs a build (tools/mimic build).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
seconds="${1:-60}"
domain="${MIMIC_BENCH_DOMAIN:-150}"
run="$(mktemp -d /tmp/mimic-latency.XXXXXX)"
echo "pipeline latency: ${seconds} s on $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), logs in $run"
"$build/bin/mimic-latency" --domain "$domain" --seconds "$((seconds + 8))" --skip 3 >"$run/latency.txt" 2>&1 &
listener=$!
"$root/tools/launch.sh" --quiet --domain "$domain" --seconds "$seconds" --loop --run-dir "$run" >"$run/launch.txt" 2>&1
launch_status=$?
wait "$listener"
cat "$run/latency.txt"
grep -hE "ticks,|published [0-9]+ frames|[0-9]+ poses,|commands \(" "$run"/*.log | sed 's/^/  /'
[ $launch_status -eq 0 ] || { echo "pipeline latency: the launch failed (status $launch_status)"; cat "$run/launch.txt"; exit 1; }
