#!/usr/bin/env bash
# Blender imports our BVH upright, at real scale, moving like the npz joints (within 1 cm).
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without Blender.
set -euo pipefail
stmc=$1
dir=$2
here=$(cd "$(dirname "$0")" && pwd)
. "$here/blender_common.bash"
blender_test_setup "$dir"
pairs=()
add_demo_pairs "$stmc" "$dir" bvh 100

# A golden decoded motion (joints and rotations from another skeleton), when numpy and the
# golden files are at hand: golden safetensors -> AMASS-style npz -> stmc export -> BVH.
golden=${STMC_GOLDEN_DIR:-$here/../../../shared/golden}
if [ -f "$golden/repr_cases.json" ] && /usr/bin/python3 -c "import numpy" 2> /dev/null; then
  /usr/bin/python3 - "$golden" "$dir/golden.npz" << 'PY'
import json, struct, sys
import numpy as np
golden, out = sys.argv[1], sys.argv[2]
case = json.load(open(golden + "/repr_cases.json"))["cases"][-1]
raw = open(golden + "/" + case["file"], "rb").read()
n = struct.unpack("<Q", raw[:8])[0]
header = json.loads(raw[8:8 + n])
def get(name):
    h = header[name]
    s, e = h["data_offsets"]
    return np.frombuffer(raw[8 + n + s:8 + n + e], dtype=np.float64).reshape(h["shape"])
np.savez(out, poses=get("dec_pi.poses"), trans=get("dec_pi.trans"), joints=get("dec_pi.joints"),
         mocap_framerate=np.float64(20.0))
PY
  "$stmc" export -q "$dir/golden.npz" -o "$dir/golden.bvh"
  pairs+=("$dir/golden.bvh" "$dir/golden.npz")
fi

run_blender_check "$here/blender_bvh_check.py" "$dir" "${pairs[@]}"
