#!/usr/bin/env bash
# numpy reads our AMASS-style npz: keys, shapes, dtypes and values (docs/formats.md).
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without numpy.
set -euo pipefail
stmc=$1
dir=$2
py=/usr/bin/python3
if ! "$py" -c "import numpy" > /dev/null 2>&1; then
  echo "SKIP: numpy is not installed for $py (Debian: apt-get install python3-numpy)"
  exit 77
fi
rm -rf "$dir" && mkdir -p "$dir"
"$stmc" export -q --demo walk --frames 50 -o "$dir/walk.npz" -o "$dir/walk.json"

"$py" - "$dir/walk.npz" "$dir/walk.json" << 'PY'
import json, sys
import numpy as np

npz_path, json_path = sys.argv[1], sys.argv[2]
d = np.load(npz_path)
expect = {
    "poses": ((50, 72), np.float64), "trans": ((50, 3), np.float64),
    "mocap_framerate": ((), np.float64), "joints": ((50, 24, 3), np.float64),
    "betas": ((16,), np.float64),
}
for key, (shape, dtype) in expect.items():
    assert key in d.files, "missing %s in %s" % (key, d.files)
    assert d[key].shape == shape, "%s: shape %s != %s" % (key, d[key].shape, shape)
    assert d[key].dtype == dtype, "%s: dtype %s != %s" % (key, d[key].dtype, dtype)
assert str(d["gender"]) == "neutral" and d["gender"].dtype.kind == "U", d["gender"]
assert float(d["mocap_framerate"]) == 20.0
poses, trans, joints = d["poses"], d["trans"], d["joints"]
assert np.all(np.isfinite(poses)) and np.all(np.isfinite(joints))
assert np.all(poses[:, 66:] == 0), "hand rotations should be zero"
assert np.all(d["betas"] == 0)
# trans is the pelvis position.
assert np.abs(trans - joints[:, 0]).max() < 1e-12
# Z-up metres: head above pelvis above ankles, a human-sized figure, walking ~1 m/s.
z = joints[..., 2]
assert np.all(z[:, 15] > z[:, 0]) and np.all(z[:, 0] > z[:, 7]), "not upright (Z-up)"
height = np.median(z[:, 15] - np.minimum(z[:, 10], z[:, 11]))
assert 1.2 < height < 2.0, "head-to-toe %.2f m: units?" % height
speed = np.linalg.norm(trans[-1, :2] - trans[0, :2]) / (49 / 20.0)
assert 0.5 < speed < 2.0, "walking speed %.2f m/s" % speed
# The same motion in motion JSON agrees (to its 1e-6 rounding).
m = json.load(open(json_path))
assert m["n_frames"] == 50 and m["fps"] == 20
assert np.abs(np.array(m["joints"]) - joints).max() <= 5.1e-7
assert np.abs(np.array(m["trans"]) - trans).max() <= 5.1e-7
# Quaternions (w, x, y, z) of the JSON match the npz axis-angles.
q = np.array(m["rotations"])          # (T, 22, 4)
aa = poses[:, :66].reshape(50, 22, 3)
angle = np.linalg.norm(aa, axis=-1)
w = np.cos(angle / 2)
assert np.abs(q[..., 0] - w).max() < 1e-5, np.abs(q[..., 0] - w).max()
print("[ numpy   ] npz: %d arrays, %d frames, height %.2f m, speed %.2f m/s: OK" % (len(d.files), len(poses), height, speed))
PY
