#!/usr/bin/env bash
# Reproduces the shipped model models/stmc-small.safetensors from the motion capture in
# ../shared (docs/training.md, models/MODEL_CARD.md): extracts the BVH tarballs, builds the
# dataset and trains in the shipped model's four phases: configs/small.json to step 7,500,
# configs/small-compose.json (body-part composition) to 9,552, configs/small-compose-continue.json
# (the same with micro-batches) to 14,098, then configs/small-compose-decay.json (cosine lr decay)
# to the end, and copies the EMA model into models/.
#   scripts/train_default_model.sh [MINUTES]   # wall-time budget per call, default 600
# ~5 h on one free core of a 2-vCPU VM (models/MODEL_CARD.md). Interrupted (or out of budget)?
# Run it again: it continues from the checkpoint (stmc train --resume), exactly. To start from
# the committed step-14,098 checkpoint instead of step 0, copy
# models/stmc-small-train.checkpoint.safetensors to $STMC_WORK/run/checkpoint.safetensors first.
# Work folders: $STMC_WORK (default /tmp/stmc_work): mocap/, dataset/, run/.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-600}
phase1=${STMC_PHASE1_STEPS:-7500}
phase2=${STMC_PHASE2_STEPS:-9552}
phase3=${STMC_PHASE3_STEPS:-14098}
total=${STMC_TOTAL_STEPS:-30500}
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
if [ ! -f "$work/dataset/index.json" ]; then
  "$stmc" data build --mocap "$work/mocap" --out "$work/dataset" \
    --glove "$shared/text/glove.6B.100d.top40k.txt.xz" --vocab-texts "$shared/golden/mtt/texts.txt"
fi
# One intra-op thread and one BLAS thread: fastest on a small shared CPU (docs/training.md).
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
run=$work/run
step() {  # the step the checkpoint is at (0 without one)
  [ -f "$run/history.json" ] || { echo 0; return; }
  grep -o '"step": *[0-9]*' "$run/history.json" | tail -1 | grep -o '[0-9]*$'
}
if [ ! -f "$run/checkpoint.safetensors" ]; then
  "$stmc" train --data "$work/dataset" --config configs/small.json --out "$run" --threads 1 \
    --max-steps "$phase1" --max-minutes "$minutes"
elif [ "$(step)" -lt "$phase1" ]; then
  "$stmc" train --data "$work/dataset" --out "$run" --resume --threads 1 \
    --max-steps "$phase1" --max-minutes "$minutes"
fi
resume_to() {  # resume_to CONFIG STEPS: continue the run with CONFIG up to STEPS (at most $total)
  local to=$2
  [ "$to" -le "$total" ] || to=$total
  [ "$(step)" -lt "$to" ] || return 0
  "$stmc" train --data "$work/dataset" --out "$run" --resume --config "$1" \
    --threads 1 --max-steps "$to" --max-minutes "$minutes"
}
s=$(step)
[ "$s" -lt "$phase1" ] || [ "$s" -ge "$phase2" ] || resume_to configs/small-compose.json "$phase2"
s=$(step)
[ "$s" -lt "$phase2" ] || [ "$s" -ge "$phase3" ] || resume_to configs/small-compose-continue.json "$phase3"
s=$(step)
[ "$s" -lt "$phase3" ] || resume_to configs/small-compose-decay.json "$total"
[ "$(step)" -ge "$total" ] || { echo "not finished (step $(step) of $total): run me again"; exit 1; }
cp "$work/run/model.safetensors" models/stmc-small.safetensors.tmp
mv models/stmc-small.safetensors.tmp models/stmc-small.safetensors
echo "trained: models/stmc-small.safetensors (history: $work/run/history.json)"
