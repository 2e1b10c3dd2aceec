#!/usr/bin/env bash
# Builds the libFuzzer target for the C3D reader (clang, -fsanitize=fuzzer,address,undefined)
# against the core/capture sources it needs, seeds a corpus with generated C3D files and the
# shared real recordings (if present; linked, not copied), runs it for a bounded time and reports
# the number of executions and whether the run was clean. Not part of ctest.
#
#   tests/fuzz/run_c3d_fuzzer.sh [SECONDS]        default 60
#
# Environment: MIMIC_FUZZ_DIR  build and corpus folder (default <repo>/build-fuzz)
#              CXX             a clang++ with libFuzzer (default: the first of clang++,
#                              clang++-14 .. clang++-19 that can link -fsanitize=fuzzer)
#              MIMIC_DATA_DIR  shared data folder holding mocap/ (default <repo>/../shared/data)
#              MIMIC_FUZZ_MAX_LEN  largest input the fuzzer makes, bytes (default 65536)
# Exit status: 0 clean, 1 a finding (the input is saved in MIMIC_FUZZ_DIR/artifacts/), 2 set-up.
set -euo pipefail

seconds="${1:-60}"
case "$seconds" in '' | *[!0-9]*) echo "usage: $0 [SECONDS]" >&2; exit 2 ;; esac
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="${MIMIC_FUZZ_DIR:-$root/build-fuzz}"
data="${MIMIC_DATA_DIR:-$root/../shared/data}"
max_len="${MIMIC_FUZZ_MAX_LEN:-65536}"
mkdir -p "$out/corpus" "$out/seeds" "$out/artifacts"
log() { printf 'run_c3d_fuzzer: %s\n' "$*" >&2; }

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

# build: the fuzzer and the seed writer, from the sources they need (no CMake, no mimic_core)
eigen="$(pkg-config --cflags eigen3 2> /dev/null || echo -I/usr/include/eigen3)"
common=(-std=c++20 -g -O1 -fno-omit-frame-pointer -I"$root" $eigen)
reader_sources=("$root"/core/capture/c3d_reader.cc "$root"/core/capture/c3d_parameters.cc
                "$root"/core/capture/c3d_format.cc)
log "building $out/c3d_reader_fuzzer"
"$cxx" "${common[@]}" -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  "$root"/tests/fuzz/c3d_reader_fuzzer.cc "${reader_sources[@]}" -o "$out/c3d_reader_fuzzer"
"$cxx" "${common[@]}" "$root"/tests/fuzz/c3d_fuzz_seeds.cc "$root"/core/capture/c3d_writer.cc \
  "${reader_sources[@]}" -o "$out/c3d_fuzz_seeds"

# seeds: generated files, and links to the real recordings (never copies)
"$out/c3d_fuzz_seeds" "$out/seeds" >&2
mkdir -p "$out/seeds_shared"
find "$out/seeds_shared" -type l -delete
shared=0
if [ -d "$data/mocap" ]; then
  while IFS= read -r -d '' f; do
    ln -sf "$f" "$out/seeds_shared/$(printf '%s' "${f#"$data"/mocap/}" | tr '/' '_')"
    shared=$((shared + 1))
  done < <(find "$data/mocap" -iname '*.c3d' -print0)
fi
log "seeds: $(find "$out/seeds" -type f | wc -l) generated, $shared shared recordings (first $max_len bytes)"

# run: the first corpus folder collects new inputs; the others are read-only seeds
log "fuzzing for $seconds s"
set +e
ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
  "$out/c3d_reader_fuzzer" "$out/corpus" "$out/seeds" "$out/seeds_shared" \
  -dict="$root/tests/fuzz/c3d_reader_fuzzer.dict" -max_total_time="$seconds" -max_len="$max_len" \
  -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$out/artifacts/" \
  > "$out/fuzz.log" 2>&1
status=$?
set -e

runs="$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$out/fuzz.log" | grep -Eo '[0-9]+$' | tail -n 1)"
[ -n "$runs" ] || runs="$(grep -Eo 'Done [0-9]+ runs' "$out/fuzz.log" | grep -Eo '[0-9]+' | tail -n 1)"
if [ "$status" -eq 0 ]; then
  echo "c3d_reader_fuzzer: ${runs:-?} executions in $seconds s, clean (no crash, no sanitizer report)"
  exit 0
fi
echo "c3d_reader_fuzzer: ${runs:-?} executions, FINDING (exit $status); log $out/fuzz.log, inputs in $out/artifacts/"
tail -n 40 "$out/fuzz.log" >&2
exit 1
