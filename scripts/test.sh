#!/usr/bin/env bash
# Builds (incrementally) and runs every test: unit, golden conformance (STMC_GOLDEN_DIR,
# default ../shared/golden) and the scripted checks against real clients (Blender, numpy).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/CMakeCache.txt ] || cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"
