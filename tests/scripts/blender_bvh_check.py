# Blender check of our BVH export (run by blender_bvh.sh inside `blender -b`):
#   blender -b --factory-startup --python-exit-code 1 --python blender_bvh_check.py -- \
#       A.bvh A.npz [B.bvh B.npz ...]
# Imports each BVH with Blender's own importer, axis settings that map BVH's Y-up onto
# Blender's Z-up (forward -Z, up Y: the importer's defaults) and scale 0.01 (cm -> m), then
# checks per frame that the armature's joints (bone heads; the hands are the wrist bones' tails)
# are within 1 cm of the npz `joints` (Z-up, m, our frame = Blender's world frame), that the
# figure is upright (head above pelvis above ankles) and of human height.
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))

import bpy
import numpy as np
from blender_compat import SMPL_BODY_NAMES as NAMES, load_npz_motion, patch_bvh_importer, the_armature

TOL_M = 0.01



def check(bvh_path, npz_path):
    joints, fps = load_npz_motion(npz_path)  # (T, 24, 3)
    bpy.ops.import_anim.bvh(filepath=bvh_path, axis_forward="-Z", axis_up="Y", global_scale=0.01,
                            frame_start=1, use_fps_scale=False, update_scene_fps=True,
                            update_scene_duration=True, rotate_mode="NATIVE")
    scene = bpy.context.scene
    arm = the_armature(scene)
    n_frames = joints.shape[0]
    assert scene.render.fps / scene.render.fps_base == fps, "scene fps %s != %s" % (scene.render.fps, fps)
    first, last = arm.animation_data.action.frame_range
    assert (first, last) == (1, n_frames), "keys on frames %g..%g for %d frames" % (first, last, n_frames)
    missing = [n for n in NAMES if n not in arm.pose.bones]
    assert not missing, "bones missing: %s" % missing

    worst = (0.0, -1, "")
    heights = []
    for f in range(n_frames):
        scene.frame_set(f + 1)
        mw = arm.matrix_world
        got = np.zeros((24, 3))
        for j, name in enumerate(NAMES):
            got[j] = mw @ arm.pose.bones[name].head
        got[22] = mw @ arm.pose.bones["left_wrist"].tail
        got[23] = mw @ arm.pose.bones["right_wrist"].tail
        err = np.linalg.norm(got - joints[f], axis=1)
        j = int(err.argmax())
        if err[j] > worst[0]:
            worst = (float(err[j]), f, (NAMES + ["left_hand", "right_hand"])[j])
        z = got[:, 2]
        assert z[15] > z[0] > max(z[7], z[8]), "frame %d not upright: head %.3f pelvis %.3f ankles %.3f %.3f" % (
            f, z[15], z[0], z[7], z[8])
        head_top = mw @ arm.pose.bones["head"].tail
        heights.append(head_top[2] - min(z[7], z[8], z[10], z[11]))
    h = float(np.median(heights))
    print("[ blender ] %s: %d frames, max joint error %.2e m (frame %d, %s), figure height %.2f m" % (
        bvh_path, n_frames, worst[0], worst[1], worst[2], h))
    assert worst[0] < TOL_M, "joint error %.4f m above %.2f m" % (worst[0], TOL_M)
    assert 1.3 < h < 2.2, "figure height %.2f m is not human (scale?)" % h


patch_bvh_importer()
argv = sys.argv[sys.argv.index("--") + 1:]
assert argv and len(argv) % 2 == 0, "usage: -- A.bvh A.npz [B.bvh B.npz ...]"
for i in range(0, len(argv), 2):
    check(argv[i], argv[i + 1])
print("[ blender ] OK")
