# Blender interop check for `mimic skin`'s rigged GLB (run by
# tests/interop/run.sh):
#   blender -b --factory-startup --python-exit-code 1 -P skin_check.py -- DIR
# DIR holds gen_skin_fixture's skinned.glb, skin_ref.bin and skin_info.json.
# Imports the GLB, checks it comes in as an armature with one vertex group per
# weighted joint, then poses one bone at a time (its subtree turned about a
# world axis through the joint) and compares the deformed mesh with mimic's
# own linear blend skinning of the same pose. Prints one line per check and
# closes with "blender: N passed, N failed".
import json
import sys

import numpy as np

np.bool = bool   # Blender 3.4's glTF importer still uses np.bool

import bpy
from mathutils import Matrix, Vector

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
DIR = ARGS[0] if ARGS else "."
INFO = json.load(open(DIR + "/skin_info.json"))
NV, H = INFO["nv"], INFO["height"]
REF = np.fromfile(DIR + "/skin_ref.bin", dtype="<f4").reshape(len(INFO["poses"]), NV, 3).astype(np.float64)
TOL = 1e-4 * H
passed = failed = 0


def check(name, ok, detail):
    global passed, failed
    passed += bool(ok)
    failed += not ok
    print("%s %s: %s" % ("ok  " if ok else "FAIL", name, detail), flush=True)


def to_blender(p):
    """Model frame to Blender's: a z-up model is written upright in glTF and
    turned back by the importer; a y-up one comes in as (x, -z, y)."""
    p = np.asarray(p, dtype=np.float64)
    return p if INFO["up"] == "z" else np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def world_coords(obj):
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    me = ev.to_mesh()
    co = np.empty(len(me.vertices) * 3, dtype=np.float64)
    me.vertices.foreach_get("co", co)
    ev.to_mesh_clear()
    m = np.array(obj.matrix_world, dtype=np.float64)
    return co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]


for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
bpy.ops.import_scene.gltf(filepath=DIR + "/skinned.glb")
meshes = [o for o in bpy.data.objects if o.type == "MESH"]
arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
mesh = meshes[0] if len(meshes) == 1 else None
arm = arms[0] if len(arms) == 1 else None
check("glb import: one armature, one mesh", mesh is not None and arm is not None,
      "%d meshes, %d armatures" % (len(meshes), len(arms)))
if mesh is not None and arm is not None:
    mod = [m for m in mesh.modifiers if m.type == "ARMATURE"]
    check("armature modifier and vertex groups", len(mod) == 1 and mod[0].object == arm and
          len(mesh.vertex_groups) > 0 and len(arm.data.bones) > 0,
          "%d armature modifiers, %d vertex groups, %d bones" %
          (len(mod), len(mesh.vertex_groups), len(arm.data.bones)))
    # The importer keeps the vertices the triangles use, in index order: all
    # of them here, so positions compare vertex by vertex.
    rest = world_coords(mesh)
    check("rest pose", len(rest) == NV, "%d vertices (want %d)" % (len(rest), NV))
    for p, pose in enumerate(INFO["poses"]):
        pb = arm.pose.bones.get(pose["joint"])
        if pb is None or len(rest) != NV:
            check("pose %s" % pose["joint"], False, "no such bone")
            continue
        for b in arm.pose.bones:
            b.matrix_basis = Matrix.Identity(4)
        bpy.context.view_layer.update()
        c = Vector(to_blender(pose["center"]).tolist())
        axis = Vector(to_blender(pose["axis"]).tolist())
        W = Matrix.Translation(c) @ Matrix.Rotation(np.radians(pose["angle"]), 4, axis) @ \
            Matrix.Translation(-c)
        aw = arm.matrix_world
        pb.matrix = aw.inverted() @ W @ aw @ pb.matrix
        bpy.context.view_layer.update()
        got = world_coords(mesh)
        want = to_blender(REF[p])
        err = float(np.max(np.linalg.norm(got - want, axis=1)))
        moved = float(np.max(np.linalg.norm(want - rest, axis=1)))
        check("pose %s %+g deg: Blender vs mimic LBS" % (pose["joint"], pose["angle"]),
              err <= TOL and moved > 100 * TOL,
              "max error %.3g (%.3g·height, tolerance 1e-4·height); the pose moves vertices "
              "up to %.3g·height" % (err, err / H, moved / H))

print("blender: %d passed, %d failed" % (passed, failed), flush=True)
sys.exit(1 if failed else 0)
