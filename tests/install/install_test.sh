#!/usr/bin/env bash
# cmake --install, then a separate project built against the installed tree only:
#   1. the install tree has the executables, the libraries with mimicConfig.cmake, the headers under
#      include/mimic/, the IDL, the QoS XML, the marker sets and DB's URDF and limits;
#   2. tests/install/consumer configures with find_package(mimic) (CMAKE_PREFIX_PATH = the install
#      tree), builds, and installs into the same tree;
#   3. with the source tree and the build tree hidden (an empty tmpfs over each, in a private mount
#      namespace: needs root, else the test is skipped), the consumer and installed mimic programs
#      (mimic-synth, mimic-plant) find every resource in the install tree;
#   4. $MIMIC_RESOURCE_DIR overrides the root: a wrong one gives an error naming the missing file.
#
#   install_test.sh BUILD_DIR
set -uo pipefail

build="$(cd "${1:?usage: install_test.sh BUILD_DIR}" && pwd)"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="$(mktemp -d /tmp/mimic-install-test.XXXXXX)"
prefix="$work/prefix"
ok=0
trap '[ $ok -eq 1 ] && rm -rf "$work" || echo "kept $work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

if [ "$(id -u)" -ne 0 ] || ! unshare -m true 2>/dev/null; then
  echo "SKIP: hiding the source tree needs root (a private mount namespace)"
  exit 77
fi

# 1. the install tree
cmake --install "$build" --prefix "$prefix" >"$work/install.out" 2>&1 || { cat "$work/install.out"; fail "cmake --install"; }
for f in bin/mimic-ik bin/mimic-plant bin/mimic-limiter bin/mimic-replayer bin/mimic-calibrate bin/mimic-convert \
         lib/libmimic_core.a lib/libmimic_sim.a lib/libmimic_nodes.a lib/cmake/mimic/mimicConfig.cmake \
         include/mimic/core/kinematics/kinematic_model.h include/mimic/sim/plant/pd_plant.h \
         include/mimic/nodes/endpoint.h include/mimic/idl/body_pose.h \
         share/mimic/sim/db/db.urdf share/mimic/sim/db/limits.yaml share/mimic/nodes/qos/mimic_qos.xml \
         share/mimic/core/markersets/cmu.yaml share/mimic/idl/body_pose.idl; do
  [ -e "$prefix/$f" ] || fail "the install tree lacks $f"
done
echo "ok: the install tree has the executables, libraries, config, headers and resources"

# 2. a separate project against the installed tree only
cmake -S "$root/tests/install/consumer" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_INSTALL_PREFIX="$prefix" >"$work/consumer.out" 2>&1 ||
  { cat "$work/consumer.out"; fail "the consumer project does not configure with find_package(mimic)"; }
cmake --build "$work/consumer" >>"$work/consumer.out" 2>&1 || { tail -30 "$work/consumer.out"; fail "the consumer does not build"; }
grep -q -- "-I$root\b\|$root/core" "$work/consumer/build.ninja" && fail "the consumer's build names the source tree"
cmake --install "$work/consumer" >>"$work/consumer.out" 2>&1 || fail "the consumer does not install"
echo "ok: a separate project builds with find_package(mimic) against the install tree"

# 3. source and build trees hidden
cat >"$work/hidden.sh" <<HIDDEN
set -u
mount -t tmpfs tmpfs "$build" && mount -t tmpfs tmpfs "$root" || exit 3
[ -z "\$(ls -A "$root")" ] || exit 4
"$prefix/bin/mimic-consumer" || exit 5
"$prefix/bin/mimic-synth" --out "$work/synth" >/dev/null || exit 6
timeout 20 "$prefix/bin/mimic-plant" --duration 0.3 --rt-priority 0 --status-period 0 --domain 231 >/dev/null || exit 7
exit 0
HIDDEN
out="$(unshare -m --propagation private bash "$work/hidden.sh" 2>&1)"
rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "with the source and build trees hidden (step $rc): see above"
echo "$out" | grep -q "^consumer: resources $prefix/share/mimic | DB 30 joints" || fail "the consumer did not find the install tree's resources"
[ -f "$work/synth/dance.c3d" ] || fail "the installed mimic-synth wrote no trial"
echo "ok: the consumer and installed programs find their resources in the install tree, the source tree hidden"

# 4. an override naming a folder without resources: the error names the file
out="$(MIMIC_RESOURCE_DIR="$work/nowhere" "$prefix/bin/mimic-consumer" 2>&1)" && fail "a wrong MIMIC_RESOURCE_DIR was accepted"
echo "$out" | grep -q "$work/nowhere/sim/db/db.urdf" || { echo "$out"; fail "the error does not name the missing file"; }
echo "ok: \$MIMIC_RESOURCE_DIR overrides the root, and a wrong one is named"
ok=1
echo "install: 4 passed, 0 failed"
