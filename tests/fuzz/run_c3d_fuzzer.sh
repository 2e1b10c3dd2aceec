#!/usr/bin/env bash
# The C3D reader's fuzzer: tests/fuzz/run_fuzzer.sh c3d [SECONDS | --runs N] (see there).
exec "$(dirname "${BASH_SOURCE[0]}")/run_fuzzer.sh" c3d "$@"
