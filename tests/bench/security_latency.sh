#!/usr/bin/env bash
# The latency cost of DDS Security: the whole pipeline (tools/launch.sh, bundled clip in a loop) for
# SECONDS (default 30) without and then with --secure (authentication, access control, AES-GCM on
# every RTPS message and every payload: tools/security/governance.xml), mimic-latency listening (with
# its own certificate in the secure run). Prints capture -> plant receive and capture -> PD tick
# applied (p50 / p99 / p99.9 / max, ms) of both runs, and the p99 difference.
# Run by `tools/mimic bench security_latency [SECONDS]`; needs a build (tools/mimic build).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
seconds="${1:-30}"
domain="${MIMIC_BENCH_DOMAIN:-151}"
work="$(mktemp -d /tmp/mimic-security-latency.XXXXXX)"
echo "security latency: ${seconds} s per run on $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), logs in $work"
bash "$root/tools/security/make_certs.sh" "$work/security" >"$work/make_certs.log" 2>&1 ||
  { echo "security latency: make_certs.sh failed"; cat "$work/make_certs.log"; exit 1; }

# run NAME [launch options]: one pipeline run with mimic-latency listening
run() {
  local name=$1
  shift
  local dir="$work/$name" secure_env=()
  mkdir -p "$dir"
  [ "$name" = secure ] && secure_env=(MIMIC_SECURITY_DIR="$work/security")
  env "${secure_env[@]}" "$build/bin/mimic-latency" --domain "$domain" --seconds "$((seconds + 10))" --skip 4 \
    >"$dir/latency.txt" 2>&1 &
  local listener=$!
  "$root/tools/launch.sh" --quiet --domain "$domain" --seconds "$seconds" --loop --run-dir "$dir/run" "$@" \
    >"$dir/launch.txt" 2>&1
  local status=$?
  wait "$listener"
  [ $status -eq 0 ] || { echo "security latency: the $name run failed (status $status)"; cat "$dir/launch.txt"; exit 1; }
  grep -q "latency records" "$dir/latency.txt" || { echo "security latency: no records in the $name run"; cat "$dir/latency.txt"; exit 1; }
}
run plain
run secure --secure "$work/security"

printf '  %-8s %-34s %9s %9s %9s %9s %8s\n' run "stage (ms)" p50 p99 p99.9 max n
for name in plain secure; do
  grep -E "capture -> plant receive|capture -> PD tick applied" "$work/$name/latency.txt" | sed "s/^/  $(printf '%-8s' "$name")/"
done
p99() { grep "capture -> plant receive" "$work/$1/latency.txt" | awk '{print $(NF-3)}'; }
awk -v a="$(p99 plain)" -v b="$(p99 secure)" 'BEGIN { printf "  capture -> plant receive p99: %.3f ms plain, %.3f ms secure, %+.3f ms with security\n", a, b, b - a }'
grep -h "commands (" "$work"/*/run/plant.log | sed 's/^/  /'
