#!/usr/bin/env bash
# Wall time and peak memory of `stmc generate` on long timelines (docs/performance.md, "Long
# timelines"): for each duration D, a walk on the legs for all of D (one prompt, cut into 10 s
# pieces) and a 3 s wave of the right hand every 20 s, with the shipped model, one thread.
#
#   bench/long_timelines.sh [STMC_BINARY] [--steps N] [--durations "15 60 300 600"]
#
# Prints one line per duration: seconds, frames, prompts, crops of the plan, wall s, peak MB.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/stmc
steps=""
durations="15 60 300 600"
while [ $# -gt 0 ]; do
  case "$1" in
    --steps) steps="--sampler ddim --steps $2"; shift 2 ;;
    --durations) durations="$2"; shift 2 ;;
    *) bin="$1"; shift ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf 'duration_s frames prompts crops wall_s peak_mb\n'
for d in $durations; do
  tl="$work/long_$d.txt"
  echo "walk forward # 0.0 # $d.0 # legs" > "$tl"
  for ((s = 5; s + 3 <= d; s += 20)); do
    echo "wave the right hand # $s.0 # $((s + 3)).0 # right arm" >> "$tl"
  done
  prompts=$(wc -l < "$tl")
  crops=$("$bin" plan "$tl" | python3 -c 'import json,sys; print(len(json.load(sys.stdin)[0]["all_intervals"]))')
  # shellcheck disable=SC2086
  /usr/bin/time -v "$bin" generate "$tl" -o "$work/out_$d.json" --threads 1 --seed 1 -q $steps \
    2> "$work/time_$d.txt"
  wall=$(grep 'Elapsed (wall clock)' "$work/time_$d.txt" | awk '{print $NF}')
  rss=$(grep 'Maximum resident set size' "$work/time_$d.txt" | awk '{print $NF}')
  printf '%s %s %s %s %s %s\n' "$d" "$((d * 20))" "$prompts" "$crops" "$wall" "$((rss / 1024))"
done
