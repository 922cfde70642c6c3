# Compares `mimic bake` with Blender's own playback (run by
# tests/interop/conformance.sh):
#   blender -b --factory-startup --python-exit-code 1 -P conformance_check.py -- LIST
# LIST has one case a line: "NAME<TAB>FILE<TAB>OUTDIR". OUTDIR holds what mimic
# made of FILE: rest.obj (`mimic convert FILE rest.obj --out-up z`, the rest
# mesh) and anim.pc2 (`mimic bake FILE --out-up z -o anim.pc2`). For each case
# Blender imports FILE into an empty scene, evaluates every mesh (armature
# modifiers, parents, object animation) in world space with the armatures at
# their rest position and the objects at the file's transforms (the rest
# mesh), and on every frame of the imported actions, and checks, in fractions of the height H (Blender's rest mesh along
# z):
#   rest   every mimic rest vertex lies on a Blender rest vertex and every
#          Blender vertex on a mimic vertex (≤ 1e-4 H)
#   anim   same frame count and rate, every vertex of every frame ≤ 1e-4 H
# Vertex order: assimp splits vertices per face corner in FBX and Collada and
# Blender merges them, so vertices are matched by nearest rest position (the
# file's own order when both have the same count and agree on it). Units:
# mimic keeps the file's (FBX by Blender: centimetres), Blender converts to
# metres, so mimic's positions are scaled by the power of ten of the height
# ratio (printed). glTF stores no frame rate: its reference is played at 30
# fps, mimic's default for glTF; FBX sets Blender's rate; Collada is played at
# Blender's default 24 fps, which mimic finds from the key spacing.
# Prints one line per check and closes with "conformance: N passed, N failed".
import math
import os
import struct
import sys

import numpy as np

np.bool = bool  # Blender 3.4's glTF importer still uses np.bool (numpy 1.24 removed it)

import bpy
from mathutils import kdtree

TOL = 1e-4
ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
passed = failed = 0


def check(name, ok, detail):
    global passed, failed
    passed += bool(ok)
    failed += not ok
    print("%s %s: %s" % ("ok  " if ok else "FAIL", name, detail), flush=True)


def read_obj(path):
    v = [list(map(float, l.split()[1:4])) for l in open(path) if l.startswith("v ")]
    return np.array(v, dtype=np.float64).reshape(-1, 3)


def read_pc2(path):
    data = open(path, "rb").read()
    magic, ver, nv, start, rate, ns = struct.unpack_from("<12siiffi", data, 0)
    pos = np.frombuffer(data, dtype="<f4", offset=32).reshape(ns, nv, 3).astype(np.float64)
    return pos, rate


def world(objs):
    dg = bpy.context.evaluated_depsgraph_get()
    out = []
    for o in objs:
        ev = o.evaluated_get(dg)
        me = ev.to_mesh()
        co = np.empty(len(me.vertices) * 3, dtype=np.float64)
        me.vertices.foreach_get("co", co)
        ev.to_mesh_clear()
        m = np.array(ev.matrix_world, dtype=np.float64)
        out.append(co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3])
    return np.concatenate(out) if out else np.zeros((0, 3))


def load(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    ext = path.rsplit(".", 1)[-1].lower()
    sc.render.fps, sc.render.fps_base = (30, 1) if ext in ("glb", "gltf") else (24, 1)
    if ext == "fbx":
        bpy.ops.import_scene.fbx(filepath=path)
    elif ext in ("glb", "gltf"):
        bpy.ops.import_scene.gltf(filepath=path)
    else:
        bpy.ops.wm.collada_import(filepath=path)
    return sc


def run_case(name, path, outdir):
    sc = load(path)
    meshes = sorted((o for o in sc.objects if o.type == "MESH"), key=lambda o: o.name)
    arms = [o for o in sc.objects if o.type == "ARMATURE"]
    acts = [o.animation_data.action for o in sc.objects
            if o.animation_data and o.animation_data.action]
    if not acts:
        check(name, False, "Blender imported no animation")
        return None
    f0 = min(a.frame_range[0] for a in acts)
    f1 = max(a.frame_range[1] for a in acts)
    fps = sc.render.fps / sc.render.fps_base
    # The rest mesh: armatures at rest, objects where the file puts them
    # (their actions detached, so an animated armature object stays at the
    # file's transform rather than at its first key).
    held = [(o, o.animation_data.action) for o in sc.objects
            if o.animation_data and o.animation_data.action]
    for o, _ in held:
        o.animation_data.action = None
    for a in arms:
        a.data.pose_position = "REST"
    sc.frame_set(int(math.floor(f0)))
    rest = world(meshes)
    for a in arms:
        a.data.pose_position = "POSE"
    for o, a in held:
        o.animation_data.action = a
    H = float(rest[:, 2].max() - rest[:, 2].min())
    frames = []
    # From the first key, one frame apart (glTF keys at 24 fps played at 30
    # fall between frames: subframes).
    for k in range(int(math.floor(f1 - f0 + 1e-3)) + 1):
        f = f0 + k
        sc.frame_set(int(math.floor(f)), subframe=f - math.floor(f))
        frames.append(world(meshes))
    ref = np.stack(frames)

    # Blender's own scene, for the Collada files it exported (a matrix per
    # frame, so the file holds the scene exactly): where Blender's importer
    # does not play its export back (an armature scaled 0.01: the motion
    # comes back 100 times larger), the scene is the reference. Not for FBX,
    # whose exporter simplifies curves (the import is 4e-4 H off the scene).
    scene = path.rsplit(".", 1)[0] + ".scene.npy"
    note = ""
    if path.endswith(".dae") and os.path.exists(scene):
        sd = np.load(scene)
        if len(sd) - 1 == len(ref):
            tree = kdtree.KDTree(len(sd[0]))
            for i, p in enumerate(sd[0]):
                tree.insert(p, i)
            tree.balance()
            m = np.array([tree.find(p)[1] for p in rest])
            dev = float(np.max(np.linalg.norm(ref - sd[1:, m], axis=2))) / H
            if dev > TOL:
                note = ", against the exported scene: Blender's import plays %.2e H away" % dev
                rest, ref = sd[0], sd[1:]
                H = float(rest[:, 2].max() - rest[:, 2].min())
    mrest = read_obj(outdir + "/rest.obj")
    manim, mrate = read_pc2(outdir + "/anim.pc2")
    mH = float(mrest[:, 2].max() - mrest[:, 2].min())
    unit = 10.0 ** round(math.log10(H / mH)) if H > 0 and mH > 0 else 1.0
    mrest = mrest * unit
    manim = manim * unit
    if len(mrest) == len(rest) and np.max(np.linalg.norm(mrest - rest, axis=1)) <= TOL * H:
        match, order = np.arange(len(rest)), "file order"
    else:
        tree = kdtree.KDTree(len(rest))
        for i, p in enumerate(rest):
            tree.insert(p, i)
        tree.balance()
        match = np.array([tree.find(p)[1] for p in mrest])
        order = "nearest rest position"
    rest_err = float(np.max(np.linalg.norm(mrest - rest[match], axis=1))) / H
    # and the other way: every Blender vertex lies on a mimic vertex (Blender
    # may keep several vertices at one position, e.g. Collada's per-corner
    # vertices)
    back = kdtree.KDTree(len(mrest))
    for i, p in enumerate(mrest):
        back.insert(p, i)
    back.balance()
    covered = max(back.find(p)[2] for p in rest) <= TOL * H
    check(name + " rest", rest_err <= TOL and covered,
          "%d mimic / %d Blender vertices (%s%s), max %.2e H, H %.4g, unit x%g"
          % (len(mrest), len(rest), order, "" if covered else ", NOT every Blender vertex on a mimic vertex",
             rest_err, H, unit))
    mfps = 1.0 / mrate if 0 < mrate < 1 else float("nan")
    same = len(manim) == len(ref) and abs(mfps - fps) < 1e-3 * fps
    err = math.inf
    if len(manim) == len(ref):
        err = float(np.max(np.linalg.norm(manim - ref[:, match], axis=2))) / H
    check(name + " anim", same and err <= TOL,
          "%d frames at %.4g fps (Blender: %d at %.4g), max %.2e H%s"
          % (len(manim), mfps, len(ref), fps, err, note))
    return err


results = {}
for line in open(ARGS[0]):
    if not line.strip():
        continue
    name, path, outdir = line.rstrip("\n").split("\t")
    try:
        results[name] = run_case(name, path, outdir)
    except Exception as e:  # one case failing must not hide the others
        check(name, False, "%s: %s" % (type(e).__name__, e))
print("conformance: %d passed, %d failed" % (passed, failed))
