#!/usr/bin/env python3
"""End-to-end renderer checks on generated samples (tests/e2e/render_samples.cmake).

render_samples_check.py gen CAD2SG NAME SCALE OUT.step
    generates a sample (the fixture of the other checks)
render_samples_check.py bench CAD2SG FILE OUTDIR PATH FRAMES SIZE
    bench with --cull none, vfc, vfc,backface and --compare-to none: both conservative
    pipelines differ from no culling in 0 pixels on every frame; something is drawn
render_samples_check.py depth CAD2SG FILE OUTDIR MIN_DEPTH
render_samples_check.py occlusion CAD2SG FILE OUTDIR PATH FRAMES SIZE [yes|no]
    the occlusion techniques are pixel-identical to --cull none and miss nothing the oracle
    sees (yes: some box must be found occluded)
    `cad2sg depth` reports a depth complexity above MIN_DEPTH, a consistent JSON report, and
    --views 0 is a usage error (exit 64)
"""
import json
import os
import subprocess
import sys


def run(cmd, timeout=240):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def cmd_gen(cad2sg, name, scale, out):
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    code, so, se = run([cad2sg, "samples", name, "-o", out, "--scale", scale])
    if code != 0 or not os.path.exists(out):
        fail(f"samples {name} exited {code}: {se}{so}")
    print(se.strip())


def cmd_bench(cad2sg, inp, out, path, frames, size):
    os.makedirs(out, exist_ok=True)
    rep = os.path.join(out, f"bench_{path}.json")
    code, so, se = run([cad2sg, "bench", inp, "--up", "z", "--path", path, "--frames", frames, "--size", size,
                        "--cull", "none", "--cull", "vfc", "--cull", "vfc,backface",
                        "--compare-to", "none", "--json", rep])
    if code != 0:
        fail(f"bench exited {code}: {se}{so}")
    with open(rep) as f:
        j = json.load(f)
    runs = {r["cull"]: r for r in j["runs"]}
    if set(runs) != {"none", "vfc", "vfc,backface"}:
        fail(f"unexpected runs {list(runs)}")
    for name in ("vfc", "vfc,backface"):
        r = runs[name]
        if not r["conservative"]:
            fail(f"{name} should be conservative")
        d = r.get("diff_pixels")
        if d is None or d["max"] != 0 or d["frames_with_diff"] != 0:
            fail(f"{name} differs from --cull none: {d}")
        if len(r["per_frame"]) != int(frames):
            fail(f"{name}: {len(r['per_frame'])} frames, expected {frames}")
    if runs["none"]["parts"]["max"] <= 0 or runs["none"]["triangles"]["max"] <= 0:
        fail("nothing drawn without culling")
    if runs["vfc,backface"]["parts"]["mean"] > runs["none"]["parts"]["mean"]:
        fail("culling drew more parts than no culling")
    print(so)


OCCLUSION_CULLS = ["vfc,oq", "vfc,backface,oqany", "vfc,stencil", "vfc,zread", "vfc,odt", "vfc,oracle"]


def cmd_occlusion(cad2sg, inp, out, path, frames, size, need_occlusion="yes"):
    """Every conservative occlusion technique is pixel-identical to --cull none (tie pixels
    apart) and misses no part the oracle calls visible, along a path; with need_occlusion
    "yes", some test answered occluded."""
    up = "z"
    os.makedirs(out, exist_ok=True)
    rep = os.path.join(out, f"occlusion_{path}.json")
    args = [cad2sg, "bench", inp, "--up", up, "--path", path, "--frames", frames, "--size", size, "--warmup", "0",
            "--compare-to", "none", "--json", rep]
    for c in OCCLUSION_CULLS:
        args += ["--cull", c]
    code, so, se = run(args)
    if code != 0:
        fail(f"bench exited {code}: {se}{so}")
    with open(rep) as f:
        j = json.load(f)
    occluded = 0
    for r in j["runs"]:
        if not r["conservative"]:
            fail(f"{r['cull']} should be conservative")
        d = r.get("diff_pixels")
        if d is None or d["max"] != 0:
            fail(f"{r['cull']} differs from --cull none: {d}")
        o = r.get("oracle")
        if o is None or o["max_missed"] != 0:
            fail(f"{r['cull']} missed parts the oracle calls visible: {o}")
        if len(r["per_frame"]) != int(frames):
            fail(f"{r['cull']}: {len(r['per_frame'])} frames, expected {frames}")
        occluded += r["queries_occluded"]["mean"]
    if need_occlusion == "yes" and occluded <= 0:
        fail("no occlusion test ever answered occluded")
    print(so)


def cmd_depth(cad2sg, inp, out, min_depth):
    os.makedirs(out, exist_ok=True)
    rep = os.path.join(out, "depth.json")
    code, so, se = run([cad2sg, "depth", inp, "--up", "z", "--views", "4", "--size", "160x120", "--json", rep])
    if code != 0:
        fail(f"depth exited {code}: {se}{so}")
    if "depth complexity" not in so:
        fail(f"no summary line on stdout: {so}")
    with open(rep) as f:
        j = json.load(f)
    for key in ("size", "gl", "mean_covered", "mean_all", "max", "coverage", "views", "scene", "file"):
        if key not in j:
            fail(f"report lacks '{key}'")
    if len(j["views"]) != 4:
        fail(f"expected 4 views, got {len(j['views'])}")
    if not j["mean_covered"] > float(min_depth):
        fail(f"depth complexity {j['mean_covered']} is not above {min_depth}")
    if not (0 < j["mean_all"] <= j["mean_covered"] <= j["max"]):
        fail(f"inconsistent figures: {j['mean_all']} {j['mean_covered']} {j['max']}")
    for v in j["views"]:
        if not (0 < v["coverage"] <= 1 and v["triangles"] > 0):
            fail(f"bad view {v}")
    code, so2, se2 = run([cad2sg, "depth", inp, "--views", "0"])
    if code != 64:
        fail(f"--views 0 should exit 64, got {code}: {se2}")
    print(so)


def main():
    a = sys.argv[1:]
    if len(a) == 5 and a[0] == "gen":
        cmd_gen(*a[1:])
    elif len(a) == 7 and a[0] == "bench":
        cmd_bench(*a[1:])
    elif len(a) == 5 and a[0] == "depth":
        cmd_depth(*a[1:])
    elif len(a) in (7, 8) and a[0] == "occlusion":
        cmd_occlusion(*a[1:])
    else:
        print(__doc__)
        sys.exit(2)


if __name__ == "__main__":
    main()
