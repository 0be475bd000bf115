#!/usr/bin/env bash
# Speed-up of several ranks on one machine (docs/distributed.md): training steps/s of `stmc train`
# as one process and as WORLD ranks (--distributed, Gloo over the loopback), and timelines/s of
# `stmc eval run` as one process and as WORLD ranks. One libtorch thread per rank.
#
#   bench/distributed.sh --data DATASET [--config CONFIG] [--steps N] [--world W]
#                        [--benchmark MANIFEST --limit K] [STMC_BINARY]
#
# Prints one line per run: what, ranks, steps or timelines, wall seconds, rate, and the bytes of
# gradients all-reduced per step (from the trainer's log).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/stmc
data=""
config=configs/small.json
steps=40
world=2
benchmark=""
limit=8
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --world) world="$2"; shift 2 ;;
    --benchmark) benchmark="$2"; shift 2 ;;
    --limit) limit="$2"; shift 2 ;;
    *) bin="$1"; shift ;;
  esac
done
[ -n "$data" ] || { echo "bench/distributed.sh: --data DATASET is required" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
now() { date +%s.%N; }
minus() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.1f", a - b}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.3f", a / b}'; }
# The training rate excludes the start-up (loading, the first validation): the log's last
# "it/s" window average over the steps after the first log line.
train_rate() { grep -o '[0-9.]* it/s' "$1" | tail -n +2 | awk '{s+=$1; n++} END {if (n) printf "%.3f", s/n; else print "nan"}'; }

printf 'what ranks units wall_s rate bytes_per_step\n'
# A config copy that validates rarely and logs often.
cfg="$work/config.json"
/usr/bin/python3 - "$config" "$cfg" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c.setdefault("train", {}).update({"val_every": 100000, "checkpoint_every": 100000, "log_every": 5})
json.dump(c, open(sys.argv[2], "w"))
PY
t0=$(now)
"$bin" train --data "$data" --config "$cfg" --out "$work/t1" --threads 1 --max-steps "$steps" > /dev/null 2> "$work/t1.log"
t1=$(now)
printf 'train 1 %s %s %s -\n' "$steps" "$(minus "$t1" "$t0")" "$(train_rate "$work/t1.log")"
p=$(port)
t0=$(now)
for ((r = 0; r < world; r++)); do
  RANK=$r WORLD_SIZE=$world MASTER_ADDR=127.0.0.1 MASTER_PORT=$p \
    "$bin" train --data "$data" --config "$cfg" --out "$work/t$world.r$r" --threads 1 \
    --max-steps "$steps" --distributed > /dev/null 2> "$work/t$world.$r.log" &
done
wait
t1=$(now)
bytes=$(grep -o '[0-9.]* MB of gradients' "$work/t$world.0.log" | awk '{print $1 "e6"}')
printf 'train %s %s %s %s %s\n' "$world" "$steps" "$(minus "$t1" "$t0")" \
  "$(train_rate "$work/t$world.0.log")" "$bytes"

if [ -n "$benchmark" ]; then
  args=(eval run --benchmark "$benchmark" --data "$data" --methods stmc --threads 1 --limit "$limit")
  t0=$(now)
  "$bin" "${args[@]}" --out "$work/e1" > /dev/null 2> "$work/e1.log"
  t1=$(now)
  w=$(minus "$t1" "$t0")
  printf 'eval 1 %s %s %s -\n' "$limit" "$w" "$(ratio "$limit" "$w")"
  p=$(port)
  t0=$(now)
  for ((r = 0; r < world; r++)); do
    RANK=$r WORLD_SIZE=$world MASTER_ADDR=127.0.0.1 MASTER_PORT=$p \
      "$bin" "${args[@]}" --out "$work/e$world" --distributed > /dev/null 2> "$work/e$world.$r.log" &
  done
  wait
  t1=$(now)
  w=$(minus "$t1" "$t0")
  printf 'eval %s %s %s %s -\n' "$world" "$limit" "$w" "$(ratio "$limit" "$w")"
  cmp <(grep -v seconds_per_timeline "$work/e1/results-limit$limit.json" | grep -v '"generated"') \
      <(grep -v seconds_per_timeline "$work/e$world/results-limit$limit.json" | grep -v '"generated"') \
    && echo "eval tables: equal (seconds per timeline aside)"
fi
