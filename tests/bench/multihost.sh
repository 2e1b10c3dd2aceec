#!/usr/bin/env bash
# The roles on separate hosts over UDP: each in its own Linux network namespace (its own interfaces,
# ports and /dev/shm), joined by veth pairs to one bridge, with packet loss between them.
#
#   tests/bench/multihost.sh [SECONDS] [--loss PCT] [--partition S] [--domain N] [--keep]
#                                     (tools/mimic bench multihost [SECONDS] [--loss PCT] ...)
#
# Hosts: capture (replayer), ik, limiter, robot (plant), monitor (mimic-record). Discovery is
# unicast only, through initial peers (every host's address; no multicast route exists), from a QoS
# file made for the run (the shipped nodes/qos/mimic_qos.xml with an initialPeersList in mimic.udp).
# Loss: an nftables rule on every host's input drops that share of the UDP datagrams at random
# (`numgen random`; this kernel has no netem: tc netem is tried first and used for a 1 ms +- 0.5 ms
# delay where it exists). --partition S cuts the robot's link for 2 s, S seconds into the run.
# Needs root (namespaces, nftables); without it, it says so and exits 77.
#
# Its last line is exactly:
#   multihost: hosts N, loss P %, frames published F, reached the plant R (X %), longest stall S ms, capture->PD apply p99 L ms
# frames published: the replayer's count; reached the plant: distinct source frames in the plant's
# latency records (each is a tracking command the PD applied, recorded reliably at the monitor);
# longest stall: the longest time between two such applications after the first; latency from the
# same records.
set -uo pipefail

seconds=30 loss=0 partition="" domain=152 keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --loss) loss="${2:?--loss needs a percentage}"; shift 2 ;;
    --partition) partition="${2:?--partition needs seconds}"; shift 2 ;;
    --domain) domain="${2:?}"; shift 2 ;;
    --keep) keep=1; shift ;;
    -h|--help) sed -n '2,/^[^#]/p' "$0" | sed '/^[^#]/d; s/^# \{0,1\}//'; exit 0 ;;
    *) [[ "$1" =~ ^[0-9]+$ ]] && seconds="$1" || { echo "multihost: unknown argument '$1'" >&2; exit 2; }; shift ;;
  esac
done
[[ "$loss" =~ ^[0-9]+([.][0-9])?$ ]] && awk -v l="$loss" 'BEGIN { exit !(l >= 0 && l < 100) }' ||
  { echo "multihost: --loss must be 0-99.9, got '$loss'" >&2; exit 2; }
[ -z "$partition" ] || [[ "$partition" =~ ^[0-9]+$ ]] || { echo "multihost: --partition must be whole seconds" >&2; exit 2; }
if [ "$(id -u)" -ne 0 ]; then echo "multihost: SKIP: network namespaces and nftables need root"; exit 77; fi
for t in ip nft; do command -v $t >/dev/null || { echo "multihost: SKIP: '$t' is missing (iproute2, nftables)"; exit 77; }; done

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
bin="$build/bin"
for e in plant limiter ik replayer record report; do
  [ -x "$bin/mimic-$e" ] || { echo "multihost: $bin/mimic-$e is missing: build first" >&2; exit 2; }
done
work="$(mktemp -d /tmp/mimic-multihost.XXXXXX)"
tag="mh$$"                       # namespace names of this run
hosts=(capture ik limiter robot monitor)
declare -A role=([capture]=replayer [ik]=ik [limiter]=limiter [robot]=plant [monitor]=record)
declare -A addr
subnet=10.201.$((RANDOM % 200 + 20))
i=1
for h in "${hosts[@]}"; do addr[$h]="$subnet.$i"; i=$((i + 1)); done
declare -A launcher

cleanup() {
  local h
  for h in "${!launcher[@]}"; do kill -TERM "${launcher[$h]}" 2>/dev/null; done
  sleep 1
  for h in "${!launcher[@]}"; do kill -KILL "${launcher[$h]}" 2>/dev/null; done
  for h in "${hosts[@]}"; do
    ip netns pids "$tag-$h" 2>/dev/null | xargs -r kill -KILL 2>/dev/null
    ip netns del "$tag-$h" 2>/dev/null
  done
  ip netns del "$tag-br" 2>/dev/null
  [ $keep -eq 1 ] && echo "multihost: logs kept in $work" || rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# the network: a bridge in its own namespace, one veth pair per host
ip netns add "$tag-br" || { echo "multihost: SKIP: cannot create network namespaces"; exit 77; }
ip -n "$tag-br" link add br0 type bridge
ip -n "$tag-br" link set br0 up
netem=0
for h in "${hosts[@]}"; do
  ns="$tag-$h"
  ip netns add "$ns"
  ip link add "v-$h-$$" type veth peer name eth0 netns "$ns" 2>/dev/null ||
    ip link add "v$i$$" type veth peer name eth0 netns "$ns"
  ip link set "v-$h-$$" netns "$tag-br"
  ip -n "$tag-br" link set "v-$h-$$" master br0 up
  ip -n "$ns" addr add "${addr[$h]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$ns" link set lo up
  if ip netns exec "$ns" tc qdisc add dev eth0 root netem delay 1ms 0.5ms 2>/dev/null; then netem=1; fi
  if [ "$loss" != 0 ]; then
    per_mille=$(awk -v l="$loss" 'BEGIN { printf "%d", l * 10 + 0.5 }')
    ip netns exec "$ns" nft -f - <<NFT || { echo "multihost: nftables rejected the loss rule" >&2; exit 1; }
table inet mimic_loss {
  chain input {
    type filter hook input priority 0; policy accept;
    iifname "eth0" meta l4proto udp numgen random mod 1000 < $per_mille drop
  }
}
NFT
  fi
done
[ $netem -eq 1 ] && delay="netem 1 ms +- 0.5 ms" || delay="no netem in this kernel: no added delay"

# the run's QoS file: initial peers = every host (unicast discovery; no multicast route exists)
peers=()
for h in "${hosts[@]}"; do peers+=("${addr[$h]}"); done
qos="$work/mimic_qos.xml"
/usr/bin/python3 "$root/tools/qos_with_peers.py" "$root/nodes/qos/mimic_qos.xml" "$qos" "${peers[@]}" || exit 1

# on HOST: CMD... with the run's QoS and a private /dev/shm (as on a separate machine); run in the
# background (`on HOST CMD &`): it replaces its subshell, so $! is the command's own pid and a signal
# to it reaches the command (the launcher then stops its nodes, which print their totals)
on() {
  local h=$1; shift
  exec ip netns exec "$tag-$h" unshare -m --propagation private bash -c \
    'mount -t tmpfs -o size=1g tmpfs /dev/shm && exec env MIMIC_QOS_FILE="$0" "$@"' "$qos" "$@"
}

echo "multihost: ${#hosts[@]} hosts on $subnet.0/24 (${hosts[*]}), loss $loss %, $delay, ${seconds} s, logs in $work"
on monitor "$bin/mimic-record" --out "$work/run.mrec" --topics plant_state,latency --transport udp \
  --domain "$domain" --status-period 0 >"$work/record.log" 2>&1 &
launcher[monitor]=$!
for h in robot limiter ik; do
  on "$h" "$root/tools/launch.sh" "${role[$h]}" --transport udp --domain "$domain" --quiet \
    --run-dir "$work/$h" --plant-args "--status-period 1" >"$work/$h.out" 2>&1 &
  launcher[$h]=$!
done
on capture "$root/tools/launch.sh" replayer --transport udp --domain "$domain" --quiet --seconds "$seconds" \
  --run-dir "$work/capture" --replayer-args "--wait 20" >"$work/capture.out" 2>&1 &
launcher[capture]=$!

if [ -n "$partition" ]; then
  (sleep "$((partition + 3))"
   ip -n "$tag-robot" link set eth0 down; echo "multihost: robot link down" >&2
   sleep 2
   ip -n "$tag-robot" link set eth0 up; echo "multihost: robot link up" >&2) &
fi
wait "${launcher[capture]}"
unset "launcher[capture]"
sleep 1  # the last frames through
for h in ik limiter robot monitor; do kill -TERM "${launcher[$h]}" 2>/dev/null; done
for h in ik limiter robot monitor; do wait "${launcher[$h]}" 2>/dev/null; unset "launcher[$h]"; done

published="$(sed -n 's/^mimic-replayer: published \([0-9]*\) frames.*/\1/p' "$work/capture/replayer.log" | tail -n 1)"
"$bin/mimic-report" --in "$work/run.mrec" --out "$work/report" --plots=false >"$work/report.out" 2>&1 ||
  { cat "$work/report.out"; echo "multihost: mimic-report failed" >&2; exit 1; }
grep -h "stopped\|died\|restarted\|Error" "$work"/*.out 2>/dev/null | head -5
grep -h "^mimic-plant: [0-9]* ticks" "$work/robot/plant.log" | tail -n 1
# per hop: what each node took from its upstream (the nodes' totals, printed as they stop)
ik_poses="$(sed -n 's/^mimic-ik: \([0-9]*\) poses, \([0-9]*\) frames dropped.*/\1 \2/p' "$work/ik/ik.log" | tail -n 1)"
lim="$(sed -n 's/^mimic-limiter: \([0-9]*\) commands ([0-9]* held), \([0-9]*\) poses dropped.*/\1 \2/p' "$work/limiter/limiter.log" | tail -n 1)"
plant="$(sed -n 's/^mimic-plant: .* ticks, .* missed deadlines, \([0-9]*\) commands (\([0-9]*\) lost.*/\1 \2/p' "$work/robot/plant.log" | tail -n 1)"
read -r poses frames_dropped <<<"${ik_poses:-- -}"
read -r commands poses_dropped <<<"${lim:-- -}"
read -r received commands_lost <<<"${plant:-- -}"
echo "multihost: per hop: markers ${published:-?} published, ik solved ${poses} (${frames_dropped} frames missed: lost or overwritten);" \
  "body poses ${poses}, limiter missed ${poses_dropped}; joint commands ${commands}, plant received ${received} (${commands_lost} lost)"
/usr/bin/python3 - "$work/report/latency.csv" "${published:-0}" "${#hosts[@]}" "$loss" <<'PY'
import csv, sys
path, published, hosts, loss = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
applied = {}
with open(path) as f:
    for r in csv.DictReader(f):
        a, c = int(r["plant_apply_ns"]), int(r["capture_ns"])
        if a > 0 and c > 0 and r["superseded"] == "0":
            applied.setdefault(int(r["source_seq"]), (a, c))
times = sorted(a for a, _ in applied.values())
stall = max((b - a for a, b in zip(times, times[1:])), default=0) * 1e-6
lat = sorted((a - c) * 1e-6 for a, c in applied.values())
p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else float("nan")
reached = len(applied)
pct = 100.0 * reached / published if published else 0.0
print(f"multihost: hosts {hosts}, loss {loss} %, frames published {published}, reached the plant {reached} "
      f"({pct:.1f} %), longest stall {stall:.0f} ms, capture->PD apply p99 {p99:.2f} ms")
PY
