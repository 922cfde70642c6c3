# Builds the conformance characters in Blender and exports each to FBX, GLB
# and Collada (run by tests/interop/conformance.sh):
#   blender -b --factory-startup --python-exit-code 1 -P conformance_build.py -- DIR
# Every character is a column of boxes skinned to a chain of four bones (up
# to four influences per vertex), animated over 25 frames at 24 fps with
# rotation, translation and non-uniform scale keys. The variants:
#   rest    exported at frame 1, where the pose is the rest pose
#   xform   armature object rotated and scaled 0.01 (the mesh 100 times larger)
#   split   three meshes on one armature
#   moving  the armature object itself is animated (a moving root)
#   posed   exported at frame 13, posed away from the rest pose (only the FBX
#           exporter writes that pose into the nodes; Blender's glTF and
#           Collada exporters write the rest pose, so those two files are at
#           rest)
# Writes DIR/NAME.fbx, DIR/NAME.glb, DIR/NAME.dae and DIR/NAME.scene.npy
# (no moving.dae: see below).
import math
import sys

import bpy

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
DIR = ARGS[0] if ARGS else "."
BONES = 4
SEG = 8          # boxes per mesh along the column
FRAMES = 25


def clear():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.fps = 24
    sc.render.fps_base = 1
    sc.frame_start, sc.frame_end = 1, FRAMES


def column(name, x0, scale):
    """A column of SEG stacked boxes, 2 units high (times scale), as a mesh
    object; its vertices keep one position each (no seams) so that Blender's
    importers and assimp agree on them."""
    verts, faces = [], []
    rings = SEG + 1
    for r in range(rings):
        z = 2.0 * r / SEG
        w = 0.2 + 0.05 * math.sin(3.0 * r)   # uneven, so rest positions are distinct
        for (x, y) in ((-w, -w), (w, -w), (w, w), (-w, w)):
            verts.append(((x0 + x) * scale, y * scale, z * scale))
    for r in range(SEG):
        a, b = 4 * r, 4 * (r + 1)
        for k in range(4):
            k1 = (k + 1) % 4
            faces.append((a + k, a + k1, b + k1, b + k))
    faces.append((3, 2, 1, 0))
    faces.append((4 * SEG, 4 * SEG + 1, 4 * SEG + 2, 4 * SEG + 3))
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.update()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def armature(scale):
    arm = bpy.data.armatures.new("Rig")
    ob = bpy.data.objects.new("Rig", arm)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="EDIT")
    prev = None
    for i in range(BONES):
        b = arm.edit_bones.new("b%d" % i)
        b.head = (0, 0, 0.5 * i * scale)
        b.tail = (0, 0, 0.5 * (i + 1) * scale)
        if prev:
            b.parent = prev
            b.use_connect = True
        prev = b
    bpy.ops.object.mode_set(mode="OBJECT")
    return ob


def skin(mesh_ob, arm_ob, scale):
    """Up to four influences: weights falling off with the distance along the
    column to each bone's middle."""
    groups = [mesh_ob.vertex_groups.new(name="b%d" % i) for i in range(BONES)]
    for v in mesh_ob.data.vertices:
        z = v.co.z / scale
        ws = [max(0.0, 1.0 - abs(z - (0.5 * i + 0.25)) / 0.9) for i in range(BONES)]
        s = sum(ws)
        for g, w in zip(groups, ws):
            if w > 0:
                g.add([v.index], w / s, "REPLACE")
    mesh_ob.parent = arm_ob
    mod = mesh_ob.modifiers.new("Armature", "ARMATURE")
    mod.object = arm_ob


def animate(arm_ob, scale):
    pb = arm_ob.pose.bones
    for p in pb:
        p.rotation_mode = "QUATERNION"
    for f in range(1, FRAMES + 1):
        t = (f - 1) / (FRAMES - 1)
        s = math.sin(math.pi * t)  # 0 at both ends: frame 1 is the rest pose
        pb[0].location = (0.3 * s * scale, 0.0, 0.2 * s * scale)
        for i, p in enumerate(pb):
            ang = (0.5 + 0.2 * i) * s
            axis = (1.0, 0.4 * i, 0.2)
            n = math.sqrt(sum(a * a for a in axis))
            half = 0.5 * ang
            p.rotation_quaternion = (math.cos(half),) + tuple(math.sin(half) * a / n for a in axis)
            p.keyframe_insert("rotation_quaternion", frame=f)
        pb[2].scale = (1.0 + 0.3 * s, 1.0 - 0.2 * s, 1.0 + 0.1 * s)
        pb[0].keyframe_insert("location", frame=f)
        pb[2].keyframe_insert("scale", frame=f)
    for fc in arm_ob.animation_data.action.fcurves:
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"


def world(objs):
    dg = bpy.context.evaluated_depsgraph_get()
    out = []
    for o in sorted(objs, key=lambda o: o.name):
        ev = o.evaluated_get(dg)
        me = ev.to_mesh()
        m = ev.matrix_world
        out += [tuple(m @ v.co) for v in me.vertices]
        ev.to_mesh_clear()
    return out


def save_scene(base, meshes, arm, frame):
    """The scene itself, for cases where Blender's importer does not play
    its own export back: NAME.scene.npy, the rest mesh (armature at rest, the
    objects as at the export frame) then frames 1..FRAMES, world space."""
    import numpy as np
    sc = bpy.context.scene
    act = arm.animation_data.action
    arm.animation_data.action = None
    arm.data.pose_position = "REST"
    out = [world(meshes)]
    arm.data.pose_position = "POSE"
    arm.animation_data.action = act
    for f in range(1, FRAMES + 1):
        sc.frame_set(f)
        out.append(world(meshes))
    np.save(base + ".scene.npy", np.array(out, dtype=np.float64))


def character(variant):
    clear()
    scale = 100.0 if variant == "xform" else 1.0
    arm = armature(scale)
    if variant == "xform":
        arm.rotation_euler = (0.0, 0.0, math.radians(35.0))
        arm.rotation_euler.x = math.radians(20.0)
        arm.scale = (0.01, 0.01, 0.01)
    meshes = [column("body", 0.0, scale)]
    if variant == "split":
        meshes += [column("left", -0.6, scale), column("right", 0.6, scale)]
    for m in meshes:
        skin(m, arm, scale)
    animate(arm, scale)
    if variant == "moving":
        for f in range(1, FRAMES + 1):
            t = (f - 1) / (FRAMES - 1)
            arm.location = (1.5 * t, 0.5 * math.sin(math.pi * t), 0.0)
            arm.rotation_euler = (0.0, 0.0, 0.8 * t)
            arm.keyframe_insert("location", frame=f)
            arm.keyframe_insert("rotation_euler", frame=f)
    base = "%s/%s" % (DIR, variant)
    # Each exporter writes the current frame's pose into the nodes (and may
    # leave another frame current): set it before each.
    frame = 13 if variant == "posed" else 1
    bpy.context.scene.frame_set(frame)
    bpy.ops.export_scene.fbx(filepath=base + ".fbx", add_leaf_bones=False, bake_anim=True,
                             bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False)
    bpy.context.scene.frame_set(frame)
    bpy.ops.export_scene.gltf(filepath=base + ".glb", export_format="GLB", export_animations=True)
    # Collada of the moving root is left out: Blender's Collada exporter
    # writes the armature node at the last frame it sampled and the inverse
    # bind matrices at the current one, so the file holds neither the scene
    # nor a consistent bind (Blender's own importer plays it 1.05 H away).
    if variant == "moving":
        return
    bpy.context.scene.frame_set(frame)
    save_scene(base, meshes, arm, frame)
    bpy.context.scene.frame_set(frame)
    bpy.ops.wm.collada_export(filepath=base + ".dae", include_animations=True,
                              sampling_rate=1, keep_keyframes=False)


for variant in ("rest", "xform", "split", "moving", "posed"):
    character(variant)
print("built")
