#!/usr/bin/env bash
# Loss-versus-time measurement of model sizes (docs/training.md "Choosing the model size"):
# trains each config for the same wall time on a dataset and prints its validation curve.
# usage: [THREADS=1] scripts/measure_training.sh STMC_BINARY DATASET_DIR OUT_DIR MINUTES CONFIG...
set -euo pipefail
stmc=$1 data=$2 out=$3 minutes=$4
shift 4
mkdir -p "$out"
for cfg in "$@"; do
  name=$(basename "$cfg" .json)
  # Same schedule for all sizes; frequent validation so the curve has points.
  python3 - "$cfg" "$out/$name.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c.setdefault("train", {}).update({"val_every": 25, "checkpoint_every": 1000000, "log_every": 25})
c.setdefault("val", {}).update({"crops": 48, "timesteps": 2})
c.setdefault("optim", {}).update({"warmup_steps": 50})
json.dump(c, open(sys.argv[2], "w"), indent=1)
PY
  rm -rf "$out/$name"
  "$stmc" train --data "$data" --config "$out/$name.json" --out "$out/$name" --threads "${THREADS:-1}" \
    --max-minutes "$minutes" 2> "$out/$name.log"
  python3 - "$out/$name/history.json" "$name" <<'PY'
import json, sys
h = json.load(open(sys.argv[1]))
print(sys.argv[2], "steps", h[-1]["step"], "train s %.0f" % h[-1]["seconds"],
      "it/s %.2f" % (h[-1]["step"] / h[-1]["seconds"]))
for e in h:
    print("  %5d %6.0f s  loss %.4f  val %.4f  ema %.4f" % (e["step"], e["seconds"], e["loss"], e["val"], e["val_ema"]))
PY
done
