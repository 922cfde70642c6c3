# make bench, peers: Blender's own deformers on the meshes of bench_mimic's
# scale section, beside mimic's numbers.
#   blender -b --factory-startup --python-exit-code 1 -P bench/peers.py -- DIR [TARGET...]
# DIR holds what `bench_mimic --export DIR` wrote: source.obj and
# source.pc2 (BCN_Epileptic and its clip), human15k/57k/230k.obj,
# inputs.txt, and mimic.txt (mimic's bench lines).
# Per target:
#   surface_deform  the source played by Mesh Cache (its clip as PC2), the
#                   target bound to it by Surface Deform (bind_s: the bind)
#   armature_auto   the target parented to an armature of its joints
#                   (data/human.joints.json) with automatic weights (bind_s:
#                   the weighting), the bones keyed to turn every frame
# frame_ms: the median over RUNS passes of scene.frame_set over the clip
# (which evaluates the depsgraph), minus the same passes over an empty
# scene, per frame; source_ms: the source's Mesh Cache alone, likewise.
# ratio_X: mimic's per-frame time (skinned_TARGET_stream / _batch16) over
# the peer's, so below 1 mimic is faster. One line per peer and target:
#   bench peer_NAME target=T target_vertices=N source_vertices=N frames=N
#         bind_s=X frame_ms=X ... ratio_NAME=X ratio_NAME_batch16=X
import json
import math
import os
import statistics
import sys
import time

import bpy

RUNS = 3
ARGS = sys.argv[sys.argv.index("--") + 1:]
DIR, ONLY = ARGS[0], ARGS[1:]   # ONLY: target names to run (default: all)


def read_inputs():
    src, targets = None, []
    with open(os.path.join(DIR, "inputs.txt")) as f:
        for line in f:
            w = line.split()
            kv = dict(x.split("=", 1) for x in w[2:])
            if w[0] == "source":
                src = (w[1], kv)
            else:
                targets.append((w[1], kv))
    return src, targets


def read_mimic():
    """{config: {key: value}} from mimic's bench lines."""
    out = {}
    with open(os.path.join(DIR, "mimic.txt")) as f:
        for line in f:
            w = line.split()
            if len(w) > 2 and w[0] == "bench":
                out[w[1]] = {k: float(v) for k, v in (x.split("=", 1) for x in w[2:])}
    return out


def clear():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    for m in list(bpy.data.meshes):
        bpy.data.meshes.remove(m)
    for a in list(bpy.data.armatures):
        bpy.data.armatures.remove(a)
    for a in list(bpy.data.actions):
        bpy.data.actions.remove(a)


def import_obj(name):
    """One object of the OBJ's vertices in file order (the importer makes
    an object per group), so that a cache of that order plays on it."""
    verts, faces = [], []
    with open(os.path.join(DIR, name)) as f:
        for line in f:
            if line.startswith("v "):
                verts.append(tuple(float(x) for x in line.split()[1:4]))
            elif line.startswith("f "):
                faces.append([int(x.split("/")[0]) - 1 for x in line.split()[1:]])
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.validate()
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def pass_ms(scene, frames):
    """Median milliseconds per frame of frame_set over the clip."""
    t = []
    for _ in range(RUNS):
        scene.frame_set(frames - 1)
        t0 = time.perf_counter()
        for f in range(frames):
            scene.frame_set(f)
        t.append(1e3 * (time.perf_counter() - t0) / frames)
    return statistics.median(t)


def bbox(obj):
    co = [obj.matrix_world @ v.co for v in obj.data.vertices]
    lo = [min(c[k] for c in co) for k in range(3)]
    hi = [max(c[k] for c in co) for k in range(3)]
    return lo, hi


def fit_onto(obj, ref):
    """Scales and moves obj so that its box sits on ref's (same height)."""
    lo, hi = bbox(obj)
    rlo, rhi = bbox(ref)
    s = (rhi[1] - rlo[1]) / (hi[1] - lo[1])   # y is up in both files
    obj.scale = (s, s, s)
    bpy.context.view_layer.update()
    lo, hi = bbox(obj)
    obj.location = tuple(obj.location[k] + 0.5 * (rlo[k] + rhi[k]) - 0.5 * (lo[k] + hi[k]) for k in range(3))
    bpy.context.view_layer.update()


def armature_of(joints_path, frames):
    with open(joints_path) as f:
        doc = json.load(f)
    js = doc["joints"]
    pos = {j["name"]: j["position"] for j in js}
    kids = {j["name"]: [] for j in js}
    for j in js:
        if j.get("parent"):
            kids[j["parent"]].append(j["name"])
    arm = bpy.data.armatures.new("rig")
    obj = bpy.data.objects.new("rig", arm)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    size = max(max(p[1] for p in pos.values()) - min(p[1] for p in pos.values()), 1e-6)
    bones = {}
    for j in js:
        n = j["name"]
        b = arm.edit_bones.new(n)
        b.head = pos[n]
        if kids[n]:   # towards its children's mean
            tail = [sum(pos[c][k] for c in kids[n]) / len(kids[n]) for k in range(3)]
        else:         # a leaf: on, along its parent's bone
            p = pos[j["parent"]] if j.get("parent") else [pos[n][0], pos[n][1] - 1, pos[n][2]]
            d = [pos[n][k] - p[k] for k in range(3)]
            dn = math.sqrt(sum(x * x for x in d)) or 1
            tail = [pos[n][k] + 0.05 * size * d[k] / dn for k in range(3)]
        if math.dist(tail, pos[n]) < 1e-4 * size:
            tail = [pos[n][0], pos[n][1] + 0.02 * size, pos[n][2]]
        b.tail = tail
        bones[n] = b
    for j in js:
        if j.get("parent"):
            bones[j["name"]].parent = bones[j["parent"]]
    bpy.ops.object.mode_set(mode="OBJECT")
    # every bone turns a little, differently, all through the clip
    for i, pb in enumerate(obj.pose.bones):
        pb.rotation_mode = "XYZ"
        for f in range(0, frames, 10):
            a = 0.2 * math.sin(0.7 * i + 0.3 * f)
            pb.rotation_euler = (a, 0.5 * a, -a)
            pb.keyframe_insert("rotation_euler", frame=f)
    return obj


def main():
    (src_name, src_kv), targets = read_inputs()
    mimic = read_mimic()
    frames = int(src_kv["frames"])
    scene = bpy.context.scene
    scene.render.fps = int(round(float(src_kv["fps"])))
    scene.frame_start, scene.frame_end = 0, frames - 1
    empty = bpy.data.scenes.new("empty")
    empty.frame_start, empty.frame_end = 0, frames - 1
    print("%-26s %10s %8s %10s %10s %8s %8s" % ("peer", "target", "bind_s", "frame_ms", "mimic_ms", "ratio",
                                                 "ratio_b16"), flush=True)

    def report(peer, tname, kv, bind_s, frame_ms, extra=""):
        m = mimic.get("skinned_%s_stream" % tname, {}).get("total_ms")
        b = mimic.get("skinned_%s_batch16" % tname, {}).get("total_ms")
        ratio = "%.3f" % (m / frame_ms) if m and frame_ms > 0 else "nan"
        ratio_b = "%.3f" % (b / frame_ms) if b and frame_ms > 0 else "nan"
        print("%-26s %10s %8.3f %10.3f %10s %8s %8s" % (peer, tname, bind_s, frame_ms,
                                                        "%.3f" % m if m else "-", ratio, ratio_b))
        print("bench peer_%s target=%s target_vertices=%s source_vertices=%s frames=%d bind_s=%.3f "
              "frame_ms=%.3f%s ratio_%s=%s ratio_%s_batch16=%s" %
              (peer, tname, kv["vertices"], src_kv["vertices"], frames, bind_s, frame_ms, extra, peer, ratio,
               peer, ratio_b), flush=True)

    base = pass_ms(empty, frames)
    for tfile, kv in targets:
        tname = tfile.rsplit(".", 1)[0]
        if ONLY and tname not in ONLY:
            continue
        # Surface Deform onto the source played by Mesh Cache.
        clear()
        src = import_obj(src_name)
        if len(src.data.vertices) != int(src_kv["vertices"]):
            print("peers: %s: %d vertices after import, the cache has %s: skipped" %
                  (src_name, len(src.data.vertices), src_kv["vertices"]), flush=True)
            return 1
        cache = src.modifiers.new("cache", "MESH_CACHE")
        cache.cache_format = "PC2"
        cache.filepath = os.path.join(DIR, "source.pc2")
        cache.frame_start = 0.0   # scene frame f plays cache frame f
        scene.frame_set(0)
        source_ms = pass_ms(scene, frames) - base
        tgt = import_obj(tfile)
        fit_onto(tgt, src)
        sd = tgt.modifiers.new("sd", "SURFACE_DEFORM")
        sd.target = src
        bpy.context.view_layer.objects.active = tgt
        t0 = time.perf_counter()
        bpy.ops.object.surfacedeform_bind(modifier="sd")
        bpy.context.evaluated_depsgraph_get().update()   # the bind runs on evaluation
        bind_s = time.perf_counter() - t0
        if not sd.is_bound:
            print("peers: surface_deform %s: not bound" % tname, flush=True)
        else:
            report("surface_deform", tname, kv, bind_s, pass_ms(scene, frames) - base,
                   " source_ms=%.3f" % source_ms)
        # Armature with automatic weights.
        clear()
        tgt = import_obj(tfile)
        rig = armature_of(kv["joints"], frames)
        bpy.ops.object.select_all(action="DESELECT")
        tgt.select_set(True)
        rig.select_set(True)
        bpy.context.view_layer.objects.active = rig
        t0 = time.perf_counter()
        bpy.ops.object.parent_set(type="ARMATURE_AUTO")
        bpy.context.evaluated_depsgraph_get().update()
        bind_s = time.perf_counter() - t0
        weighted = sum(1 for v in tgt.data.vertices if len(v.groups))
        report("armature_auto", tname, kv, bind_s, pass_ms(scene, frames) - base,
               " weighted_vertices=%d" % weighted)
    return 0


sys.exit(main())
