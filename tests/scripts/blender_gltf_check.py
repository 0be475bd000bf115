# Blender check of our GLB export (run by blender_gltf.sh inside `blender -b`):
#   blender -b --factory-startup --python-exit-code 1 --python blender_gltf_check.py -- \
#       A.glb A.npz [B.glb B.npz ...]
# Imports each GLB with Blender's own glTF importer (which converts glTF's Y-up to Blender's
# Z-up: (x, y, z) -> (x, -z, y), the inverse of our export mapping, so Blender's world frame is
# our frame), then checks: one armature with the 22 SMPL bones, an action with a key per frame,
# a skinned mesh, and per frame that the bone heads are within 1 cm of the npz `joints`.
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))

import bpy
import numpy as np
from blender_compat import SMPL_BODY_NAMES as NAMES, load_npz_motion, patch_numpy_bool, the_armature

TOL_M = 0.01


def check(glb_path, npz_path):
    joints, fps = load_npz_motion(npz_path)  # (T, 24, 3)
    scene = bpy.context.scene
    # The importer turns key times into frames at the scene's frame rate.
    scene.render.fps = int(round(fps))
    scene.render.fps_base = 1.0
    bpy.ops.import_scene.gltf(filepath=glb_path)
    arm = the_armature(scene)
    bones = [b.name for b in arm.data.bones]
    assert sorted(bones) == sorted(NAMES), "bones: %s" % bones
    meshes = [o for o in scene.objects if o.type == "MESH"]
    assert len(meshes) == 1 and meshes[0].find_armature() == arm, "no mesh skinned to the armature"
    assert arm.animation_data is not None and arm.animation_data.action is not None, "no animation"
    action = arm.animation_data.action
    first, last = action.frame_range
    n_frames = joints.shape[0]
    assert round(last - first) == n_frames - 1, "keys on frames %g..%g for %d frames" % (
        first, last, n_frames)

    worst = (0.0, -1, "")
    for f in range(n_frames):
        scene.frame_set(int(round(first)) + f)
        mw = arm.matrix_world
        for j, name in enumerate(NAMES):
            got = np.array(mw @ arm.pose.bones[name].head)
            err = float(np.linalg.norm(got - joints[f, j]))
            if err > worst[0]:
                worst = (err, f, name)
    print("[ blender ] %s: %d bones, %d frames (keys %g..%g), %d vertices, max joint error %.2e m "
          "(frame %d, %s)" % (glb_path, len(bones), n_frames, first, last,
                               len(meshes[0].data.vertices), worst[0], worst[1], worst[2]))
    assert worst[0] < TOL_M, "joint error %.4f m above %.2f m" % (worst[0], TOL_M)



patch_numpy_bool()
argv = sys.argv[sys.argv.index("--") + 1:]
assert argv and len(argv) % 2 == 0, "usage: -- A.glb A.npz [B.glb B.npz ...]"
for i in range(0, len(argv), 2):
    check(argv[i], argv[i + 1])
print("[ blender ] OK")
