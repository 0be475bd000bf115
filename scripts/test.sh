#!/usr/bin/env bash
# Builds (incrementally, warnings as errors: STMC_WERROR) and runs every test: unit, golden
# conformance (STMC_GOLDEN_DIR, default ../shared/golden), the include-direction check, the
# example program and the scripted checks against real clients (Blender, numpy).
# Without arguments it then runs the sanitizer pass (scripts/fuzz.sh --ci, in build-fuzz): the
# readers' unit tests under ASan + UBSan and each libFuzzer harness for 4 s
# (STMC_SKIP_SANITIZERS=1 skips it), and the format check (scripts/check_format.sh;
# STMC_SKIP_FORMAT=1 skips it). Arguments go to ctest (e.g. -R Timeline) and skip both.
set -euo pipefail
cd "$(dirname "$0")/.."
# The same configuration as scripts/setup.sh, so that CI builds once.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DSTMC_WERROR="${STMC_WERROR:-ON}" > /dev/null
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
if [ $# -eq 0 ] && [ "${STMC_SKIP_SANITIZERS:-0}" != 1 ]; then
  scripts/fuzz.sh --ci
fi
if [ $# -eq 0 ] && [ "${STMC_SKIP_FORMAT:-0}" != 1 ]; then
  scripts/check_format.sh
fi
