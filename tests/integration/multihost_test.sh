#!/usr/bin/env bash
# tests/bench/multihost.sh for 20 s without loss, with the robot's link cut for 2 s 8 s in: the roles
# on five network namespaces find each other by unicast initial peers alone, the frames reach the
# plant, the cut shows as one stall of about 2 s (the plant holds), and the plant resumes after it.
# Skipped (77) without root.
#
#   multihost_test.sh BUILD_DIR DOMAIN
set -uo pipefail
build="${1:?usage: multihost_test.sh BUILD_DIR DOMAIN}"
domain="${2:?usage: multihost_test.sh BUILD_DIR DOMAIN}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="$(MIMIC_BUILD_DIR="$build" timeout 240 bash "$root/tests/bench/multihost.sh" 20 --partition 8 --domain "$domain" 2>&1)"
rc=$?
echo "$out" | tail -n 6
[ $rc -eq 77 ] && exit 77
[ $rc -eq 0 ] || { echo "FAIL: multihost.sh exited $rc"; exit 1; }
last="$(echo "$out" | tail -n 1)"
re='^multihost: hosts ([0-9]+), loss ([0-9.]+) %, frames published ([0-9]+), reached the plant ([0-9]+) \(([0-9.]+) %\), longest stall ([0-9]+) ms, capture->PD apply p99 ([0-9.]+) ms$'
[[ "$last" =~ $re ]] || { echo "FAIL: the last line is not in the documented form: $last"; exit 1; }
hosts=${BASH_REMATCH[1]} published=${BASH_REMATCH[3]} reached=${BASH_REMATCH[4]} stall=${BASH_REMATCH[6]}
[ "$hosts" -eq 5 ] || { echo "FAIL: $hosts hosts"; exit 1; }
[ "$published" -ge 1800 ] || { echo "FAIL: only $published frames published in 20 s at 95.8 Hz"; exit 1; }
# the 2 s cut loses about 190 frames (and the frames of the rediscovery after it); all others arrive
[ "$reached" -ge $((published * 80 / 100)) ] || { echo "FAIL: $reached of $published frames reached the plant"; exit 1; }
[ "$stall" -ge 1800 ] && [ "$stall" -le 5000 ] ||
  { echo "FAIL: the longest stall, $stall ms, is not the 2 s cut (the plant did not resume, or the cut did not happen)"; exit 1; }
echo "multihost: 1 passed, 0 failed"
