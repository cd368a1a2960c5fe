#!/usr/bin/env python3
"""End-to-end checks of OBJ import with the real cad2sg CLI (declared in tests/e2e/obj.cmake).

  obj_check.py make DIR                         write the test OBJ files into DIR
  obj_check.py convert CAD2SG IN.obj OUT.glb [ARGS...]
        convert; the part count (`cad2sg info --json`) must equal the number of `o`
        statements (of `g` with --obj-groups), the bounds the file's v coordinates, and the
        glb's triangles must cover the file's polygons' area exactly
  obj_check.py bad CAD2SG IN.obj OUT.glb "EXPECTED TEXT"
        must exit 2 with the text (file and line) on stderr and leave no OUT.glb behind
"""
import json
import math
import os
import struct
import subprocess
import sys


def write_inputs(d):
    os.makedirs(d, exist_ok=True)
    lines = ["# cad2sg e2e: objects, groups, a concave polygon, materials", "mtllib parts.mtl"]
    nv = 0
    for k in range(5):
        x0 = 10.0 * k
        lines.append(f"o part{k}")
        lines.append(f"g group{k}a")
        lines.append("usemtl red" if k % 2 else "usemtl blue")
        # An E-shaped concave 12-gon in z = k (area 11)
        e = [(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (3, 2), (3, 3), (1, 3), (1, 4), (3, 4), (3, 5), (0, 5)]
        for (x, y) in e:
            lines.append(f"v {x0 + x} {y - 2.5} {k}")
        lines.append("f " + " ".join(str(nv + i + 1) for i in range(len(e))))
        nv += len(e)
        lines.append(f"g group{k}b")
        lines.append("usemtl red")
        for (x, y, z) in [(0, 0, 1), (1, 0, 1), (1, 1, 1.5), (0, 1, 1)]:
            lines.append(f"v {x0 + x} {y} {k + z}")
        lines.append("f -4 -3 -2 -1")
        nv += 4
    with open(os.path.join(d, "parts.obj"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(d, "parts.mtl"), "w") as f:
        f.write("newmtl red\nKd 0.8 0.1 0.1\nNs 50\nnewmtl blue\nKd 0.1 0.1 0.8\nd 0.5\n")
    bad = {
        "zero_index.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n",
        "out_of_range.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\n# c\nf 1 2 7\n",
        "nan.obj": "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
        "inf.obj": "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n",
        "short_face.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
        "truncated.obj": "v 0 0 0\nv 1 0 0\nv 0 1",
        "binary.obj": "v 0 0 0\n\x00\x01\x02garbage\x7f\n",
        "empty.obj": "",
    }
    for name, text in bad.items():
        with open(os.path.join(d, name), "wb") as f:
            f.write(text.encode("latin-1"))


def obj_facts(path, groups):
    count, lo, hi, area = 0, [math.inf] * 3, [-math.inf] * 3, 0.0
    verts = []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == ("g" if groups else "o"):
                count += 1
            elif t[0] == "v":
                p = [float(x) for x in t[1:4]]
                verts.append(p)
                lo = [min(a, b) for a, b in zip(lo, p)]
                hi = [max(a, b) for a, b in zip(hi, p)]
            elif t[0] == "f":
                idx = [int(c.split("/")[0]) for c in t[1:]]
                pts = [verts[i - 1] if i > 0 else verts[len(verts) + i] for i in idx]
                # Newell normal length / 2 = area of a planar polygon; for the non-planar quad,
                # the triangulation's area is what counts: computed from its fan below.
                if len(pts) == 4:
                    area += tri_area(pts[0], pts[1], pts[2]) + tri_area(pts[0], pts[2], pts[3])
                else:
                    n = [0.0, 0.0, 0.0]
                    for i in range(len(pts)):
                        a, b = pts[i], pts[(i + 1) % len(pts)]
                        n[0] += (a[1] - b[1]) * (a[2] + b[2])
                        n[1] += (a[2] - b[2]) * (a[0] + b[0])
                        n[2] += (a[0] - b[0]) * (a[1] + b[1])
                    area += 0.5 * math.sqrt(sum(c * c for c in n))
    return count, lo, hi, area


def tri_area(a, b, c):
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    x = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    return 0.5 * math.sqrt(sum(t * t for t in x))


def glb_area(path):
    data = open(path, "rb").read()
    magic, _, _ = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF", "not a glb"
    jlen, _ = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20:20 + jlen])
    off = 20 + jlen
    blen, _ = struct.unpack_from("<II", data, off)
    binary = data[off + 8:off + 8 + blen]

    def read(acc_id):
        acc = doc["accessors"][acc_id]
        view = doc["bufferViews"][acc["bufferView"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[acc["type"]]
        fmt = {5126: "f", 5125: "I", 5123: "H", 5121: "B"}[acc["componentType"]]
        size = struct.calcsize(fmt)
        stride = view.get("byteStride", size * comps)
        return [struct.unpack_from("<" + fmt * comps, binary, start + i * stride) for i in range(acc["count"])]

    total = 0.0
    for mesh in doc.get("meshes", []):
        for prim in mesh["primitives"]:
            pos = read(prim["attributes"]["POSITION"])
            idx = [i[0] for i in read(prim["indices"])]
            for t in range(0, len(idx), 3):
                total += tri_area(pos[idx[t]], pos[idx[t + 1]], pos[idx[t + 2]])
    return total


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def convert(cad2sg, src, out, args):
    groups = "--obj-groups" in args
    if os.path.exists(out):
        os.remove(out)
    r = run([cad2sg, src, "-o", out] + args)
    if r.returncode != 0:
        sys.exit(f"convert failed ({r.returncode}): {r.stderr}")
    info = run([cad2sg, "info", src, "--json"] + args)
    if info.returncode != 0:
        sys.exit(f"info failed: {info.stderr}")
    j = json.loads(info.stdout)
    count, lo, hi, area = obj_facts(src, groups)
    if j["parts"] != count:
        sys.exit(f"parts {j['parts']} != {count} ({'g' if groups else 'o'} statements)")
    b = j["bounds"]
    for got, want in ((b["min"], lo), (b["max"], hi)):
        if any(abs(g - w) > 1e-6 * (1 + abs(w)) for g, w in zip(got, want)):
            sys.exit(f"bounds {b} != file coordinates {lo} .. {hi}")
    if j["import"]["unit"] != "unspecified (metres assumed)":
        sys.exit(f"unit {j['import']['unit']!r}")
    got = glb_area(out)
    if abs(got - area) > 1e-5 * area:
        sys.exit(f"triangles cover {got}, polygons {area}")
    print(f"ok: {count} parts, bounds {lo}..{hi}, area {got:.6f}")


def bad(cad2sg, src, out, expected):
    if os.path.exists(out):
        os.remove(out)
    r = run([cad2sg, src, "-o", out])
    if r.returncode != 2:
        sys.exit(f"exit code {r.returncode}, expected 2; stderr: {r.stderr}")
    if expected not in r.stderr:
        sys.exit(f"stderr {r.stderr!r} lacks {expected!r}")
    leftovers = [f for f in os.listdir(os.path.dirname(out) or ".") if f.startswith(os.path.basename(out))]
    if leftovers:
        sys.exit(f"output left behind: {leftovers}")
    print(f"ok: {r.stderr.strip()}")


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "make":
        write_inputs(sys.argv[2])
    elif cmd == "convert":
        convert(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:])
    elif cmd == "bad":
        bad(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5])
    else:
        sys.exit(__doc__)
