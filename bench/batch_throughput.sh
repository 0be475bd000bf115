#!/usr/bin/env bash
# Timelines per second of `stmc eval run --batch B` (docs/performance.md, "Batches"): the first
# N stmc_mtt timelines with the shipped model (its sampler and context), generated B at a time in
# the same denoiser forwards (GenerateOptions::seeds: each timeline its own seed, so the motions
# are the batch-1 ones). The generation time is what eval run measures (seconds per timeline,
# scoring excluded); each batch size writes a fresh cache. Also checks that the tables agree.
#
#   bench/batch_throughput.sh [STMC_BINARY] --data DATASET [--limit 32] [--batches "1 4 16"]
#                             [--threads 1] [--methods stmc]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/stmc
data=""
limit=32
batches="1 4 16"
threads=1
methods=stmc
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift 2 ;;
    --limit) limit="$2"; shift 2 ;;
    --batches) batches="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --methods) methods="$2"; shift 2 ;;
    *) bin="$1"; shift ;;
  esac
done
[ -n "$data" ] || { echo "give --data DATASET (a stmc data build folder)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf 'batch timelines threads s_per_timeline timelines_per_s wall_s\n'
first=""
for b in $batches; do
  t0=$(date +%s.%N)
  "$bin" eval run --benchmark bench/mtt/stmc_mtt.json --data "$data" --methods "$methods" \
    --out "$work/b$b" --threads "$threads" --limit "$limit" --batch "$b" > /dev/null 2> "$work/b$b.log"
  t1=$(date +%s.%N)
  res="$work/b$b/results-limit$limit.json"
  /usr/bin/python3 - "$res" "$b" "$limit" "$threads" "$t0" "$t1" <<'PY'
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
s = rows[1]["seconds_per_timeline"]
print(sys.argv[2], sys.argv[3], sys.argv[4], f"{s:.3f}", f"{1 / s:.3f}",
      f"{float(sys.argv[6]) - float(sys.argv[5]):.1f}")
PY
  if [ -z "$first" ]; then first="$res"; else
    /usr/bin/python3 - "$first" "$res" <<'PY'
import json, sys
a, b = (json.load(open(p))["rows"] for p in sys.argv[1:3])
worst = 0.0
for ra, rb in zip(a, b):
    for k, v in ra.items():
        if isinstance(v, float) and k != "seconds_per_timeline" and isinstance(rb.get(k), float):
            if v == v and rb[k] == rb[k]:
                worst = max(worst, abs(v - rb[k]) / max(1.0, abs(v)))
print(f"#   table against batch 1: max relative difference {worst:.2e}")
PY
  fi
done
