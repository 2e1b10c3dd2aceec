#!/usr/bin/env bash
# Builds a libFuzzer target (clang, -fsanitize=fuzzer,address,undefined) against the core sources
# it needs (no CMake, no mimic_core), seeds a corpus with generated files, the repository's own
# files and the shared real recordings (if present; linked, not copied), runs it for a bounded time
# or number of executions and reports the executions, the seconds and whether the run was clean.
# Not part of ctest.
#
#   tests/fuzz/run_fuzzer.sh TARGET [SECONDS | --runs N]     default 60 s
#
# TARGET: c3d        the C3D reader (ReadC3dBuffer)
#         trc        the TRC reader (ReadTrcText)
#         markerset  the marker-set YAML loader (ParseMarkerSet, then MatchLabels)
#         model      the performer-model and reference-pose YAML loaders
#         all        each of them in turn
# One line per target on stdout: "<target>: N executions in S s (C s of CPU, R per CPU second),
# clean" or "..., FINDING ...".
# The fuzzer runs under nice -n 19 (MIMIC_FUZZ_NICE), one process; ASan records 4 frames of each
# allocation's stack (ASAN_OPTIONS overrides), the cost of the YAML targets being mostly allocation.
#
# Environment: MIMIC_FUZZ_DIR  build and corpus folder (default <repo>/build-fuzz; one folder per
#                              target beneath it)
#              CXX             a clang++ with libFuzzer (default: the first of clang++,
#                              clang++-14 .. clang++-19 that can link -fsanitize=fuzzer)
#              MIMIC_DATA_DIR  shared data folder holding mocap/ (default <repo>/../shared/data)
#              MIMIC_FUZZ_MAX_LEN  largest input the fuzzer makes, bytes (default per target:
#                              c3d 65536, trc 16384, markerset 4096, model 8192)
# Exit status: 0 clean, 1 a finding (the input is saved in MIMIC_FUZZ_DIR/TARGET/artifacts/), 2 set-up.
set -euo pipefail

usage() { echo "usage: $0 c3d|trc|markerset|model|all [SECONDS | --runs N]" >&2; exit 2; }
[ $# -ge 1 ] || usage
target="$1"
shift
case "$target" in c3d | trc | markerset | model | all) ;; *) usage ;; esac
limit=(-max_total_time=60)
case "${1:-}" in
  --runs) [ $# -eq 2 ] || usage; limit=(-runs="$2"); shift 2 ;;
  '') ;;
  *) [ $# -eq 1 ] || usage; limit=(-max_total_time="$1"); shift ;;
esac
case "${limit[0]#*=}" in '' | *[!0-9]*) usage ;; esac
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="${MIMIC_FUZZ_DIR:-$root/build-fuzz}"
data="${MIMIC_DATA_DIR:-$root/../shared/data}"
mkdir -p "$out"
log() { printf 'run_fuzzer: %s\n' "$*" >&2; }

# a clang that can link libFuzzer (Debian's clang needs libclang-rt-<version>-dev)
probe="$out/probe"
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' \
  > "$probe.cc"
cxx=""
for candidate in ${CXX:-} clang++ clang++-14 clang++-15 clang++-16 clang++-17 clang++-18 clang++-19; do
  command -v "$candidate" > /dev/null 2>&1 || continue
  if "$candidate" -fsanitize=fuzzer "$probe.cc" -o "$probe" > /dev/null 2>&1; then
    cxx="$candidate"
    break
  fi
done
if [ -z "$cxx" ]; then
  log "no clang++ with libFuzzer found (install clang and libclang-rt-<version>-dev, or set CXX)"
  exit 2
fi
log "compiler: $("$cxx" --version | head -n 1)"

eigen="$(pkg-config --cflags eigen3 2> /dev/null || echo -I/usr/include/eigen3)"
common=(-std=c++20 -g -O2 -fno-omit-frame-pointer -I"$root" $eigen
        -DMIMIC_BUILD_SOURCE_DIR="\"$root\"" -DMIMIC_INSTALL_RESOURCE_DIR="\"/usr/share/mimic\"")
c="$root/core"

# Per target: the fuzzer's name, the core sources both the fuzzer and its seed writer link, the seed
# writer's extra sources, libraries, the default largest input, and the shared seeds (a folder
# and a find expression; files are linked, never copied).
configure() {
  libs=()
  extra_seed_sources=()
  shared_dirs=()
  shared_match=()
  case "$1" in
    c3d)
      name=c3d_reader max_len=65536
      sources=("$c"/capture/c3d_reader.cc "$c"/capture/c3d_parameters.cc "$c"/capture/c3d_format.cc)
      extra_seed_sources=("$c"/capture/c3d_writer.cc)
      shared_dirs=("$data/mocap") shared_match=(-iname '*.c3d') ;;
    trc)
      name=trc_reader max_len=16384
      sources=("$c"/capture/trc_reader.cc)
      shared_dirs=("$data/mocap") shared_match=(-iname '*.trc') ;;
    markerset)
      name=marker_set max_len=4096
      sources=("$c"/markerset/marker_set.cc "$c"/markerset/glob.cc "$c"/kinematics/body_part.cc
               "$c"/resources/resource_path.cc)
      libs=(-lyaml-cpp)
      shared_dirs=("$root/core/markersets") shared_match=(-name '*.yaml') ;;
    model)
      name=performer_model max_len=8192
      sources=("$c"/model/performer_model.cc "$c"/model/reference_pose.cc "$c"/kinematics/kinematic_model.cc
               "$c"/kinematics/forward_kinematics.cc "$c"/kinematics/body_part.cc "$c"/kinematics/twist.cc
               "$c"/resources/resource_path.cc)
      libs=(-lyaml-cpp $(pkg-config --libs urdfdom tinyxml2))
      shared_dirs=("$root/sim/db" "$root/core/markersets") shared_match=(-name '*.yaml') ;;
    *) usage ;;
  esac
  max_len="${MIMIC_FUZZ_MAX_LEN:-$max_len}"
}

# Builds, seeds and runs one target; prints its line; returns 0 clean, 1 a finding.
run_target() {
  configure "$1"
  local dir="$out/$1" fuzzer="$out/${name}_fuzzer" seeder="$out/${name}_fuzz_seeds"
  mkdir -p "$dir/corpus" "$dir/seeds" "$dir/seeds_shared" "$dir/artifacts"

  # build when a file of the target's (its tests/fuzz files, the folders of its sources) is newer
  local deps=("$root/tests/fuzz/${name}_"* "$root/tests/fuzz/fuzz_check.h" "$root/tests/fuzz/coverage_ignorelist.txt"
              "$root/tests/fuzz/run_fuzzer.sh")
  local s
  for s in "${sources[@]}"; do deps+=("$(dirname "$s")"); done
  if [ ! -x "$fuzzer" ] || [ ! -x "$seeder" ] || [ -n "$(find "${deps[@]}" -newer "$fuzzer" -print -quit)" ]; then
    log "building $fuzzer"
    "$cxx" "${common[@]}" -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
      -fsanitize-coverage-ignorelist="$root/tests/fuzz/coverage_ignorelist.txt" \
      "$root/tests/fuzz/${name}_fuzzer.cc" "${sources[@]}" "${libs[@]}" -o "$fuzzer"
    "$cxx" "${common[@]}" "$root/tests/fuzz/${name}_fuzz_seeds.cc" "${sources[@]}" "${extra_seed_sources[@]}" \
      "${libs[@]}" -o "$seeder"
  fi

  # seeds: generated files, and links to the repository's and the shared files (never copies)
  find "$dir/seeds" -type f -delete
  "$seeder" "$dir/seeds" >&2
  find "$dir/seeds_shared" -type l -delete
  local shared=0 d f
  for d in "${shared_dirs[@]}"; do
    [ -d "$d" ] || { log "$d absent: no seeds from it"; continue; }
    while IFS= read -r -d '' f; do
      ln -sf "$f" "$dir/seeds_shared/$(printf '%s' "${f#"$(dirname "$d")"/}" | tr '/' '_')"
      shared=$((shared + 1))
    done < <(find "$d" -type f "${shared_match[@]}" -print0)
  done
  log "$1 seeds: $(find "$dir/seeds" -type f | wc -l) generated, $shared linked (first $max_len bytes)"

  # run: the first corpus folder collects new inputs; the others are read-only seeds
  local dict=() status start seconds runs
  [ -f "$root/tests/fuzz/${name}_fuzzer.dict" ] && dict=(-dict="$root/tests/fuzz/${name}_fuzzer.dict")
  log "fuzzing $1 (${limit[*]})"
  start="$(date +%s)"
  set +e
  # the CPU seconds the fuzzer got (user + system): on a shared machine under nice 19 they, not
  # the wall-clock seconds, say how fast the target is
  local TIMEFORMAT='%U %S'
  { time ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:malloc_context_size=4}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
    nice -n "${MIMIC_FUZZ_NICE:-19}" "$fuzzer" "$dir/corpus" "$dir/seeds" "$dir/seeds_shared" \
    "${dict[@]}" "${limit[@]}" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$dir/artifacts/" > "$dir/fuzz.log" 2>&1; } 2> "$dir/cpu"
  status=$?
  set -e
  seconds=$(($(date +%s) - start))
  cpu="$(awk '{ printf "%.0f", $1 + $2 }' "$dir/cpu" 2> /dev/null)"
  runs="$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$dir/fuzz.log" | grep -Eo '[0-9]+$' | tail -n 1)"
  [ -n "$runs" ] || runs="$(grep -Eo 'Done [0-9]+ runs' "$dir/fuzz.log" | grep -Eo '[0-9]+' | tail -n 1)"
  local rates="${runs:-?} executions in $seconds s (${cpu:-?} s of CPU"
  [ -n "$runs" ] && [ "${cpu:-0}" -gt 0 ] && rates+=", $((runs / cpu)) per CPU second"
  rates+=")"
  if [ "$status" -eq 0 ]; then
    echo "$1: $rates, clean (no crash, no sanitizer report)"
    return 0
  fi
  echo "$1: $rates, FINDING (exit $status); log $dir/fuzz.log, inputs in $dir/artifacts/"
  tail -n 40 "$dir/fuzz.log" >&2
  return 1
}

targets=("$target")
[ "$target" = all ] && targets=(c3d trc markerset model)
result=0
for t in "${targets[@]}"; do
  run_target "$t" || result=1
done
exit "$result"
