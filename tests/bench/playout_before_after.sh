#!/usr/bin/env bash
# The plant's playout before and after 88e541b on the same command stream (issue 12: a playout with
# no 420 Hz ripple, the reference's velocity continuous). Before: the polyline playout buffer of
# 88e541b^ (each command a vertex, the reference joined linearly between them, a command period +
# 1.5 ticks behind). After: the current playout (prediction + C2 blend of each correction), with its
# default settings and with the blend of `mimic-plant --playout-blend-ms 60`.
#
#   tests/bench/playout_before_after.sh [BLEND_MS ...]    (tools/mimic bench playout_before_after)
#
# BLEND_MS: the blends of the current playout to show besides its default (default: 60).
#
# The stream is playout_benchmark's (the bundled clip's limiter commands with their capture and
# arrival instants, written by `playout_benchmark --write_stream=FILE`); the two playouts' sources are
# taken from git (`git show REV:sim/plant/target_interpolator.{h,cc}`) into a temp folder, never into
# the tree, and each is compiled with tests/bench/playout_before_after.cc, which plays the stream on
# the same 420 Hz tick grid and measures it with tests/bench/playout_measure.h (the definitions
# playout_benchmark prints: jerk max / p99.9, the velocity step between ticks, RMS against the
# commands). Needs a build (tools/mimic build) for playout_benchmark and the synthetic clip, and the
# repository's history: in a shallow clone or a source tarball it says so and exits 0 (skipped).
# $MIMIC_BUILD_DIR overrides the build directory; $MIMIC_PLAYOUT_BEFORE the revision of "before"
# (default 88e541b^).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${MIMIC_BUILD_DIR:-$root/build}"
before="${MIMIC_PLAYOUT_BEFORE:-88e541b^}"
blends=("$@")
[ ${#blends[@]} -gt 0 ] || blends=(60)
for b in "${blends[@]}"; do
  [[ "$b" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "playout_before_after: BLEND_MS must be a number, got '$b'"; exit 2; }
done
src=sim/plant/target_interpolator

# the history holding the playout before 88e541b
if ! git -C "$root" rev-parse --git-dir >/dev/null 2>&1; then
  echo "playout_before_after: skipped: $root is not a git checkout (a source tarball?), so the playout before 88e541b is not at hand"
  exit 0
fi
if ! git -C "$root" cat-file -e "$before:$src.cc" 2>/dev/null || ! git -C "$root" cat-file -e "$before:$src.h" 2>/dev/null; then
  shallow=""
  [ "$(git -C "$root" rev-parse --is-shallow-repository 2>/dev/null)" = true ] && shallow=" (a shallow clone: git fetch --unshallow)"
  echo "playout_before_after: skipped: the git history has no $before:$src.{h,cc}$shallow"
  exit 0
fi
bench="$build/tests/bench/playout_benchmark"
[ -x "$bench" ] || { echo "playout_before_after: $bench is missing: build first (tools/mimic build)"; exit 2; }

# the build's compiler and flags
cache="$build/CMakeCache.txt"
cached() { sed -n "s/^$1:[A-Z]*=//p" "$cache" 2>/dev/null | head -n 1; }
cxx="$(cached CMAKE_CXX_COMPILER)"
type="$(cached CMAKE_BUILD_TYPE)"
flags="$(cached CMAKE_CXX_FLAGS) $(cached "CMAKE_CXX_FLAGS_${type^^}")"
cxx="${cxx:-c++}"

work="$(mktemp -d /tmp/mimic-playout-before-after.XXXXXX)"
trap 'rm -rf "$work"' EXIT
stream="$work/stream.txt"
"$bench" --write_stream="$stream" 2>"$work/stream.log" || { cat "$work/stream.log"; exit 1; }
before_rev="$(git -C "$root" rev-parse --short "$before")"
head_rev="$(git -C "$root" rev-parse --short HEAD)"
dirty=""
git -C "$root" diff --quiet HEAD -- "$src.h" "$src.cc" || dirty=" + the working tree's changes"
echo "playout_before_after: $(tail -n 1 "$work/stream.log" | sed 's/^playout_benchmark: //'), sha256 $(sha256sum "$stream" | cut -c1-16)"
echo "playout_before_after: before = $src of $before ($before_rev), after = the current one ($head_rev$dirty); $cxx $flags -std=c++20"

# driver NAME DIR: tests/bench/playout_before_after.cc against DIR/sim/plant/target_interpolator.{h,cc}
driver() {
  # shellcheck disable=SC2086  # the flags are words
  "$cxx" $flags -std=c++20 -Wall -Wextra -I "$2" -I "$root" "$root/tests/bench/playout_before_after.cc" \
    "$2/$src.cc" -o "$work/$1.driver"
}
mkdir -p "$work/before/sim/plant"
git -C "$root" show "$before:$src.h" >"$work/before/$src.h"
git -C "$root" show "$before:$src.cc" >"$work/before/$src.cc"
driver before "$work/before"
driver after "$root"

summaries=()
run() {  # EXE LABEL [FLAGS]: its report, and its summary line kept
  local out
  out="$("$work/$1.driver" "$stream" "${@:2}")"
  grep -v '^summary: ' <<<"$out"
  summaries+=("$(sed -n 's/^summary: //p' <<<"$out")")
}
run before "before ($before, polyline)"
run after "after (current, default)"
for b in "${blends[@]}"; do
  run after "after (--playout-blend-ms $b)" --blend-ms "$b"
done

echo
echo "playout_before_after: the reference on the bundled clip's commands, 420 Hz ticks after the first 3 s"
printf '  %-30s %26s %7s %8s %24s %7s  %s\n' "" "jerk rad/s^3: max" "p99.9" "off lim" "velocity step rad/s: max" "p99.9" \
  "RMS vs commands deg: lag 0 (best)"
for s in "${summaries[@]}"; do
  IFS='|' read -r label jmax jjoint j999 jfree vmax vjoint v999 rms0 rmsb lagb <<<"$s"
  printf '  %-30s %26s %7s %8s %24s %7s  %s\n' "$label" "$jmax ($jjoint)" "$j999" "$jfree" "$vmax ($vjoint)" "$v999" \
    "$rms0 ($rmsb at $lagb ms)"
done
echo "  (off lim: the max jerk away from DB's velocity and position limits, where no guard acts)"
