#!/usr/bin/env python3
"""Writes the seed corpus fuzz/corpus/<target>/: a few tiny, valid files per
parser, made here (no third-party data, so nothing to license). The assimp
seeds start with the byte that fuzz_assimp.c maps to their extension.
Run from the repository root: python3 fuzz/seeds.py"""
import base64
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def put(target, name, data):
    d = os.path.join(ROOT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


# A unit tetrahedron: positions and counter-clockwise triangles.
V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def obj():
    vs = "".join("v %g %g %g\n" % v for v in V)
    put("obj", "tet.obj", vs + "".join("f %d %d %d\n" % tuple(i + 1 for i in t) for t in T))
    put("obj", "groups.obj", "# quad and negative indices\no a\n" + vs +
        "vt 0 0\nvn 0 0 1\ng one\nf 1/1/1 2/1/1 3/1/1 4/1/1\ng two\nf -1 -2 -3\n")


def ply():
    head = "ply\nformat %s 1.0\nelement vertex 4\nproperty float x\nproperty float y\n" \
           "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
    body = "".join("%g %g %g\n" % v for v in V) + "".join("3 %d %d %d\n" % t for t in T)
    put("ply", "ascii.ply", head % "ascii" + body)
    for fmt, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        b = (head % fmt).encode()
        b += b"".join(struct.pack(e + "3f", *v) for v in V)
        b += b"".join(struct.pack(e + "B3i", 3, *t) for t in T)
        put("ply", fmt + ".ply", b)


def off():
    put("off", "tet.off", "OFF\n4 4 6\n" + "".join("%g %g %g\n" % v for v in V) +
        "".join("3 %d %d %d\n" % t for t in T))
    put("off", "quad.off", "OFF\n# a comment\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")


def iqm(with_mesh, with_clip=True):
    """IQM v2: a 3-joint chain (parents -1, 0, 1), one 2-frame clip (unless
    not with_clip); with_mesh adds the tetrahedron skinned to the joints and
    the joints themselves."""
    text = b"\0tet\0root\0mid\0tip\0clip\0"
    name = {n: text.index(n.encode() + b"\0") for n in ("tet", "root", "mid", "tip", "clip")}
    blocks = []
    off = [124]

    def block(data):
        o = off[0]
        blocks.append(data)
        off[0] += len(data)
        return o

    h = dict.fromkeys(range(27), 0)
    h[0] = 2
    h[3], h[4] = len(text), block(text)
    if with_mesh:
        pos = block(b"".join(struct.pack("<3f", *v) for v in V))
        bi = block(bytes([0, 0, 0, 0, 1, 0, 0, 0, 2, 1, 0, 0, 2, 0, 0, 0]))
        bw = block(bytes([255, 0, 0, 0, 255, 0, 0, 0, 128, 127, 0, 0, 255, 0, 0, 0]))
        h[7], h[8] = 3, len(V)
        h[9] = block(struct.pack("<5I", 0, 0, 7, 3, pos) + struct.pack("<5I", 4, 0, 1, 4, bi) +
                     struct.pack("<5I", 5, 0, 1, 4, bw))
        h[10] = len(T)  # IQM triangles are clockwise
        h[11] = block(b"".join(struct.pack("<3I", t[0], t[2], t[1]) for t in T))
        h[5], h[6] = 1, block(struct.pack("<6I", name["tet"], 0, 0, len(V), 0, len(T)))
        joints = b""
        for j, n in enumerate(("root", "mid", "tip")):
            joints += struct.pack("<Ii10f", name[n], j - 1, 0, 0, 0.3 if j else 0,
                                  0, 0, 0, 1, 1, 1, 1)
        h[13], h[14] = 3, block(joints)
    if not with_clip:
        h[1] = off[0]
        return b"INTERQUAKEMODEL\0" + struct.pack("<27I", *(h[i] for i in range(27))) + \
            b"".join(blocks)
    # Poses: translate z animated (mask bit 2), the rest constant.
    poses = b""
    for j in range(3):
        offs = [0, 0, 0.3 if j else 0, 0, 0, 0, 1, 1, 1, 1]
        scales = [0, 0, 0.001, 0, 0, 0, 0, 0, 0, 0]
        poses += struct.pack("<iI10f10f", j - 1, 1 << 2, *offs, *scales)
    h[15], h[16] = 3, block(poses)
    h[17], h[18] = 1, block(struct.pack("<3IfI", name["clip"], 0, 2, 10.0, 0))
    h[19], h[20] = 2, 3
    h[21] = block(struct.pack("<6H", 0, 100, 200, 300, 400, 500))
    h[1] = off[0]
    head = b"INTERQUAKEMODEL\0" + struct.pack("<27I", *(h[i] for i in range(27)))
    return head + b"".join(blocks)


def md2(frames):
    """MD2 v8: the tetrahedron, frames named run1, run2, … (one group)."""
    nv = len(V)
    framesize = 40 + 4 * nv
    st = struct.pack("<2h", 0, 0)
    tris = b"".join(struct.pack("<6H", t[2], t[1], t[0], 0, 0, 0) for t in T)
    fr = b""
    for k in range(frames):
        fr += struct.pack("<3f3f16s", 0.01, 0.01, 0.01, 0, 0, k * 0.1, b"run%d" % (k + 1))
        fr += b"".join(bytes([int(v[0] * 100), int(v[1] * 100), int(v[2] * 100), 0]) for v in V)
    ofs_skins = 68
    ofs_st = ofs_skins
    ofs_tris = ofs_st + len(st)
    ofs_frames = ofs_tris + len(tris)
    ofs_gl = ofs_frames + len(fr)
    head = b"IDP2" + struct.pack("<16i", 8, 8, 8, framesize, 0, nv, 1, len(T), 0, frames,
                                 ofs_skins, ofs_st, ofs_tris, ofs_frames, ofs_gl, ofs_gl)
    return head + st + tris + fr


def caches():
    for frames in (1, 3):
        pc2 = b"POINTCACHE2\0" + struct.pack("<iiffi", 1, len(V), 0, 1, frames)
        mdd = struct.pack(">ii", frames, len(V)) + b"".join(struct.pack(">f", k / 30)
                                                            for k in range(frames))
        for k in range(frames):
            pc2 += b"".join(struct.pack("<3f", v[0], v[1], v[2] + k) for v in V)
            mdd += b"".join(struct.pack(">3f", v[0], v[1], v[2] + k) for v in V)
        put("pc2", "f%d.pc2" % frames, pc2)
        put("mdd", "f%d.mdd" % frames, mdd)


def json_files():
    put("joints", "chain.json", '{"up": "z", "joints": [{"name": "hips", "position": [0, 0, 0.95],'
        ' "parent": null}, {"name": "spine", "position": [0, 0, 1.2], "parent": "hips"}]}\n')
    put("joints", "reorder.json", '{"up": "y", "joints": [{"name": "b", "position": [0, 1, 0],'
        ' "parent": "a"}, {"name": "a", "position": [0, 0.5, 0], "parent": null},'
        ' {"name": "c", "position": [1e-3, -2.5e2, 0], "parent": "b"}]}\n')
    put("joint_map", "map.json", '{"Hips": "pelvis", "Spine": "spine_01", "LeftArm": "upperarm_l"}\n')
    put("joint_map", "empty.json", '{}')
    put("joint_map", "escapes.json", '{"a\\u00e9": "b\\n", "": "x"}')


EXT = ["x", "dae", "gltf", "glb", "fbx", "smd", "b3d", "ms3d", "3ds", "md5mesh", "stl", "ase",
       "mesh.xml", "bvh", "lwo", "ac", "nff", "raw"]


def assimp():
    def seed(ext, name, data):
        data = data.encode() if isinstance(data, str) else data
        put("assimp", name, bytes([EXT.index(ext)]) + data)

    seed("x", "tet.x", "xof 0303txt 0032\nFrame Root {\n FrameTransformMatrix {1.0,0.0,0.0,0.0,"
         "0.0,1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0;;}\n Mesh tet {\n  4;\n  0.0;0.0;0.0;,\n"
         "  1.0;0.0;0.0;,\n  0.0;1.0;0.0;,\n  0.0;0.0;1.0;;\n  4;\n  3;0,2,1;,\n  3;0,1,3;,\n"
         "  3;0,3,2;,\n  3;1,2,3;;\n }\n}\n")
    seed("stl", "tet.stl", "solid tet\n" + "".join(
        "facet normal 0 0 0\nouter loop\n" + "".join("vertex %g %g %g\n" % V[i] for i in t) +
        "endloop\nendfacet\n" for t in T) + "endsolid tet\n")
    seed("smd", "tet.smd", "version 1\nnodes\n0 \"root\" -1\n1 \"tip\" 0\nend\nskeleton\ntime 0\n"
         "0 0 0 0 0 0 0\n1 0 0 1 0 0 0\ntime 1\n0 0 0 0 0 0 0\n1 0 0 1.5 0 0 0\nend\ntriangles\n" +
         "".join("mat\n" + "".join("%d %g %g %g 0 0 1 0 0\n" % ((1 if i == 3 else 0,) + V[i])
                                   for i in t) for t in T) + "end\n")
    pos = b"".join(struct.pack("<3f", *v) for v in V)
    idx = b"".join(struct.pack("<3H", *t) for t in T)
    buf = pos + idx
    gltf = ('{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],'
            '"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],'
            '"buffers":[{"byteLength":%d,"uri":"data:application/octet-stream;base64,%s"}],'
            '"bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":24}],'
            '"accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",'
            '"min":[0,0,0],"max":[1,1,1]},{"bufferView":1,"componentType":5123,"count":12,'
            '"type":"SCALAR"}]}')
    seed("gltf", "tet.gltf", gltf % (len(buf), base64.b64encode(buf).decode()))
    seed("dae", "tet.dae", '<?xml version="1.0"?>\n<COLLADA xmlns="http://www.collada.org/2005/11/'
         'COLLADASchema" version="1.4.1"><asset><up_axis>Z_UP</up_axis></asset>'
         '<library_geometries><geometry id="g"><mesh><source id="p"><float_array id="pa" count="12">'
         + " ".join("%g %g %g" % v for v in V) + '</float_array><technique_common><accessor '
         'source="#pa" count="4" stride="3"><param name="X" type="float"/><param name="Y" '
         'type="float"/><param name="Z" type="float"/></accessor></technique_common></source>'
         '<vertices id="v"><input semantic="POSITION" source="#p"/></vertices><triangles count="4">'
         '<input semantic="VERTEX" source="#v" offset="0"/><p>' +
         " ".join("%d %d %d" % t for t in T) + '</p></triangles></mesh></geometry>'
         '</library_geometries><library_visual_scenes><visual_scene id="s"><node id="n">'
         '<instance_geometry url="#g"/></node></visual_scene></library_visual_scenes><scene>'
         '<instance_visual_scene url="#s"/></scene></COLLADA>\n')


obj()
ply()
off()
put("iqm", "tet.iqm", iqm(True))
put("iqm", "no_clip.iqm", iqm(True, False))
put("iqm_anim", "chain.iqm", iqm(False))
put("iqm_anim", "model_with_clip.iqm", iqm(True))
put("md2", "f1.md2", md2(1))
put("md2", "f3.md2", md2(3))
caches()
json_files()
assimp()
