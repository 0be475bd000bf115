#!/usr/bin/env bash
# Reproduces the shipped model models/stmc-small.safetensors from the motion capture in
# ../shared (docs/training.md, models/MODEL_CARD.md): extracts the BVH tarballs, builds the two
# datasets (the base one, and one with the forward walks also played backwards), trains the base
# model in six phases, each a --resume of the last with its own config (PHASES below), then
# fine-tunes it on the reversed-walk set in two stages (FINETUNES below, each an --init-from of
# the last), and copies the last stage's EMA model into models/.
#   scripts/train_default_model.sh [MINUTES]   # wall-time budget per call, default 600
# ~8.1 h on one free core of a 2-vCPU VM: 6 h 22 min base, 90 + 15.5 min fine-tunes
# (models/MODEL_CARD.md). Interrupted (or out of budget)? Run it again: it continues from the
# last checkpoint (stmc train --resume), exactly. Shortcuts from the committed training states:
#   models/stmc-small-base.checkpoint.safetensors -> $STMC_WORK/run/checkpoint.safetensors
#     (the base at step 39,492: only the ~106 min of fine-tunes are left), or
#   models/stmc-small-train.checkpoint.safetensors -> $STMC_WORK/run_tail/checkpoint.safetensors
#     (the shipped model's own state, step 49,500: the model file is written with no step trained).
# STMC_BASE_ONLY=1 stops after the base phases and ships that model (the model shipped before
# 2026-12-14). Work folders: $STMC_WORK (default /tmp/stmc_work): mocap/, dataset/, run/,
# dataset_rev/, run_ft/, run_tail/.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-600}
# config : last step of its phase. STMC_TOTAL_STEPS=N stops the base at step N and ships it (a
# quick trial; no fine-tune).
PHASES=(
  configs/small.json:7500                 # base
  configs/small-compose.json:9552         # + body-part composition
  configs/small-compose-continue.json:14098  # + micro-batches
  configs/small-compose-decay.json:30500  # + cosine lr decay 2e-4 -> 2e-5
  configs/small-feet.json:32000           # + root weight 10, foot velocity 0.2 / contact 0.5
  configs/small-feet-strong.json:39492    # foot velocity 0.5 / contact 1.5
)
total=${STMC_TOTAL_STEPS:-${PHASES[-1]##*:}}
shared=${STMC_SHARED:-../shared}
work=${STMC_WORK:-/tmp/stmc_work}
stmc=build/stmc
[ -x "$stmc" ] || { echo "build first: scripts/setup.sh"; exit 1; }
mkdir -p "$work/mocap"
for f in "$shared"/mocap/*.tar.xz; do
  n=$(basename "$f" .tar.xz)
  [ -d "$work/mocap/$n" ] || { echo "extracting $n"; mkdir -p "$work/mocap/$n"; tar xJf "$f" -C "$work/mocap/$n"; }
done
[ -d "$work/mocap/cmu-131-bvh11" ] || tar xJf "$shared/mocap-extra/cmu-131-bvh11.tar.xz" -C "$work/mocap"
cp -n "$shared/mocap/kitml-cmu-sentences.json" "$work/mocap/" 2> /dev/null || true
build_dataset() {  # OUT REVERSE: stmc data build unless OUT already holds a dataset
  [ -f "$1/index.json" ] || "$stmc" data build --mocap "$work/mocap" --out "$1" --reverse "$2" \
    --glove "$shared/text/glove.6B.100d.top40k.txt.xz" --vocab-texts "$shared/golden/mtt/texts.txt"
}
# The phases below were trained without the time-reversed walks (docs/data.md).
build_dataset "$work/dataset" none
# One intra-op thread and one BLAS thread: fastest on a small shared CPU (docs/training.md).
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
run=$work/run
step() {  # [RUN]: the step RUN's checkpoint is at (0 without one); RUN defaults to $run
  local dir=${1:-$run}
  [ -f "$dir/history.json" ] || { echo 0; return; }
  grep -o '"step": *[0-9]*' "$dir/history.json" | tail -1 | grep -o '[0-9]*$'
}
# The fine-tunes: on the dataset with the forward walks also played backwards (docs/data.md),
# normalized with the base dataset's statistics (the weights were trained with that normalizer).
# run:config:last step; each stage starts (--init-from) from the previous one's checkpoint.
FINETUNES=(
  run_ft:configs/small-feet-reversed-from39492-b600.json:48000        # lr 2e-4 -> 1e-5, balancing 600
  run_tail:configs/small-feet-reversed-from48000-b600-mix40.json:49500  # lr 6e-5 -> 1e-5, mix_parts 0.4
)
base_only=0
[ "${STMC_BASE_ONLY:-0}" = 0 ] && [ -z "${STMC_TOTAL_STEPS:-}" ] || base_only=1
first=-1  # the last fine-tune stage holding a checkpoint (e.g. a committed one copied in): it
for i in "${!FINETUNES[@]}"; do  # continues from there, skipping the base and earlier stages
  [ ! -f "$work/${FINETUNES[$i]%%:*}/checkpoint.safetensors" ] || first=$i
done
[ $base_only = 0 ] || first=-1
for p in "${PHASES[@]}"; do
  [ "$first" -lt 0 ] || break
  config=${p%%:*} to=${p##*:}
  [ "$to" -le "$total" ] || to=$total
  resume=()  # a fresh run without a checkpoint, else --resume with this phase's config
  [ ! -f "$run/checkpoint.safetensors" ] || resume=(--resume)
  if [ ${#resume[@]} -eq 0 ] || [ "$(step)" -lt "$to" ]; then
    "$stmc" train --data "$work/dataset" --out "$run" "${resume[@]}" --config "$config" \
      --threads 1 --max-steps "$to" --max-minutes "$minutes"
  fi
  [ "$(step)" -ge "$to" ] || break  # out of time: run me again
  [ "$to" -lt "$total" ] || break
done
[ "$first" -ge 0 ] || [ "$(step)" -ge "$total" ] || { echo "not finished (step $(step) of $total): run me again"; exit 1; }
ship() {  # RUN: its EMA model file into models/, atomically, with the shipped sampling defaults
  # (DDIM, own crop context: models/MODEL_CARD.md "Sampler", docs/composition.md)
  "$stmc" convert "$1/model.safetensors" -o models/stmc-small.safetensors.tmp.safetensors \
    --sampler ddim --context own
  mv models/stmc-small.safetensors.tmp.safetensors models/stmc-small.safetensors
  echo "trained: models/stmc-small.safetensors (history: $1/history.json)"
}
[ $base_only = 0 ] || { ship "$run"; exit 0; }
build_dataset "$work/dataset_rev" walk=walk_backwards
prev=$run
[ "$first" -ge 0 ] || first=0
for f in "${FINETUNES[@]:$first}"; do
  IFS=: read -r name config to <<< "$f"
  dir=$work/$name
  args=(--init-from "$prev/checkpoint.safetensors")
  [ ! -f "$dir/checkpoint.safetensors" ] || args=(--resume)
  if [ "${args[0]}" = --init-from ] || [ "$(step "$dir")" -lt "$to" ] || [ ! -f "$dir/model.safetensors" ]; then
    "$stmc" train --data "$work/dataset_rev" --stats "$work/dataset/stats.safetensors" --out "$dir" \
      "${args[@]}" --config "$config" --threads 1 --max-steps "$to" --max-minutes "$minutes"
  fi
  [ "$(step "$dir")" -ge "$to" ] || { echo "fine-tune $name not finished: run me again"; exit 1; }
  prev=$dir
done
ship "$prev"
