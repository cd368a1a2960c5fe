#!/usr/bin/env python3
"""End-to-end checks of `cad2sg samples` through the real CLI (tests/e2e/samples.cmake).

  counts  CAD2SG NAME SCALE X.step X.json
      what `cad2sg samples NAME --list --json --scale SCALE --seed 1` says as designed
      (parts, unique parts, depth, bounds) against `cad2sg info X.step --json` (parts,
      meshes, max depth, bounds inside the designed box) and the main job's report X.json.
  same    CAD2SG NAME SCALE X.step DIR
      a second CLI run with seed 1 gives the same bytes as X.step (and the same .anim.json
      side file, if any); a run with seed 2 gives another file.
  list    CAD2SG
      `--list` names every sample with its default scale; `--list --json` parses.
  describe CAD2SG NAME SCALE
      `--describe --json` (generate to a temporary file, import) matches the designed counts
      and leaves no temporary behind.
  bad     CAD2SG DIR
      unknown name -> exit 64 naming the known samples; --scale 0 -> 64; an unwritable output
      (missing directory, a directory in the way, a side file that cannot be written) -> 3;
      nothing left behind in any case; --detail 0 / 65 -> 64.
  detail  CAD2SG DIR
      `--detail 3` on gearbox: the same parts, meshes and depth as `--detail 1` (info --json),
      2-4.5x the triangles, the same bytes on a second run.
"""
import filecmp
import json
import os
import shutil
import subprocess
import sys
import tempfile

SAMPLES = ["picker", "boombox", "f1", "f1anim", "city", "bigcity", "hardcases", "gearbox"]


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def run_ok(cmd):
    p = run(cmd)
    if p.returncode != 0:
        fail("%s: exit %d\n%s%s" % (" ".join(cmd), p.returncode, p.stdout, p.stderr))
    return p


def designed(cad2sg, name, scale, seed=1):
    p = run_ok([cad2sg, "samples", name, "--list", "--json", "--scale", scale, "--seed", str(seed)])
    entries = json.loads(p.stdout)
    if len(entries) != 1 or entries[0]["name"] != name:
        fail("--list --json for %s: expected one entry, got %r" % (name, [e.get("name") for e in entries]))
    return entries[0]["designed"]


def inside(inner, outer, tol):
    return all(outer["min"][k] - tol <= inner["min"][k] and inner["max"][k] <= outer["max"][k] + tol
               for k in range(3))


def cmd_counts(cad2sg, name, scale, step, report):
    d = designed(cad2sg, name, scale)
    info = json.loads(run_ok([cad2sg, "info", step, "--json"]).stdout)
    got = {"parts": info["parts"], "unique_parts": info["meshes"], "depth": info["max_depth"] - 1}
    want = {"parts": d["parts"], "unique_parts": d["unique_parts"], "depth": d["depth"]}
    if got != want:
        fail("%s at scale %s: info says %r, designed %r" % (name, scale, got, want))
    diag = sum((d["bounds"]["max"][k] - d["bounds"]["min"][k]) ** 2 for k in range(3)) ** 0.5
    if not inside(info["bounds"], d["bounds"], 1e-6 * max(1.0, diag)):
        fail("%s: imported bounds %r outside the designed %r" % (name, info["bounds"], d["bounds"]))
    with open(report) as f:
        rep = json.load(f)
    if rep.get("parts") != d["parts"] or rep.get("meshes") != d["unique_parts"]:
        fail("%s: the main job's report %s says %r parts, %r meshes; designed %d, %d" % (
            name, report, rep.get("parts"), rep.get("meshes"), d["parts"], d["unique_parts"]))
    print("%s scale %s: %d parts, %d unique, depth %d, as designed" % (name, scale, d["parts"], d["unique_parts"], d["depth"]))


def side_files(step):
    base = os.path.splitext(step)[0]
    return [base + ".anim.json"] if os.path.exists(base + ".anim.json") else []


def cmd_same(cad2sg, name, scale, step, outdir):
    os.makedirs(outdir, exist_ok=True)
    again = os.path.join(outdir, name + "-again.step")
    other = os.path.join(outdir, name + "-seed2.step")
    run_ok([cad2sg, "samples", name, "-o", again, "--scale", scale, "--seed", "1", "--no-progress"])
    if not filecmp.cmp(step, again, shallow=False):
        fail("%s: two CLI runs with seed 1 give different files (%s, %s)" % (name, step, again))
    for a, b in zip(side_files(step), side_files(again)):
        if not filecmp.cmp(a, b, shallow=False):
            fail("%s: two CLI runs with seed 1 give different side files (%s, %s)" % (name, a, b))
    if len(side_files(step)) != len(side_files(again)):
        fail("%s: side files differ between runs" % name)
    run_ok([cad2sg, "samples", name, "-o", other, "--scale", scale, "--seed", "2", "--no-progress"])
    if filecmp.cmp(step, other, shallow=False):
        fail("%s: seed 2 gives the same file as seed 1" % name)
    with open(step, "rb") as f:
        head = f.read(2000)
    if outdir.encode() in head or b"cad2sg-" in head:
        fail("%s: a path leaked into the STEP header" % name)
    print("%s: same bytes for the same seed (%d bytes), another file for another seed" % (name, os.path.getsize(step)))


def cmd_list(cad2sg):
    p = run_ok([cad2sg, "samples", "--list"])
    lines = p.stdout.splitlines()
    if not lines or "default" not in lines[0]:
        fail("--list: no header line:\n" + p.stdout)
    for n in SAMPLES:
        if not any(l.split()[:1] == [n] for l in lines[1:]):
            fail("--list does not list %s:\n%s" % (n, p.stdout))
    entries = json.loads(run_ok([cad2sg, "samples", "--list", "--json"]).stdout)
    if [e["name"] for e in entries] != SAMPLES:
        fail("--list --json names: %r" % [e["name"] for e in entries])
    for e in entries:
        if not 0 < e["default_scale"] <= 1:
            fail("%s: default scale %r" % (e["name"], e["default_scale"]))
        if e["designed"]["scale"] != e["default_scale"] or e["designed"]["parts"] != e["parts_at_default_scale"]:
            fail("%s: designed counts at the default scale disagree: %r" % (e["name"], e))
    thesis = {"picker": 13270, "boombox": 530, "f1": 306, "city": 1900, "bigcity": 30385}
    for e in entries:
        if e["name"] in thesis and e["parts_at_scale_1"] != thesis[e["name"]]:
            fail("%s: %d parts at scale 1, the thesis's model has %d" % (e["name"], e["parts_at_scale_1"], thesis[e["name"]]))
    print("--list: %d samples" % len(entries))


def cmd_describe(cad2sg, name, scale):
    d = designed(cad2sg, name, scale)
    tmp = tempfile.gettempdir()
    before = set(os.listdir(tmp))
    j = json.loads(run_ok([cad2sg, "samples", name, "--scale", scale, "--describe", "--json", "--no-progress"]).stdout)
    for k in ("parts", "unique_parts", "depth"):
        if j[k] != d[k]:
            fail("--describe %s: %s %r, designed %r" % (name, k, j[k], d[k]))
    if j["imported"]["parts"] != d["parts"] or j["triangles"] <= 0:
        fail("--describe %s: imported %r" % (name, j["imported"]))
    # The boombox hides electronics inside a case: seen from outside, every covered pixel has
    # at least the case's front and back (2), and parts inside add more.
    dc = j.get("depth_complexity")
    if not isinstance(dc, (int, float)) or dc <= 2.0:
        fail("--describe %s: depth_complexity %r, expected a measured value above 2" % (name, dc))
    left = [f for f in set(os.listdir(tmp)) - before if f.startswith("cad2sg-describe")]
    if left:
        fail("--describe left temporaries: %r" % left)
    print("--describe %s: %d parts, %d triangles, depth complexity %.2f" % (name, j["parts"], j["triangles"], dc))


def expect_exit(cmd, code, text, where):
    p = run(cmd)
    if p.returncode != code:
        fail("%s: exit %d, expected %d\n%s%s" % (" ".join(cmd), p.returncode, code, p.stdout, p.stderr))
    if text not in p.stderr:
        fail("%s: stderr lacks %r:\n%s" % (" ".join(cmd), text, p.stderr))
    if sorted(os.listdir(where[0])) != sorted(where[1]):
        fail("%s: left %r in %s" % (" ".join(cmd), sorted(set(os.listdir(where[0])) - set(where[1])), where[0]))


def cmd_bad(cad2sg, outdir):
    shutil.rmtree(outdir, ignore_errors=True)
    os.makedirs(os.path.join(outdir, "a_dir"))
    os.makedirs(os.path.join(outdir, "b.anim.json"))  # the side file's name, taken by a directory
    keep = sorted(os.listdir(outdir))
    w = (outdir, keep)
    out = os.path.join(outdir, "x.step")
    expect_exit([cad2sg, "samples", "tractor", "-o", out], 64, "unknown sample 'tractor'", w)
    expect_exit([cad2sg, "samples", "tractor", "-o", out], 64, "picker", w)
    expect_exit([cad2sg, "samples", "f1", "-o", out, "--scale", "0"], 64, "--scale", w)
    expect_exit([cad2sg, "samples", "f1", "-o", out, "--scale", "-2"], 64, "--scale", w)
    expect_exit([cad2sg, "samples", "f1"], 64, "-o", w)
    expect_exit([cad2sg, "samples", "gearbox", "-o", out, "--detail", "0"], 64, "--detail", w)
    expect_exit([cad2sg, "samples", "gearbox", "-o", out, "--detail", "65"], 64, "--detail", w)
    missing = os.path.join(outdir, "no-such-dir", "x.step")
    expect_exit([cad2sg, "samples", "gearbox", "-o", missing, "--no-progress"], 3, missing, w)
    expect_exit([cad2sg, "samples", "gearbox", "-o", os.path.join(outdir, "a_dir"), "--no-progress"], 3,
                "a_dir", w)
    expect_exit([cad2sg, "samples", "f1anim", "--scale", "0.02", "-o", os.path.join(outdir, "b.step"),
                 "--no-progress"], 3, "b.anim.json", w)
    if os.listdir(os.path.join(outdir, "a_dir")) or os.listdir(os.path.join(outdir, "b.anim.json")):
        fail("something was written inside the directories in the way")
    print("bad inputs: exit 64/3, nothing left")


def cmd_detail(cad2sg, outdir):
    shutil.rmtree(outdir, ignore_errors=True)
    os.makedirs(outdir)
    info = {}
    for d in ("1", "3"):
        step = os.path.join(outdir, "gearbox-d%s.step" % d)
        run_ok([cad2sg, "samples", "gearbox", "-o", step, "--detail", d, "--no-progress"])
        info[d] = json.loads(run_ok([cad2sg, "info", step, "--json"]).stdout)
    for k in ("parts", "meshes", "max_depth"):
        if info["1"][k] != info["3"][k]:
            fail("--detail 3 changed %s: %r -> %r" % (k, info["1"][k], info["3"][k]))
    ratio = info["3"]["triangles"] / info["1"]["triangles"]
    if not 2.0 <= ratio <= 4.5:
        fail("--detail 3: %d -> %d triangles (%.2fx), expected 2-4.5x" % (
            info["1"]["triangles"], info["3"]["triangles"], ratio))
    again = os.path.join(outdir, "gearbox-d3-again.step")
    run_ok([cad2sg, "samples", "gearbox", "-o", again, "--detail", "3", "--no-progress"])
    if not filecmp.cmp(again, os.path.join(outdir, "gearbox-d3.step"), shallow=False):
        fail("--detail 3: a second run gave other bytes")
    print("--detail 3: %d -> %d triangles (%.2fx), same parts, same bytes again" % (
        info["1"]["triangles"], info["3"]["triangles"], ratio))


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        sys.exit(2)
    cmd, a = sys.argv[1], sys.argv[2:]
    if cmd == "counts":
        cmd_counts(*a)
    elif cmd == "same":
        cmd_same(*a)
    elif cmd == "list":
        cmd_list(*a)
    elif cmd == "describe":
        cmd_describe(*a)
    elif cmd == "bad":
        cmd_bad(*a)
    elif cmd == "detail":
        cmd_detail(*a)
    else:
        fail("unknown check " + cmd)


if __name__ == "__main__":
    main()
