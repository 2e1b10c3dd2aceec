#!/usr/bin/env bash
# The Debian package (CPack, as tools/mimic package makes it):
#   1. it lists the executables under /usr/bin and the resources under /usr/share/mimic;
#   2. its Depends names Debian's run-time packages of the libraries mimic links (Fast DDS, MuJoCo,
#      OMPL, yaml-cpp, urdfdom; Debian links Ceres statically) and python3-matplotlib for the report;
#   3. unpacked into an empty folder (a stand-in for a clean machine's /usr; no chroot here), its
#      mimic-synth and mimic-plant run with the source and build trees hidden and find DB's model.
#
#   package_test.sh BUILD_DIR
set -uo pipefail

build="$(cd "${1:?usage: package_test.sh BUILD_DIR}" && pwd)"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="$(mktemp -d /tmp/mimic-package-test.XXXXXX)"
ok=0
trap '[ $ok -eq 1 ] && rm -rf "$work" || echo "kept $work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
command -v cpack >/dev/null && command -v dpkg-shlibdeps >/dev/null ||
  { echo "SKIP: cpack and dpkg-shlibdeps (dpkg-dev) are needed"; exit 77; }

(cd "$build" && cpack -G DEB -B "$work/out") >"$work/cpack.out" 2>&1 || { cat "$work/cpack.out"; fail "cpack"; }
deb="$(ls "$work"/out/*.deb 2>/dev/null | head -n 1)"
[ -f "$deb" ] || fail "cpack made no .deb"
dpkg-deb --contents "$deb" >"$work/contents.txt" || fail "dpkg-deb --contents $deb"
for f in ./usr/bin/mimic-plant ./usr/bin/mimic-ik ./usr/bin/mimic-calibrate ./usr/share/mimic/sim/db/db.urdf \
         ./usr/share/mimic/nodes/qos/mimic_qos.xml ./usr/share/mimic/core/markersets/cmu.yaml \
         ./usr/lib/cmake/mimic/mimicConfig.cmake ./usr/include/mimic/core/kinematics/kinematic_model.h; do
  grep -q " $f\$" "$work/contents.txt" || fail "the package lacks $f"
done
echo "ok: $(wc -l <"$work/contents.txt") entries, executables and resources in place"

depends="$(dpkg-deb --field "$deb" Depends)"
for p in libfastrtps libmujoco libompl libyaml-cpp liburdfdom python3-matplotlib; do
  echo "$depends" | grep -q "$p" || fail "Depends lacks $p: $depends"
done
echo "ok: Depends: $depends"

if [ "$(id -u)" -ne 0 ] || ! unshare -m true 2>/dev/null; then
  echo "SKIP (step 3): running the unpacked programs with the source tree hidden needs root"
  ok=1; exit 0
fi
dpkg-deb -x "$deb" "$work/root" || fail "dpkg-deb -x"
out="$(unshare -m --propagation private bash -c "
  mount -t tmpfs tmpfs '$build' && mount -t tmpfs tmpfs '$root' || exit 3
  '$work/root/usr/bin/mimic-synth' --out '$work/synth' >/dev/null 2>&1 || exit 4
  timeout 20 '$work/root/usr/bin/mimic-plant' --duration 0.3 --rt-priority 0 --status-period 0 --domain 230 || exit 5
" 2>&1)"
rc=$?
[ $rc -eq 0 ] || { echo "$out"; fail "the unpacked programs failed with the source tree hidden (step $rc)"; }
[ -f "$work/synth/dance.c3d" ] || fail "the unpacked mimic-synth wrote no trial"
echo "ok: the unpacked programs find /usr/share/mimic beside /usr/bin"
ok=1
echo "package: 3 passed, 0 failed"
