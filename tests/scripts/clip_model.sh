#!/usr/bin/env bash
# Issue 19 end to end with the golden CLIP formats (../shared/golden/clip/formats): a reference
# MDM-SMPL state dict + OpenAI-style TorchScript CLIP archive (fp16) converted into one model
# file; `stmc generate` then runs a timeline whose texts are in no table, `stmc text encode`
# prints the archive's fp16-weight embedding of "walk forwards" (golden.json
# emb_fp16_weights, within 1e-4), and the other commands accept any prompt with the file.
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without the golden folder.
set -euo pipefail
stmc=$1
dir=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
golden=${STMC_GOLDEN_DIR:-$root/../shared/golden}
f=$golden/clip/formats
bpe=$golden/clip/bpe_simple_vocab_16e6.txt.gz
if [ ! -f "$f/clip_jit.pt" ] || [ ! -f "$bpe" ]; then
  echo "skip: no $f/clip_jit.pt or $bpe"
  exit 77
fi
case $stmc in /*) ;; *) stmc=$PWD/$stmc ;; esac
rm -rf "$dir" && mkdir -p "$dir"
cd "$dir"
dir=$PWD

expect_fail() {  # expect_fail TEXT CMD...: exit status 2, TEXT in stderr, no m2.safetensors
  local want=$1
  shift
  set +e
  "$@" > /dev/null 2> err.txt
  local rc=$?
  set -e
  [ "$rc" = 2 ] || { echo "expected exit 2, got $rc: $*"; cat err.txt; exit 1; }
  grep -q -- "$want" err.txt || { echo "expected '$want' in:"; cat err.txt; exit 1; }
  [ ! -e m2.safetensors ] || { echo "m2.safetensors left behind"; exit 1; }
}

# The golden tower is 32 wide: its 4 heads are not width/64; the traced archive states them
# only in its MultiheadAttention code (head_dim = embed_dim / CONSTANTS.cN, constants.pkl).
# A copy without that code (and no merges beside it or one folder up) has no head information.
mkdir -p nohead
python3 - "$f/clip_jit.pt" nohead/clip_nohead.pt <<'EOF'
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as src, zipfile.ZipFile(sys.argv[2], "w", zipfile.ZIP_STORED) as dst:
    for e in src.infolist():
        if "/torch/nn/modules/activation/" not in e.filename:
            dst.writestr(e.filename, src.read(e.filename))
EOF
expect_fail "--clip-heads" "$stmc" convert "$f/mdm/denoiser.pt" --config "$f/mdm/config.json" \
  --clip nohead/clip_nohead.pt --bpe "$bpe" -o m2.safetensors
# No merges given and none beside the archive or one folder up.
expect_fail "--bpe" "$stmc" convert "$f/mdm/denoiser.pt" --config "$f/mdm/config.json" \
  --clip nohead/clip_nohead.pt --clip-heads 4 -o m2.safetensors
# Tower A's embed_dim 64 is not the denoiser's tx_dim 16.
expect_fail "tx_dim 16" "$stmc" convert "$f/mdm/denoiser.pt" --config "$f/mdm/config.json" \
  --clip "$golden/clip/clip_text_w32.safetensors" --bpe "$bpe" -o m2.safetensors

# The issue's command as given: no --clip-heads (4 from the archive's code), no --bpe (the
# merges one folder above formats/clip_jit.pt). Run from the checkout with its relative paths
# when the golden folder is the default one.
if [ "$golden" = "$root/../shared/golden" ]; then
  (cd "$root" && "$stmc" convert ../shared/golden/clip/formats/mdm/denoiser.pt \
    --config ../shared/golden/clip/formats/mdm/config.json \
    --clip ../shared/golden/clip/formats/clip_jit.pt -o "$dir/m.safetensors") \
    > convert.txt 2> notes.txt
else
  "$stmc" convert "$f/mdm/denoiser.pt" --config "$f/mdm/config.json" --clip "$f/clip_jit.pt" \
    -o m.safetensors > convert.txt 2> notes.txt
fi
grep -q "CLIP text encoder" convert.txt || { cat convert.txt notes.txt; exit 1; }
grep -q "torchscript" notes.txt || { cat notes.txt; exit 1; }
grep -q "4 heads from .*TorchScript code (head_dim = embed_dim / CONSTANTS.c" notes.txt ||
  { cat notes.txt; exit 1; }
grep -q "BPE merges from .*clip/bpe_simple_vocab_16e6.txt.gz" notes.txt || { cat notes.txt; exit 1; }

# Texts in no table (and one that CLIP truncates: a warning, not an error).
long=$(printf 'and then %.0s' $(seq 1 40))
printf 'a person juggles three flaming torches # 0 # 4 # legs\nwaves like a windmill # 1 # 3 # right arm\n' > T.txt
printf 'stumbles %s # 0 # 2 # legs\n' "$long" > long.txt
"$stmc" generate T.txt -o a.bvh --model m.safetensors -q
head -1 a.bvh | grep -q HIERARCHY
"$stmc" generate long.txt -o b.json --model m.safetensors --sampler ddim --steps 5 -q 2> warn.txt
grep -q "beyond CLIP's 77-token context" warn.txt || { cat warn.txt; exit 1; }

"$stmc" text encode --model m.safetensors "walk forwards" "" > enc.jsonl
python3 - "$f/golden.json" enc.jsonl <<'EOF'
import json, sys
g = json.load(open(sys.argv[1]))
rows = [json.loads(l) for l in open(sys.argv[2])]
assert len(rows) == 2, rows
for r in rows:
    i = g["texts"].index(r["text"])
    assert r["tokens"] == g["tokens"][i], (r["text"], r["tokens"][:8])
    want = g["emb_fp16_weights"][i]
    d = max(abs(a - b) for a, b in zip(r["embedding"], want))
    assert len(r["embedding"]) == len(want) and d <= 1e-4, (r["text"], d)
    print("text encode %r: max |diff| vs emb_fp16_weights %.2e" % (r["text"], d))
EOF

# GloVe-word models (the shipped one): word ids and one vector per word.
if [ -f "$root/models/stmc-small.safetensors" ]; then
  "$stmc" text encode --model "$root/models/stmc-small.safetensors" "walk forwards" "" > glove.jsonl
  python3 - glove.jsonl <<'EOF2'
import json, sys
a, b = [json.loads(l) for l in open(sys.argv[1])]
assert a["words"] == ["walk", "forwards"] and len(a["tokens"]) == 2, a["tokens"]
assert len(a["embedding"]) == 2 and len(a["embedding"][0]) > 0
assert b["tokens"] == [] and b["embedding"] == []
EOF2
fi

# The other Engine commands take any prompt with the file.
"$stmc" render T.txt -o r.png --model m.safetensors --frame 10 --size 160x120 --sampler ddim \
  --steps 3 -q
[ -s r.png ]
"$stmc" probe --model m.safetensors --seeds 1 > probe.txt 2>&1 || true  # a random model fails probes
# 19 probes and the 9 new-action probes of issue 26 (docs/probes.md)
grep -q "28 probes:" probe.txt || { tail -5 probe.txt; exit 1; }
if command -v curl > /dev/null; then
  port=$((20000 + RANDOM % 20000))
  "$stmc" serve --port "$port" --model m.safetensors > serve.txt 2>&1 &
  pid=$!
  trap 'kill "$pid" 2> /dev/null || true' EXIT
  for _ in $(seq 1 50); do curl -sf "http://127.0.0.1:$port/api/health" > /dev/null && break; sleep 0.2; done
  id=$(curl -sf -H 'Content-Type: application/json' "http://127.0.0.1:$port/api/jobs" -d '{
    "timeline": "do a handstand on one finger # 0 # 2 # legs",
    "options": {"sampler": "ddim", "steps": 3}}' | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
  status=""
  for _ in $(seq 1 100); do
    status=$(curl -sf "http://127.0.0.1:$port/api/jobs/$id" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')
    [ "$status" = done ] || [ "$status" = failed ] && break
    sleep 0.2
  done
  [ "$status" = done ] || { echo "serve job: $status"; cat serve.txt; exit 1; }
  kill "$pid"
  wait "$pid" 2> /dev/null || true
  trap - EXIT
fi
echo "clip model: ok ($(stat -c %s m.safetensors) bytes)"
