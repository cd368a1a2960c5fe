#!/usr/bin/env python3
"""End-to-end checks of moving scenes (tests/e2e/moving.cmake; issue 15).

moving_check.py gen CAD2SG OUT.step
    generates f1anim (three cars driving a figure eight; OUT.anim.json beside it)
moving_check.py play CAD2SG FILE OUTDIR FRAMES SIZE CULL...
    bench plays the animation beside FILE: every frame updates exactly the moved subtrees
    and their ancestors (all nodes but the static ground and the two obstacles), the cars
    move (frames differ), and every conservative configuration is pixel-identical to
    --cull none on every frame
moving_check.py static CAD2SG FILE OUTDIR
    with --no-animation nothing is updated (0 nodes per frame), and a broken animation file
    is refused with exit 2 and a message naming it
"""
import json
import os
import subprocess
import sys


def run(cmd, timeout=600):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def bench(cad2sg, inp, rep, extra):
    code, so, se = run([cad2sg, "bench", inp, "--json", rep] + extra)
    if code != 0:
        fail(f"bench {' '.join(extra)} exited {code}: {se}{so}")
    with open(rep) as f:
        return json.load(f), se


def cmd_gen(cad2sg, out):
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    code, so, se = run([cad2sg, "samples", "f1anim", "-o", out, "--scale", "0.1"])
    anim = os.path.splitext(out)[0] + ".anim.json"
    if code != 0 or not os.path.exists(out) or not os.path.exists(anim):
        fail(f"samples f1anim exited {code}: {se}{so}")


def cmd_play(cad2sg, inp, out, frames, size, culls):
    os.makedirs(out, exist_ok=True)
    extra = ["--path", "orbit", "--frames", frames, "--size", size, "--warmup", "1", "--compare-to", "none",
             "--images", os.path.join(out, "img")]
    for c in ["none"] + culls:
        extra += ["--cull", c]
    j, se = bench(cad2sg, inp, os.path.join(out, "play.json"), extra)
    if "playing" not in se or ".anim.json" not in se:
        fail(f"bench did not say it plays the animation: {se}")
    if j.get("animation", {}).get("tracks") != 3:
        fail(f"expected 3 animation tracks: {j.get('animation')}")
    nodes = j["scene"]["nodes"]
    # Moved: the three cars' subtrees; refitted: f1anim's top group and the root. Static: the
    # ground and the two obstacles (leaf parts under the top group).
    expect = nodes - 3
    for r in j["runs"]:
        for f in r["per_frame"]:
            if f["nodes_updated"] != expect:
                fail(f"{r['cull']} frame {f['frame']}: {f['nodes_updated']} nodes updated, expected {expect} of {nodes}")
        if r["cull"] == "none":
            continue
        if r["conservative"] and r["diff_pixels"]["max"] != 0:
            bad = [(f["frame"], f["diff_pixels"]) for f in r["per_frame"] if f.get("diff_pixels", 0)]
            fail(f"conservative '{r['cull']}' differs from --cull none on a moving scene: {bad[:10]}")
    # The cars move: the first and the middle frame of the reference differ.
    d = os.path.join(out, "img", "none")
    a = open(os.path.join(d, "frame_0000.png"), "rb").read()
    b = open(os.path.join(d, f"frame_{int(frames) // 2:04d}.png"), "rb").read()
    if a == b:
        fail("frames 0 and the middle one are identical: nothing moved")
    print(f"{len(j['runs'])} configurations x {frames} frames: {expect} of {nodes} nodes updated per frame, "
          f"conservative ones pixel-identical to none")


def cmd_static(cad2sg, inp, out):
    os.makedirs(out, exist_ok=True)
    j, _ = bench(cad2sg, inp, os.path.join(out, "static.json"),
                 ["--no-animation", "--frames", "5", "--size", "160x120", "--warmup", "0", "--cull", "vfc"])
    if "animation" in j:
        fail("--no-animation still played an animation")
    for f in j["runs"][0]["per_frame"]:
        if f["nodes_updated"] != 0:
            fail(f"static scene: {f['nodes_updated']} nodes updated in frame {f['frame']}")
    bad = os.path.join(out, "broken.anim.json")
    with open(bad, "w") as f:
        f.write('{"unit":"m","fps":30,"tracks":[{"path":"f1anim/car_1","matrices":[[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0]]}]}')
    code, so, se = run([cad2sg, "bench", inp, "--animation", bad, "--frames", "2", "--size", "64x48"])
    if code != 2 or "broken.anim.json" not in se or "expected 16 numbers" not in se:
        fail(f"broken animation: exit {code}, stderr {se!r}")
    if len(se.strip().splitlines()) != 1:
        fail(f"expected one error line, got {se!r}")
    print("static scene: 0 nodes updated; broken animation refused with exit 2")


def cmd_follow(cad2sg, inp, out):
    """--path follow: the chase camera keeps the first car (a third of the parts but the ground
    and the two obstacles) in the frustum on every
    frame and not the whole scene; odt and chc++ stay pixel-identical to none; a static scene
    or a track that does not exist is a usage error (64) naming the problem."""
    os.makedirs(out, exist_ok=True)
    extra = ["--path", "follow", "--frames", "6", "--size", "128x96", "--warmup", "0", "--compare-to", "none"]
    for c in ["none", "vfc", "vfc,odt", "vfc,chc++"]:
        extra += ["--cull", c]
    j, _ = bench(cad2sg, inp, os.path.join(out, "follow.json"), extra)
    runs = {r["cull"]: r for r in j["runs"]}
    parts = j["scene"]["parts"]
    car = (parts - 3) // 3
    for f in runs["vfc"]["per_frame"]:
        if not car <= f["parts"] < parts:
            fail(f"follow frame {f['frame']}: vfc drew {f['parts']} of {parts} parts (expected the car, not all)")
    for name in ["vfc,odt", "vfc,chc++"]:
        if runs[name]["diff_pixels"]["max"] != 0:
            fail(f"{name} differs from --cull none on the follow path")
    for args, needle in [(["--path", "follow", "--no-animation"], "no animation to follow"),
                         (["--path", "follow:3"], "track must be 0..2")]:
        cmd = [cad2sg, "bench", inp, "--frames", "2", "--size", "64x48"] + args
        code, so, se = run(cmd)
        if code != 64 or needle not in se:
            fail(f"{' '.join(args)}: exit {code}, stderr {se!r}")
    print(f"follow: the car in view on every frame ({runs['vfc']['parts']['mean']:.0f} of {parts} parts in the "
          f"frustum), odt and chc++ pixel-identical; no animation / bad track refused with 64")


if __name__ == "__main__":
    a = sys.argv[1:]
    if a and a[0] == "gen" and len(a) == 3:
        cmd_gen(a[1], a[2])
    elif a and a[0] == "play" and len(a) >= 7:
        cmd_play(a[1], a[2], a[3], a[4], a[5], a[6:])
    elif a and a[0] == "follow" and len(a) == 4:
        cmd_follow(a[1], a[2], a[3])
    elif a and a[0] == "static" and len(a) == 4:
        cmd_static(a[1], a[2], a[3])
    else:
        fail(__doc__)
