# Renders a BVH as Blender imports it: snapshots of the imported armature at a few frames,
# each bone drawn as a tube (armatures themselves do not render), on a ground grid.
#   blender -b --factory-startup --python tools/blender_render_bvh.py -- IN.bvh OUT.png \
#       [N_POSES [ENGINE]]      (ENGINE: BLENDER_WORKBENCH, the default, or CYCLES)
# Import settings are those of tests/scripts/blender_bvh_check.py (forward -Z, up Y, scale 0.01),
# so the picture shows what a user sees after File > Import > BVH with metres.
import math
import os
import sys

import bmesh
import bpy
from mathutils import Matrix, Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_compat import patch_bvh_importer  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:]
bvh_path, out_path = argv[0], argv[1]
n_poses = int(argv[2]) if len(argv) > 2 else 7
ENGINE = argv[3] if len(argv) > 3 else "BLENDER_WORKBENCH"



def tube(bm, a, b, radius):
    d = b - a
    length = d.length
    if length < 1e-6:
        return
    rot = d.to_track_quat("Z", "Y").to_matrix().to_4x4()
    m = Matrix.Translation((a + b) / 2) @ rot
    bmesh.ops.create_cone(bm, cap_ends=True, segments=12, radius1=radius, radius2=radius * 0.8,
                          depth=length, matrix=m)


def ball(bm, p, radius):
    bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=8, radius=radius,
                              matrix=Matrix.Translation(p))


def material(name, rgb):
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (*rgb, 1.0)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.6
    return mat


bpy.ops.wm.read_factory_settings(use_empty=True)
patch_bvh_importer()
bpy.ops.import_anim.bvh(filepath=bvh_path, axis_forward="-Z", axis_up="Y", global_scale=0.01,
                        frame_start=1, use_fps_scale=False, update_scene_fps=True,
                        update_scene_duration=True)
scene = bpy.context.scene
arm = [o for o in scene.objects if o.type == "ARMATURE"][0]
first, last = (int(round(x)) for x in arm.animation_data.action.frame_range)
frames = [round(first + i * (last - first) / max(n_poses - 1, 1)) for i in range(n_poses)]

points = []
for i, f in enumerate(frames):
    scene.frame_set(f)
    bm = bmesh.new()
    for pb in arm.pose.bones:
        head, tail = arm.matrix_world @ pb.head, arm.matrix_world @ pb.tail
        radius = 0.045 if pb.name in ("pelvis", "spine1", "spine2", "spine3") else 0.028
        if pb.name == "head":
            ball(bm, head + (tail - head) * 0.45, 0.1)
        else:
            tube(bm, head, tail, radius)
        ball(bm, head, radius * 1.15)
        points += [head, tail]
    mesh = bpy.data.meshes.new("pose%d" % f)
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new("pose%d" % f, mesh)
    scene.collection.objects.link(obj)
    u = i / max(len(frames) - 1, 1)  # early poses blue, late poses orange
    obj.data.materials.append(material("m%d" % i, (0.1 + 0.85 * u, 0.3 + 0.2 * u, 0.85 - 0.75 * u)))
arm.hide_render = True

lo = Vector((min(p.x for p in points), min(p.y for p in points), 0.0))
hi = Vector((max(p.x for p in points), max(p.y for p in points), max(p.z for p in points)))
center = (lo + hi) / 2

# Ground: a 0.5 m checker (real quads, so every engine shows it) to make the scale readable.
light_ground, dark_ground = material("ground1", (0.95, 0.95, 0.93)), material("ground2", (0.8, 0.8, 0.78))
bm = bmesh.new()
cell = 0.5
i0, i1 = math.floor((lo.x - 1.5) / cell), math.ceil((hi.x + 1.5) / cell)
j0, j1 = math.floor((lo.y - 1.5) / cell), math.ceil((hi.y + 1.5) / cell)
for i in range(i0, i1):
    for j in range(j0, j1):
        vs = [bm.verts.new((x * cell, y * cell, 0)) for x, y in ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1))]
        bm.faces.new(vs).material_index = (i + j) % 2
mesh = bpy.data.meshes.new("ground")
bm.to_mesh(mesh)
bm.free()
ground = bpy.data.objects.new("ground", mesh)
ground.data.materials.append(light_ground)
ground.data.materials.append(dark_ground)
scene.collection.objects.link(ground)

# Camera: orthographic, looking from the figure's front-left and above.
cam_data = bpy.data.cameras.new("cam")
cam_data.type = "ORTHO"
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
view = Vector((-0.9, -1.0, 0.55)).normalized()
cam.location = center + view * 20
cam.rotation_euler = (-view).to_track_quat("-Z", "Y").to_euler()
# Fit the ortho scale and the lens shift to the points seen from the camera.
bpy.context.view_layer.update()
inv = cam.matrix_world.inverted()
local = [inv @ p for p in points]
width = max(p.x for p in local) - min(p.x for p in local)
height = max(p.y for p in local) - min(p.y for p in local)
res_x, res_y = 880, 400
cam_data.ortho_scale = 1.12 * max(width, height * res_x / res_y)
mid = Vector(((max(p.x for p in local) + min(p.x for p in local)) / 2,
              (max(p.y for p in local) + min(p.y for p in local)) / 2, 0))
cam_data.shift_x = mid.x / cam_data.ortho_scale
cam_data.shift_y = mid.y / cam_data.ortho_scale
scene.camera = cam

sun_data = bpy.data.lights.new("sun", "SUN")
sun_data.energy = 3.5
sun_data.angle = math.radians(10)
sun = bpy.data.objects.new("sun", sun_data)
sun.rotation_euler = (math.radians(40), math.radians(10), math.radians(-30))
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("world")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.9, 0.92, 0.95, 1)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.8
world.color = (0.9, 0.92, 0.95)  # Workbench's background
scene.world = world
shading = scene.display.shading
shading.light = "STUDIO"
shading.color_type = "MATERIAL"
shading.show_shadows = True
shading.shadow_intensity = 0.3
shading.show_cavity = True
scene.display.light_direction = (0.4, -0.5, 0.75)
scene.display.render_aa = "8"

scene.render.engine = ENGINE
scene.cycles.device = "CPU"
scene.cycles.samples = 32
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = res_x, res_y
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGB"
scene.render.image_settings.compression = 100
scene.view_settings.view_transform = "Standard"  # plain colours, not Filmic
scene.render.dither_intensity = 0.0  # dither noise would triple the PNG size
scene.render.filepath = out_path
scene.frame_set(frames[-1])
bpy.ops.render.render(write_still=True)
print("[ render  ] %s: %d poses at frames %s" % (out_path, len(frames), frames))
