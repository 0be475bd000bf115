#!/usr/bin/env bash
# Regenerates the pictures of docs/render.md with `stmc render`:
#   docs/images/render_demo.gif       the synthetic walk demo (no model) under a 3-track timeline
#   docs/images/render_walk_wave.gif  STMC beside SINC on the golden walk + wave timeline, when a
#                                      model is given (or shipped: models/stmc-small.safetensors)
# Usage: tools/render_docs_pictures.sh [path/to/stmc] [model.safetensors]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
stmc=${1:-$root/build/stmc}
model=${2:-$root/models/stmc-small.safetensors}
images=$root/docs/images
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$stmc" export -q --demo walk --frames 141 -o "$tmp/walk.json"
cat > "$tmp/demo.txt" <<'TIMELINE'
walk forward # 0.0 # 3.5 # legs
turn left while walking # 3.5 # 7.0 # legs # spine
swing both arms # 1.0 # 6.0 # left arm # right arm
TIMELINE
"$stmc" render "$tmp/walk.json" --timeline "$tmp/demo.txt" -o "$images/render_demo.gif" \
  --size 480x360

timeline=${STMC_GOLDEN_DIR:-$root/../shared/golden}/timelines/walking_forward_wave_right_arm.txt
if [ -f "$model" ] && [ -f "$timeline" ]; then
  "$stmc" render "$timeline" --model "$model" --compare sinc --seed 1 \
    -o "$images/render_walk_wave.gif" --size 640x360
else
  echo "render_docs_pictures: no model at $model (or no $timeline); kept render_walk_wave.gif"
fi
ls -l "$images"/render_*.gif
