# Shared by the Blender scripts run inside `blender -b` (tests/scripts/*_check.py and
# tools/blender_render_bvh.py): the SMPL body joint names and the patches Debian bookworm's
# Blender 3.4 needs to import our files at all.

# The 22 SMPL body joints, in SMPL order (src/motion/skeleton.h).
SMPL_BODY_NAMES = [
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar",
    "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist",
]


def patch_bvh_importer():
    # Blender 3.4's BVH importer opens files with mode "rU", which Python 3.11 removed (it fails
    # with "invalid mode: 'rU'"); give its module an open() without "U".
    import builtins

    import io_anim_bvh.import_bvh as importer

    def open_compat(file, mode="r", *args, **kwargs):
        return builtins.open(file, mode.replace("U", ""), *args, **kwargs)

    importer.open = open_compat


def patch_numpy_bool():
    # Blender 3.4's glTF importer uses np.bool, which numpy 1.24 removed (it fails with
    # "module 'numpy' has no attribute 'bool'"); give it the alias back.
    import numpy as np

    if not hasattr(np, "bool") or "bool" in getattr(np, "__former_attrs__", {}):
        np.bool = bool


def load_npz_motion(npz_path):
    """A fresh empty scene and the npz's joints (T, 24, 3) and frame rate (our AMASS-style npz)."""
    import bpy
    import numpy as np
    bpy.ops.wm.read_factory_settings(use_empty=True)
    data = np.load(npz_path)
    return data["joints"], float(data["mocap_framerate"])


def the_armature(scene):
    """The one armature an import made (an assertion error when there is not exactly one)."""
    arm = [o for o in scene.objects if o.type == "ARMATURE"]
    assert len(arm) == 1, "expected one armature, got %d" % len(arm)
    return arm[0]
