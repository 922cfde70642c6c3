# Blender interop check for mimic's outputs (run by tests/interop/run.sh):
#   blender -b --factory-startup --python-exit-code 1 -P blender_check.py -- DIR
# DIR holds gen_fixtures' mesh.obj, anim.pc2, anim.mdd, anim.glb, ref.bin and
# info.json. Imports the OBJ, plays the PC2 and MDD through a Mesh Cache
# modifier, imports the GLB, and compares the evaluated vertex positions with
# the reference frames. Prints one line per check and closes with
# "blender: N passed, N failed".
import json
import math
import struct
import sys

import numpy as np

# Blender 3.4's glTF importer still uses np.bool, which numpy 1.24 removed.
np.bool = bool

import bpy

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
DIR = ARGS[0] if ARGS else "."
INFO = json.load(open(DIR + "/info.json"))
NV, H, FPS = INFO["nv"], INFO["height"], INFO["fps"]
FRAMES = INFO["ref_frames"]
REF = np.fromfile(DIR + "/ref.bin", dtype="<f4").reshape(len(FRAMES), NV, 3).astype(np.float64)
# Float rounding of positions of magnitude ~H, with room for Blender's own
# float32 arithmetic (matrix application, shape-key blending).
EXACT = 1e-5 * H

passed = failed = 0


def check(name, ok, detail):
    global passed, failed
    passed += bool(ok)
    failed += not ok
    print("%s %s: %s" % ("ok  " if ok else "FAIL", name, detail), flush=True)


def check_err(name, err, tol):
    check(name, err <= tol, "max error %.3g (%.3g·height), tolerance %.3g" % (err, err / H, tol))


def world_coords(obj):
    """Evaluated vertex positions of obj (modifiers, shape keys) in world space."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    me = ev.to_mesh()
    co = np.empty(len(me.vertices) * 3, dtype=np.float64)
    me.vertices.foreach_get("co", co)
    ev.to_mesh_clear()
    co = co.reshape(-1, 3)
    m = np.array(obj.matrix_world, dtype=np.float64)
    return co @ m[:3, :3].T + m[:3, 3]


def max_dist(a, b):
    return float(np.max(np.linalg.norm(a - b, axis=1))) if len(a) == len(b) else math.inf


def imported(op, **kw):
    """Runs an import operator and returns the new mesh objects."""
    before = set(bpy.data.objects)
    op(**kw)
    return [o for o in bpy.data.objects if o not in before and o.type == "MESH"]


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, length = struct.unpack_from("<III", data, 0)
    jlen, _ = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20:20 + jlen])
    blen, _ = struct.unpack_from("<II", data, 20 + jlen)
    binc = data[28 + jlen:28 + jlen + blen]

    def accessor(i):
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        nc = {"SCALAR": 1, "VEC3": 3}[a["type"]]
        dt = {5126: "<f4", 5125: "<u4"}[a["componentType"]]
        x = np.frombuffer(binc, dtype=dt, count=a["count"] * nc,
                          offset=v.get("byteOffset", 0) + a.get("byteOffset", 0))
        return x.reshape(a["count"], nc).astype(np.float64) if nc > 1 else x
    return doc, accessor


def gltf_to_blender(p):
    # Blender's glTF importer maps glTF's y-up (x, y, z) to z-up (x, -z, y).
    return np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)


scene = bpy.context.scene
scene.render.fps = int(FPS)
scene.render.fps_base = 1.0
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)

# The checks below only mean something if the frames differ by far more
# than their tolerance (a cache that failed to load shows frame 0).
gap = min(max_dist(REF[i], REF[j]) for i in range(len(FRAMES)) for j in range(i))
check("reference frames differ", gap > 100 * EXACT,
      "closest pair %.3g apart (%.3g·height)" % (gap, gap / H))

# ------------------------------------------------------------------ OBJ
# forward Y, up Z: Blender's own axes, so the importer rotates nothing.
objs = imported(bpy.ops.wm.obj_import, filepath=DIR + "/mesh.obj",
                forward_axis="Y", up_axis="Z")
obj = objs[0] if len(objs) == 1 else None
check("obj import", obj is not None and len(obj.data.vertices) == NV,
      "%d objects, %s vertices (want 1, %d)" %
      (len(objs), len(obj.data.vertices) if obj else "-", NV))
if obj is not None:
    # Vertex order: the imported rest positions are frame 0, vertex by vertex.
    check_err("obj vertex order (vs frame %d)" % FRAMES[0], max_dist(world_coords(obj), REF[0]),
              EXACT)
    mod = obj.modifiers.new("cache", "MESH_CACHE")
    mod.frame_start = 0.0   # scene frame f plays cache frame f
    for fmt in ("PC2", "MDD"):
        mod.cache_format = fmt
        mod.filepath = DIR + "/anim." + fmt.lower()
        err = 0.0
        for i, f in enumerate(FRAMES):
            scene.frame_set(f)
            err = max(err, max_dist(world_coords(obj), REF[i]))
        check_err("%s mesh cache, frames %s" % (fmt, FRAMES), err, EXACT)
    bpy.data.objects.remove(obj)

# ------------------------------------------------------------------ GLB
doc, accessor = read_glb(DIR + "/anim.glb")
prim = doc["meshes"][0]["primitives"][0]
base = accessor(prim["attributes"]["POSITION"])
targets = [accessor(t["POSITION"]) for t in prim["targets"]]
samp = doc["animations"][0]["samplers"][0]
times = accessor(samp["input"])
weights = accessor(samp["output"]).reshape(len(times), len(targets))
# The importer keeps only the vertices the triangles use, in index order.
used = np.unique(accessor(prim["indices"]).astype(np.int64))


def decode(w):
    return gltf_to_blender(base + sum(wc * t for wc, t in zip(w, targets)))[used]


objs = imported(bpy.ops.import_scene.gltf, filepath=DIR + "/anim.glb")
obj = objs[0] if len(objs) == 1 else None
check("glb import", obj is not None and len(obj.data.vertices) == len(used)
      and obj.data.shape_keys is not None
      and len(obj.data.shape_keys.key_blocks) == len(targets) + 1,
      "%d objects, %s vertices, %d targets" %
      (len(objs), len(obj.data.vertices) if obj else "-", len(targets)))
if obj is not None:
    # Blender plays exactly what the file encodes: frame k at time k/fps,
    # weights unclamped, LINEAR between keys (checked half-way).
    err = 0.0
    for f in FRAMES:
        scene.frame_set(f)
        err = max(err, max_dist(world_coords(obj), decode(weights[f])))
    f = FRAMES[1]
    scene.frame_set(f, subframe=0.5)
    err = max(err, max_dist(world_coords(obj), decode(0.5 * (weights[f] + weights[f + 1]))))
    check_err("glb morph animation vs its decoding, frames %s and %g" % (FRAMES, f + 0.5),
              err, EXACT)
    # Against the input animation: frame k's squared residual is at most the
    # whole clip's, frames·nv·rms², so its RMS over vertices is at most
    # sqrt(frames)·rms.
    worst_rms = worst_max = 0.0
    for i, f in enumerate(FRAMES):
        scene.frame_set(f)
        d = np.linalg.norm(world_coords(obj) - gltf_to_blender(REF[i])[used], axis=1)
        worst_rms = max(worst_rms, float(np.sqrt(np.mean(d * d))))
        worst_max = max(worst_max, float(np.max(d)))
    bound = math.sqrt(INFO["frames"]) * INFO["glb_rms"] + EXACT
    check("glb vs input frames %s" % FRAMES, worst_rms <= bound,
          "RMS %.3g (%.3g·height), bound %.3g; max error %.3g (%.3g·height); "
          "file RMS %.3g·height" % (worst_rms, worst_rms / H, bound, worst_max, worst_max / H,
                                     INFO["glb_rms"] / H))

print("blender: %d passed, %d failed" % (passed, failed), flush=True)
sys.exit(1 if failed else 0)
