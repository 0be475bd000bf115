#!/usr/bin/env bash
# The shipped model end to end (issue 4): `stmc generate` with no --model finds
# models/stmc-small.safetensors beside the checkout, generates the golden walk + wave timeline,
# predicts body parts for an interval that names none, and the same seed gives the same files.
# Args: path to the stmc binary, a scratch folder.
set -euo pipefail
stmc=$1
dir=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
golden=${STMC_GOLDEN_DIR:-$root/../shared/golden}
rm -rf "$dir" && mkdir -p "$dir"
cd "$dir"  # not the checkout: the model must be found beside the executable
unset STMC_MODEL
tl=$golden/timelines/walking_forward_wave_right_arm.txt
"$stmc" generate "$tl" -o a.bvh -o a.npz -q --seed 3 > gen1.txt
"$stmc" generate "$tl" -o b.bvh -q --seed 3 > gen2.txt
cmp a.bvh b.bvh
grep -q "generated 140 frames" gen1.txt
# The shipped file names its sampler, crop context and guidance (models/MODEL_CARD.md), and
# they are used.
grep -q "sampler ddim (the model's), context own (the model's), 100 steps, guidance 3.5 (the model's)" gen1.txt || {
  cat gen1.txt; exit 1; }
head -1 a.bvh | grep -q HIERARCHY
# No body parts on the second interval: predicted, and said so on stderr.
printf 'walk forwards # 0 # 4 # legs\nwave with the left hand # 1 # 3\n' > auto.txt
"$stmc" generate auto.txt -o c.json -q 2> notes.txt
grep -q "body parts: .*auto.txt:2: 'wave with the left hand' -> left arm" notes.txt || {
  cat notes.txt; exit 1; }
# A missing model named by the environment is a clear error, exit 2.
set +e
STMC_MODEL=/nonexistent.safetensors "$stmc" generate "$tl" -o d.bvh -q 2> err.txt
rc=$?
set -e
[ "$rc" = 2 ] || { echo "expected exit 2, got $rc"; cat err.txt; exit 1; }
grep -q "STMC_MODEL=/nonexistent.safetensors" err.txt
[ ! -e d.bvh ]
echo "default model: ok"
