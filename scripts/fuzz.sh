#!/usr/bin/env bash
# The libFuzzer harnesses of fuzz/ (docs/reliability.md), built with ASan and UBSan by Debian's
# clang 14 (libfuzzer-14-dev) in a torch-free build folder of their own (build-fuzz).
#
#   scripts/fuzz.sh                     # every harness for 60 s
#   scripts/fuzz.sh --runs 1000000      # every harness for a million executions
#   scripts/fuzz.sh --seconds 5 bvh npz # some harnesses for 5 s
#   scripts/fuzz.sh --unit-tests        # every torch-free unit test under ASan + UBSan
#   scripts/fuzz.sh --ci                # what scripts/test.sh runs: the readers' unit tests
#                                       # (stmc_reader_tests, torch-free, no stmc program) under
#                                       # ASan + UBSan, then 4 s per harness
#
# Seeds: fuzz_make_seeds writes them from the project's own files (build-fuzz/seeds); what a
# run finds is kept in build-fuzz/corpus/<harness>. A crash, leak, timeout or sanitizer report
# fails the script and leaves the input in build-fuzz/artifacts/. Environment: STMC_FUZZ_BUILD
# (the folder, default build-fuzz), STMC_FUZZ_JOBS (build parallelism, default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."

build="${STMC_FUZZ_BUILD:-build-fuzz}"
jobs="${STMC_FUZZ_JOBS:-$(nproc)}"
all=(timeline_text timeline_json bvh motion_json npz safetensors pickle http_request)
seconds=60
runs=""
unit=0        # 1: the readers' tests (stmc_reader_tests); 2: every torch-free test
fuzz=1
harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --unit-tests) unit=2; fuzz=0; shift ;;
    --ci) seconds=4; unit=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
[ ${#harnesses[@]} -eq 0 ] && harnesses=("${all[@]}")

for tool in clang++-14 clang-14; do
  if ! command -v "$tool" > /dev/null; then
    echo "fuzz.sh: $tool not found (Debian: apt-get install clang-14 libfuzzer-14-dev)" >&2
    exit 2
  fi
done

san="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
    -DSTMC_WITH_TORCH=OFF -DSTMC_FUZZ=ON -DSTMC_BUILD_BENCH=OFF \
    -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" > /dev/null
fi

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp:${LSAN_OPTIONS:-}"

if [ "$unit" = 1 ]; then
  cmake --build "$build" -j"$jobs" --target stmc_reader_tests
  echo "fuzz.sh: the readers' unit tests under ASan + UBSan"
  ctest --test-dir "$build" --output-on-failure -j"$jobs" -R '^sanitized\.'
elif [ "$unit" = 2 ]; then
  cmake --build "$build" -j"$jobs" --target stmc stmc_tests
  echo "fuzz.sh: the torch-free unit tests under ASan + UBSan"
  ctest --test-dir "$build" --output-on-failure -j"$jobs" -R '^[A-Z]' -E '^script\.'
fi

if [ "$fuzz" = 1 ]; then
  targets=(fuzz_make_seeds)
  for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
  cmake --build "$build" -j"$jobs" --target "${targets[@]}"
  rm -rf "$build/seeds"
  "$build/fuzz/fuzz_make_seeds" "$PWD" "$build/seeds"
  mkdir -p "$build/artifacts"
  for h in "${harnesses[@]}"; do
    mkdir -p "$build/corpus/$h"
    limit=(-max_total_time="$seconds")
    [ -n "$runs" ] && limit=(-runs="$runs")
    log="$build/fuzz_$h.log"
    if [ -n "$runs" ]; then what="$runs runs"; else what="$seconds s"; fi
    echo "fuzz.sh: $h ($what)"
    if ! "$build/fuzz/fuzz_$h" "${limit[@]}" -max_len=65536 -rss_limit_mb=2560 -timeout=20 \
        -print_final_stats=1 -artifact_prefix="$build/artifacts/$h-" \
        "$build/corpus/$h" "$build/seeds/$h" > "$log" 2>&1; then
      tail -n 40 "$log" >&2
      echo "fuzz.sh: $h FAILED (log $log, inputs in $build/artifacts/)" >&2
      exit 1
    fi
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | grep -o '[0-9]*' || echo "?")
    echo "fuzz.sh: $h ok: $execs executions, $speed/s, coverage $cov, corpus $(ls "$build/corpus/$h" | wc -l)"
  done
fi
