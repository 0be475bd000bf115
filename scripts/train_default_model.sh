#!/usr/bin/env bash
# Reproduces the shipped model models/stmc-small.safetensors from the motion capture in
# ../shared (docs/training.md, models/MODEL_CARD.md): extracts the BVH tarballs, builds the
# dataset, trains configs/small.json and copies the EMA model into models/.
#   scripts/train_default_model.sh [MINUTES]      # training wall-time budget, default 140
# Re-running continues the same run (stmc train --resume) until its budget is spent again.
# Work folders: $STMC_WORK (default /tmp/stmc_work): mocap/, dataset/, run/.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-140}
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
if [ -f "$work/run/checkpoint.safetensors" ]; then
  "$stmc" train --data "$work/dataset" --out "$work/run" --resume --threads 1 --max-minutes "$minutes"
else
  "$stmc" train --data "$work/dataset" --config configs/small.json --out "$work/run" --threads 1 \
    --max-minutes "$minutes"
fi
cp "$work/run/model.safetensors" models/stmc-small.safetensors.tmp
mv models/stmc-small.safetensors.tmp models/stmc-small.safetensors
echo "trained: models/stmc-small.safetensors (history: $work/run/history.json)"
