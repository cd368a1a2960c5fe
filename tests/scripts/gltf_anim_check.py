#!/usr/bin/env python3
"""End-to-end checks of glTF animations (tests/e2e/gltf_anim.cmake; issue 15, "Moving scenes").

gltf_anim_check.py convert CAD2SG STEP GLB
    `convert` writes the sibling STEP.anim.json into GLB as a glTF animation (3 node tracks,
    translation / rotation / scale channels); --no-animation writes none; a restructured
    graph with an animation is a usage error
gltf_anim_check.py play CAD2SG STEP GLB OUTDIR FRAMES SIZE
    bench on GLB plays the glb's own animation by default and equals bench on STEP with its
    .anim.json frame by frame: the same nodes updated, the same pixels (the camera path of
    the STEP run, turned into the glb's Y-up frame); --no-animation updates nothing
gltf_anim_check.py view CAD2SG GLB
    `cad2sg view GLB --frames N` under xvfb-run plays the glb's animation (nodes updated > 0)
"""
import json
import os
import shutil
import struct
import subprocess
import sys
import zlib


def run(cmd, timeout=600):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def glb_json(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        fail(f"{path} is not a glb")
    n = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + n])


def cmd_convert(cad2sg, step, glb):
    code, so, se = run([cad2sg, "convert", step, "-o", glb, "--json", glb + ".json"])
    if code != 0:
        fail(f"convert exited {code}: {se}{so}")
    if "animation: 3 tracks" not in so or ".anim.json" not in so:
        fail(f"convert did not say it writes the animation: {so}")
    doc = glb_json(glb)
    anims = doc.get("animations", [])
    if len(anims) != 1:
        fail(f"expected one glTF animation, got {len(anims)}")
    a = anims[0]
    targets = {(c["target"]["node"], c["target"]["path"]) for c in a["channels"]}
    nodes = {n for n, _ in targets}
    if len(nodes) != 3 or len(targets) != 9:
        fail(f"expected translation, rotation and scale channels on 3 nodes: {sorted(targets)}")
    names = sorted(doc["nodes"][n]["name"] for n in nodes)
    if names != ["car_1", "car_2", "car_3"]:
        fail(f"channels target {names}, expected the three cars")
    for s in a["samplers"]:
        inp = doc["accessors"][s["input"]]
        if inp["componentType"] != 5126 or "min" not in inp or "max" not in inp:
            fail(f"sampler input is not FLOAT with min/max: {inp}")
    if "fps" not in a.get("extras", {}):
        fail("the animation's extras carry no fps")
    plain = glb[:-4] + "_static.glb"
    code, so, se = run([cad2sg, "convert", step, "-o", plain, "--no-animation"])
    if code != 0 or "animations" in glb_json(plain):
        fail(f"--no-animation still wrote an animation (exit {code}): {se}")
    code, so, se = run([cad2sg, "convert", step, "-o", glb[:-4] + "_flat.glb", "--structure", "flat"])
    if code != 64 or "--structure original" not in se:
        fail(f"a flattened graph with an animation: exit {code}, stderr {se!r}")
    print(f"convert wrote {len(a['channels'])} channels on {names}; --no-animation none; flat refused")


def png_pixels(path):
    """Decodes an 8-bit RGB/RGBA PNG (what bench writes) into (width, height, rows)."""
    with open(path, "rb") as f:
        data = f.read()
    pos, idat, w, h, ch = 8, b"", 0, 0, 0
    while pos < len(data):
        n, kind = struct.unpack_from(">I4s", data, pos)
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack_from(">IIBB", body)
            if depth != 8 or ctype not in (2, 6):
                fail(f"{path}: PNG depth {depth} colour type {ctype} not handled")
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * ch
    rows, prev = [], bytearray(stride)
    for y in range(h):
        ft = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b = prev[i]
            c = prev[i - ch] if i >= ch else 0
            if ft == 1:
                line[i] = (line[i] + a) & 255
            elif ft == 2:
                line[i] = (line[i] + b) & 255
            elif ft == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, ch, rows


def diff_pixels(a, b):
    wa, ha, ca, ra = png_pixels(a)
    wb, hb, cb, rb = png_pixels(b)
    if (wa, ha) != (wb, hb):
        fail(f"{a} and {b} differ in size")
    n = 0
    for y in range(ha):
        if ra[y] == rb[y]:
            continue
        for x in range(wa):
            if ra[y][x * ca:x * ca + 3] != rb[y][x * cb:x * cb + 3]:
                n += 1
    return n


def y_up(v):
    """The glTF writer's Z-up to Y-up rotation: (x, y, z) -> (x, z, -y)."""
    return [v[0], v[2], -v[1]]


def bench(cad2sg, inp, rep, extra):
    code, so, se = run([cad2sg, "bench", inp, "--json", rep] + extra)
    if code != 0:
        fail(f"bench {inp} {' '.join(extra)} exited {code}: {se}{so}")
    with open(rep) as f:
        return json.load(f), se


def cmd_play(cad2sg, step, glb, out, frames, size):
    os.makedirs(out, exist_ok=True)
    common = ["--frames", frames, "--size", size, "--warmup", "0", "--cull", "vfc"]
    path_z = os.path.join(out, "path_z.json")
    ja, _ = bench(cad2sg, step, os.path.join(out, "step.json"),
                  common + ["--path", "orbit", "--save-path", path_z, "--images", os.path.join(out, "img_step")])
    with open(path_z) as f:
        keys = json.load(f)
    for k in keys:
        for field in ("eye", "target", "up"):
            k[field] = y_up(k[field])
    path_y = os.path.join(out, "path_y.json")
    with open(path_y, "w") as f:
        json.dump(keys, f)
    jb, se = bench(cad2sg, glb, os.path.join(out, "glb.json"),
                   common + ["--path", path_y, "--images", os.path.join(out, "img_glb")])
    if "its own animation" not in se or jb.get("animation", {}).get("tracks") != 3:
        fail(f"bench on the glb did not play its own animation: {jb.get('animation')} {se}")
    fa, fb = ja["runs"][0]["per_frame"], jb["runs"][0]["per_frame"]
    ua, ub = [f["nodes_updated"] for f in fa], [f["nodes_updated"] for f in fb]
    if ua != ub or not ua or ua[0] == 0:
        fail(f"nodes updated per frame differ: step {ua[:8]} glb {ub[:8]}")
    differ = []
    for i in range(int(frames)):
        name = f"frame_{i:04d}.png"
        d = diff_pixels(os.path.join(out, "img_step", "vfc", name), os.path.join(out, "img_glb", "vfc", name))
        if d:
            differ.append((i, d))
    if differ:
        fail(f"glb and STEP + .anim.json differ in {len(differ)} of {frames} frames (frame, pixels): {differ[:10]}")
    jc, _ = bench(cad2sg, glb, os.path.join(out, "static.json"), common[:4] + ["--no-animation"])
    if "animation" in jc or any(f["nodes_updated"] for f in jc["runs"][0]["per_frame"]):
        fail("--no-animation on the glb still moved nodes")
    print(f"{frames} frames: glb's own animation = STEP + .anim.json ({ua[0]} nodes updated per frame, "
          f"pixel-identical); --no-animation: 0")


def cmd_view(cad2sg, glb):
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        print("xvfb-run not installed: skipped")
        sys.exit(77)
    code, so, se = run([xvfb, "-a", cad2sg, "view", glb, "--frames", "6", "--size", "160x120", "--cull", "vfc,oq"])
    if code != 0:
        fail(f"view exited {code}: {se}{so}")
    if "its own animation" not in se or "view: 6 frames" not in so:
        fail(f"view did not play the glb's animation: {so} {se}")
    updated = int(so.split(" nodes updated")[0].rsplit(" ", 1)[1])
    if updated <= 0:
        fail(f"view: no nodes updated while playing: {so}")
    code, so, se = run([xvfb, "-a", cad2sg, "view", glb, "--frames", "2", "--size", "160x120", "--no-animation"])
    if code != 0 or " 0 nodes updated" not in so:
        fail(f"view --no-animation: exit {code}: {so} {se}")
    print(f"view played the glb's animation ({updated} nodes updated in the last frame)")


if __name__ == "__main__":
    a = sys.argv[1:]
    if a and a[0] == "convert" and len(a) == 4:
        cmd_convert(a[1], a[2], a[3])
    elif a and a[0] == "play" and len(a) == 7:
        cmd_play(a[1], a[2], a[3], a[4], a[5], a[6])
    elif a and a[0] == "view" and len(a) == 3:
        cmd_view(a[1], a[2])
    else:
        fail(__doc__)
