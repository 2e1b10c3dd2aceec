#!/usr/bin/env bash
# Discovery by initial peers that goes wrong is named, not met with silence (nodes/peer_watch.h),
# with real participants over UDP loopback: two mimic-record processes on domains DOMAIN and
# DOMAIN+1, each given the other's discovery port as a peer (a peer list pointing at another
# domain), and the first also an address where nothing answers (192.0.2.1, TEST-NET-1).
#   - at once, each names the peer port as another domain's;
#   - Fast DDS discovers the participant of the other domain through that port: each names it;
#   - after 5 s, the first names 192.0.2.1 as a peer with no participant discovered.
#
#   peers_test.sh BUILD_DIR DOMAIN
set -uo pipefail
build="${1:?usage: peers_test.sh BUILD_DIR DOMAIN}"
domain="${2:?usage: peers_test.sh BUILD_DIR DOMAIN}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
other=$((domain + 1))
work="$(mktemp -d /tmp/mimic-peers-test.XXXXXX)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$work"/*.log; do echo "--- $f"; head -n 20 "$f"; done; exit 1; }

port() { echo $((7410 + 250 * $1 + 2 * $2)); }  # participant $2's discovery port on domain $1
qos="$root/nodes/qos/mimic_qos.xml"
/usr/bin/python3 "$root/tools/qos_with_peers.py" "$qos" "$work/a.xml" 192.0.2.1 "127.0.0.1:$(port "$other" 0)" || fail "qos_with_peers.py"
/usr/bin/python3 "$root/tools/qos_with_peers.py" "$qos" "$work/b.xml" "127.0.0.1:$(port "$domain" 0)" || fail "qos_with_peers.py"
# each the first participant of its domain on this host (participant 0: the port the other was given)
MIMIC_QOS_FILE="$work/b.xml" "$build/bin/mimic-record" --out "$work/b.mrec" --transport udp --domain "$other" \
  --status-period 3600 >"$work/b.log" 2>&1 &
pids+=($!)
MIMIC_QOS_FILE="$work/a.xml" "$build/bin/mimic-record" --out "$work/a.mrec" --transport udp --domain "$domain" \
  --status-period 3600 >"$work/a.log" 2>&1 &
pids+=($!)

# wait_for FILE PATTERN: until the log has the line (60 s at most: a loaded host)
wait_for() {
  local i
  for i in $(seq 600); do
    grep -q -- "$2" "$1" && return 0
    sleep 0.1
  done
  return 1
}
wait_for "$work/a.log" "peer 127.0.0.1:$(port "$other" 0): domain mismatch: port $(port "$other" 0) is participant 0's discovery port on domain $other, but this participant is on domain $domain" ||
  fail "the first did not name its peer port as domain $other's"
wait_for "$work/b.log" "peer 127.0.0.1:$(port "$domain" 0): domain mismatch: .* on domain $domain, but this participant is on domain $other" ||
  fail "the second did not name its peer port as domain $domain's"
wait_for "$work/a.log" "participant 'mimic-record' at 127.0.0.1:$(port "$other" 0): domain mismatch: it listens on domain $other's discovery port, this participant is on domain $domain" ||
  fail "the first did not name the participant of domain $other it discovered"
wait_for "$work/b.log" "participant 'mimic-record' at 127.0.0.1:$(port "$domain" 0): domain mismatch: it listens on domain $domain's" ||
  fail "the second did not name the participant of domain $domain it discovered"
wait_for "$work/a.log" "no participant discovered at 192.0.2.1 after [0-9.]* s (domain $domain, discovery ports $(port "$domain" 0)-$(port "$domain" 3))" ||
  fail "the first did not name the unreachable peer 192.0.2.1"
# and said so once the 5 s had passed, not before (the core's clock, printed)
secs="$(sed -n 's/.*no participant discovered at 192.0.2.1 after \([0-9.]*\) s.*/\1/p' "$work/a.log")"
awk -v s="$secs" 'BEGIN { exit !(s >= 5.0) }' || fail "192.0.2.1 named after $secs s, before 5 s"
grep -q "no participant discovered" "$work/b.log" && fail "the second named a missing peer, but its one peer was found"
grep -h "mimic-record: .*\(mismatch\|no participant\)" "$work"/*.log
echo "peers: 1 passed, 0 failed"
