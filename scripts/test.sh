#!/usr/bin/env bash
# Builds (incrementally) and runs every test: unit, golden conformance (STMC_GOLDEN_DIR,
# default ../shared/golden) and the scripted checks against real clients (Blender, numpy).
# Without arguments it then runs the sanitizer pass (scripts/fuzz.sh --ci, in build-fuzz): the
# readers' unit tests under ASan + UBSan and each libFuzzer harness for 4 s
# (STMC_SKIP_SANITIZERS=1 skips it). Arguments go to ctest (e.g. -R Timeline) and skip it.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/CMakeCache.txt ] || cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
if [ $# -eq 0 ] && [ "${STMC_SKIP_SANITIZERS:-0}" != 1 ]; then
  scripts/fuzz.sh --ci
fi
