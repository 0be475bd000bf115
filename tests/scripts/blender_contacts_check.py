# Blender check of the foot clean-up (run by blender_bvh.sh inside `blender -b`):
#   blender -b --factory-startup --python-exit-code 1 --python blender_contacts_check.py -- \
#       WALK.bvh REPORT.json
# Imports a generated walk's BVH with Blender's own importer (as blender_bvh_check.py does) and
# checks that during every contact the clean-up reported (`stmc generate --report`:
# diagnostics.cleanup.contact_spans) the held joint (ankle or foot bone head) stays within 2 cm
# of the contact's anchor, and that there are contacts on both feet.
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))

import bpy
import numpy as np
from blender_compat import patch_bvh_importer, the_armature

TOL_M = 0.02

patch_bvh_importer()
argv = sys.argv[sys.argv.index("--") + 1:]
assert len(argv) == 2, "usage: -- WALK.bvh REPORT.json"
bvh_path, report_path = argv
spans = json.load(open(report_path))["diagnostics"]["cleanup"]["contact_spans"]
feet = {s["joint"].split("_")[0] for s in spans}
assert feet == {"left", "right"}, "contacts on %s only" % sorted(feet)
bpy.ops.import_anim.bvh(filepath=bvh_path, axis_forward="-Z", axis_up="Y", global_scale=0.01,
                        frame_start=1, use_fps_scale=False, update_scene_fps=True,
                        update_scene_duration=True, rotate_mode="NATIVE")
scene = bpy.context.scene
arm = the_armature(scene)
worst = (0.0, "", -1)
held_frames = 0
for s in spans:
    anchor = np.array(s["anchor"])
    for f in range(s["begin_frame"], s["end_frame"]):
        scene.frame_set(f + 1)
        p = np.array(arm.matrix_world @ arm.pose.bones[s["joint"]].head)
        d = float(np.linalg.norm(p - anchor))
        held_frames += 1
        if d > worst[0]:
            worst = (d, s["joint"], f)
print("[ blender ] %s: %d contacts, %d held joint-frames, farthest %.2e m from its anchor (%s, frame %d)"
      % (bvh_path, len(spans), held_frames, worst[0], worst[1], worst[2]))
assert held_frames > 0
assert worst[0] < TOL_M, "a held joint is %.3f m from its contact (limit %.2f m)" % (worst[0], TOL_M)
print("[ blender ] OK")
