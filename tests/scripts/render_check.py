#!/usr/bin/env python3
"""End-to-end checks of `cad2sg bench` and `cad2sg view` (tests/e2e/render.cmake).

render_check.py bench CAD2SG INPUT OUTDIR [bench args...]
    runs bench with --json and --compare-to none; checks the report's structure and that
    conservative runs differ from no culling in 0 pixels.
render_check.py images CAD2SG OUTDIR       --images writes one PNG per frame
render_check.py path CAD2SG OUTDIR         a keyframe JSON file as --path
render_check.py obj CAD2SG OUTDIR          bench on an OBJ file (the importer path)
render_check.py errors CAD2SG OUTDIR       bad options give one clear error line and exit codes
render_check.py view CAD2SG                `cad2sg view --frames N` under xvfb-run -a
"""
import json
import os
import shutil
import subprocess
import sys


def run(cmd, env=None, timeout=240):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def check_report(j, expect_runs=None):
    for key in ("file", "path", "frames", "size", "gl", "scene", "runs"):
        if key not in j:
            fail(f"report lacks '{key}'")
    if expect_runs is not None and len(j["runs"]) != expect_runs:
        fail(f"expected {expect_runs} runs, got {len(j['runs'])}")
    for r in j["runs"]:
        for key in ("cull", "stages", "conservative", "frame_ms", "cull_ms", "fps", "parts", "triangles", "per_frame"):
            if key not in r:
                fail(f"run {r.get('cull')} lacks '{key}'")
        if len(r["per_frame"]) != j["frames"]:
            fail(f"run {r['cull']}: {len(r['per_frame'])} frames, expected {j['frames']}")
        for f in r["per_frame"]:
            for key in ("frame_ms", "cull_ms", "nodes_visited", "culled", "parts", "triangles", "draw_calls"):
                if key not in f:
                    fail(f"frame lacks '{key}'")
            if set(f["culled"].keys()) != set(r["stages"]):
                fail(f"culled per stage {f['culled']} does not match stages {r['stages']}")
            if f["frame_ms"] <= 0:
                fail("frame time must be positive")
        if "diff_pixels" in r and r["conservative"] and r["diff_pixels"]["max"] != 0:
            fail(f"conservative run {r['cull']} differs from no culling: {r['diff_pixels']}")
        fm = r["frame_ms"]
        if not (fm["min"] <= fm["mean"] <= fm["max"]):
            fail(f"summary out of order: {fm}")


def cmd_bench(cad2sg, inp, out, extra):
    os.makedirs(out, exist_ok=True)
    rep = os.path.join(out, "bench.json")
    code, so, se = run([cad2sg, "bench", inp, "--json", rep, "--compare-to", "none"] + extra)
    if code != 0:
        fail(f"bench exited {code}: {se}{so}")
    if "frame_ms" not in so or "fps" not in so:
        fail(f"no human table on stdout: {so}")
    with open(rep) as f:
        j = json.load(f)
    check_report(j)
    print(so)


def cmd_images(cad2sg, out):
    d = os.path.join(out, "images")
    shutil.rmtree(d, ignore_errors=True)
    code, so, se = run([cad2sg, "bench", "synthetic:parts:40", "--frames", "3", "--size", "64x48",
                        "--cull", "vfc,backface", "--cull", "none", "--images", d])
    if code != 0:
        fail(f"bench exited {code}: {se}")
    for sub in ("vfc_backface", "none"):
        files = sorted(os.listdir(os.path.join(d, sub)))
        if files != [f"frame_{i:04d}.png" for i in range(3)]:
            fail(f"{sub}: unexpected images {files}")
        with open(os.path.join(d, sub, files[0]), "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail("not a PNG")


def cmd_path(cad2sg, out):
    os.makedirs(out, exist_ok=True)
    p = os.path.join(out, "path.json")
    with open(p, "w") as f:
        json.dump([{"eye": [30, 10, 30], "target": [5, 5, 5], "fov_y": 50},
                   {"eye": [10, 40, 30], "target": [5, 5, 5], "time": 1.0},
                   {"eye": [-20, 10, 10], "target": [5, 5, 5], "time": 2.5}], f)
    # Mixed timed/untimed keys: the first has no time, so keys are evenly spaced.
    cmd_bench(cad2sg, "synthetic:parts:100", out, ["--path", p, "--frames", "5", "--size", "96x72",
                                                 "--cull", "vfc", "--cull", "backface"])
    saved = os.path.join(out, "orbit.json")
    code, so, se = run([cad2sg, "bench", "synthetic:parts:8", "--frames", "2", "--size", "32x24",
                        "--save-path", saved, "--no-render"])
    if code != 0:
        fail(f"--save-path failed: {se}")
    with open(saved) as f:
        keys = json.load(f)
    if len(keys) < 4 or "eye" not in keys[0]:
        fail("saved path has no keyframes")


def cmd_obj(cad2sg, out):
    os.makedirs(out, exist_ok=True)
    obj = os.path.join(out, "cubes.obj")
    lines = []
    v = 0
    for k in range(27):
        x, y, z = (k % 3) * 2.0, (k // 3 % 3) * 2.0, (k // 9) * 2.0
        lines.append(f"o cube{k}")
        for c in range(8):
            lines.append(f"v {x + (c & 1)} {y + (c >> 1 & 1)} {z + (c >> 2 & 1)}")
        # 6 quads, counter-clockwise seen from outside (1-based, offset v).
        for q in ((1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)):
            lines.append("f " + " ".join(str(v + i) for i in q))
        v += 8
    with open(obj, "w") as f:
        f.write("\n".join(lines) + "\n")
    cmd_bench(cad2sg, obj, out, ["--frames", "4", "--size", "96x72", "--cull", "none", "--cull", "vfc,backface",
                                 "--path", "zoom"])


def expect_error(cad2sg, args, code, text, env=None):
    c, so, se = run([cad2sg] + args, env=env)
    if c != code:
        fail(f"{args}: exit {c}, expected {code}: {se}")
    if text not in se:
        fail(f"{args}: stderr lacks '{text}': {se}")
    if len(se.strip().splitlines()) != 1:
        fail(f"{args}: expected one error line, got: {se}")


def cmd_errors(cad2sg, out):
    os.makedirs(out, exist_ok=True)
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--cull", "vfc,occlusion"], 64, "unknown technique 'occlusion'")
    # Invalid combinations of the occlusion techniques are usage errors.
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--cull", "oq,oqany"], 64, "both occlusion tests")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--cull", "oracle,stencil"], 64, "'oracle' tests nothing")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--cull", "oq:x"], 64, "'oq:x' needs a number")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--cull", "vfc,oq", "--no-render"], 64, "needs rendering")
    # Frame counts are bounded: no unbounded per-frame records, no endless viewer.
    for n in ("0", "-1", "100001"):
        expect_error(cad2sg, ["bench", "synthetic:parts:8", "--frames", n], 64, "--frames")
        expect_error(cad2sg, ["view", "synthetic:parts:8", "--frames", n], 64, "--frames")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--warmup", "soon"], 64, "--warmup soon")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--size", "12x"], 64, "--size 12x: expected WxH")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--path", "spiral"], 64, "--path spiral")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--compare-to", "vfc"], 64, "--compare-to vfc")
    expect_error(cad2sg, ["bench", "synthetic:nothing"], 64, "unknown scene")
    bad = os.path.join(out, "bad_path.json")
    with open(bad, "w") as f:
        f.write('[{"eye": [1, 2], "target": [0, 0, 0]}]')
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--path", bad], 2, "keyframe 0: 'eye' must be [x, y, z]")
    expect_error(cad2sg, ["bench", os.path.join(out, "missing.step")], 2, "missing.step")
    expect_error(cad2sg, ["bench", "synthetic:parts:8", "--egl-device", "99", "--frames", "1"], 4, "headless OpenGL")
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    expect_error(cad2sg, ["view", "synthetic:parts:8", "--frames", "1"], 4, "cannot open a window", env=env)


def cmd_view(cad2sg):
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        print("xvfb-run not installed: skipped")
        sys.exit(77)
    c, so, se = run([xvfb, "-a", cad2sg, "view", "synthetic:city:2", "--frames", "12", "--size", "320x240",
                     "--cull", "vfc,backface"])
    if c != 0:
        fail(f"view exited {c}: {se}")
    if "view: 12 frames" not in so or "parts" not in so:
        fail(f"unexpected output: {so}")
    print(so)


def main():
    a = sys.argv[1:]
    if not a:
        fail(__doc__)
    what = a[0]
    if what == "bench":
        cmd_bench(a[1], a[2], a[3], a[4:])
    elif what == "images":
        cmd_images(a[1], a[2])
    elif what == "path":
        cmd_path(a[1], a[2])
    elif what == "obj":
        cmd_obj(a[1], a[2])
    elif what == "errors":
        cmd_errors(a[1], a[2])
    elif what == "view":
        cmd_view(a[1])
    else:
        fail(f"unknown check {what}")
    print("OK")


if __name__ == "__main__":
    main()
