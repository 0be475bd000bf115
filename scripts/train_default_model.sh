#!/usr/bin/env bash
# Reproduces the shipped model models/stmc-small.safetensors from the motion capture in
# ../shared (docs/training.md, models/MODEL_CARD.md): extracts the BVH tarballs, builds the
# dataset and trains in the shipped model's phases, each a --resume of the last with its own
# config (the PHASES table below), and copies the EMA model into models/.
#   scripts/train_default_model.sh [MINUTES]   # wall-time budget per call, default 600
# ~6.3 h on one free core of a 2-vCPU VM (models/MODEL_CARD.md). Interrupted (or out of budget)?
# Run it again: it continues from the checkpoint (stmc train --resume), exactly. To start from
# the committed checkpoint (the shipped model's training state) instead of step 0, copy
# models/stmc-small-train.checkpoint.safetensors to $STMC_WORK/run/checkpoint.safetensors first.
# Work folders: $STMC_WORK (default /tmp/stmc_work): mocap/, dataset/, run/, dataset_rev/, run_ft/.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-600}
# config : last step of its phase. The final step can be lowered with STMC_TOTAL_STEPS.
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
for p in "${PHASES[@]}"; do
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
[ "$(step)" -ge "$total" ] || { echo "not finished (step $(step) of $total): run me again"; exit 1; }
cp "$run/model.safetensors" models/stmc-small.safetensors.tmp
mv models/stmc-small.safetensors.tmp models/stmc-small.safetensors
echo "trained: models/stmc-small.safetensors (history: $run/history.json)"
# STMC_REVERSED_FINETUNE=1: also the unshipped candidate of models/MODEL_CARD.md ("Time-reversed
# walks"): from the last phase's checkpoint, a fine-tune on the dataset with the forward walks
# also played backwards (docs/data.md), normalized with the base dataset's statistics, to step
# 46,470 (where that run's wall-time budget stopped it, before its cosine lr schedule ended).
# ~65 min more; the result stays in $STMC_WORK/run_ft (models/ is not touched).
[ "${STMC_REVERSED_FINETUNE:-0}" = 1 ] || exit 0
FT_CONFIG=configs/small-feet-reversed-from39492-lr2e-4.json FT_STEPS=46470
build_dataset "$work/dataset_rev" walk=walk_backwards
ft=$work/run_ft
ft_args=(--init-from "$run/checkpoint.safetensors")
[ ! -f "$ft/checkpoint.safetensors" ] || ft_args=(--resume)
if [ "$(step "$ft")" -lt "$FT_STEPS" ]; then
  "$stmc" train --data "$work/dataset_rev" --stats "$work/dataset/stats.safetensors" --out "$ft" \
    "${ft_args[@]}" --config "$FT_CONFIG" --threads 1 --max-steps "$FT_STEPS" --max-minutes "$minutes"
fi
[ "$(step "$ft")" -ge "$FT_STEPS" ] || { echo "fine-tune not finished: run me again"; exit 1; }
echo "fine-tuned candidate: $ft/model.safetensors (stmc probe --model $ft/model.safetensors)"
