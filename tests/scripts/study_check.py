#!/usr/bin/env python3
"""End-to-end checks of `cad2sg study` (tests/e2e/study.cmake).

  study_check.py structure CAD2SG OUT    quick structure study: files, rows = cells, CSV == JSON,
                                          ratios and medians consistent with the raw repeats
  study_check.py culling CAD2SG OUT      quick culling study: conservative modes draw the same image
  study_check.py tessellation CAD2SG OUT FILE
  study_check.py resume CAD2SG OUT       an interrupted study continues to the same rows
  study_check.py errors CAD2SG OUT       exit 64 on bad arguments, 3 on an unwritable DIR
  study_check.py browser CAD2SG OUT      report.html in headless Chromium: the plots are drawn

Exit 77 = skipped (with the reason)."""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

SCENES = ["sample:gearbox", "synthetic:city:2"]


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def run(cmd, expect=0, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if expect is not None and p.returncode != expect:
        fail(f"{' '.join(cmd)}: exit {p.returncode}, expected {expect}\nstdout: {p.stdout[-3000:]}\n"
             f"stderr: {p.stderr[-3000:]}")
    return p


def have_matplotlib():
    for py in ("/usr/bin/python3", sys.executable):
        if os.path.exists(py) and subprocess.run([py, "-c", "import matplotlib"],
                                                 capture_output=True).returncode == 0:
            return True
    return False


def median(v):
    v = sorted(v)
    n = len(v)
    if n == 0:
        return 0.0
    h = (n - 1) * 0.5
    lo = int(math.floor(h))
    hi = min(lo + 1, n - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def close(a, b, rel=1e-6, what=""):
    if a is None or b is None:
        if a != b:
            fail(f"{what}: {a} != {b}")
        return
    if abs(a - b) > rel * max(abs(a), abs(b), 1e-12):
        fail(f"{what}: {a} != {b}")


def load(out):
    for f in ("results.csv", "results.json", "report.md", "report.html", "study.json"):
        if not os.path.isfile(os.path.join(out, f)):
            fail(f"{out}/{f} missing")
    with open(os.path.join(out, "results.json")) as f:
        res = json.load(f)
    with open(os.path.join(out, "results.csv")) as f:
        rows = list(csv.DictReader(f))
    return res, rows


def check_csv_equals_json(res, csv_rows):
    if len(csv_rows) != len(res["rows"]):
        fail(f"CSV has {len(csv_rows)} rows, JSON {len(res['rows'])}")
    for c, j in zip(csv_rows, res["rows"]):
        if list(c.keys()) != res["columns"]:
            fail(f"CSV columns {list(c.keys())} != JSON columns {res['columns']}")
        for k in res["columns"]:
            v = j.get(k)
            if isinstance(v, bool):
                if c[k] != ("true" if v else "false"):
                    fail(f"column {k}: CSV {c[k]} JSON {v}")
            elif isinstance(v, (int, float)):
                close(float(c[k]), float(v), 1e-8, f"column {k}")
            elif v is None:
                if c[k] != "":
                    fail(f"column {k}: CSV {c[k]!r}, JSON null")
            elif c[k] != str(v):
                fail(f"column {k}: CSV {c[k]!r} JSON {v!r}")


def check_timing(row, repeat, frames):
    reps = row["repeats"]
    if len(reps) != repeat or row["repeats_done"] != repeat:
        fail(f"{row}: {len(reps)} raw repeats, expected {repeat}")
    pooled = []
    for r in reps:
        if len(r["frame_ms"]) != frames:
            fail(f"a repeat holds {len(r['frame_ms'])} frames, expected {frames}")
        pooled += r["frame_ms"]
    close(row["frame_ms_median"], median(pooled), 1e-9, "median of the raw frames")
    close(row["fps"], 1000.0 / row["frame_ms_median"], 1e-9, "fps = 1000 / median")
    if not (row["frame_ms_p5"] <= row["frame_ms_median"] <= row["frame_ms_p95"]):
        fail("p5 <= median <= p95 does not hold")
    meds = [median(r["frame_ms"]) for r in reps]
    close(row["frame_ms_spread"], (max(meds) - min(meds)) / median(meds), 1e-9, "spread")


def cmd_structure(cad2sg, out):
    shutil.rmtree(out, ignore_errors=True)
    p = run([cad2sg, "study", "structure", "--quick", *SCENES, "-o", out, "--cull", "vfc", "--cull", "none"])
    res, rows = load(out)
    structs = ["original", "flat", "octree:2", "octree", "bvh"]
    cells = len(SCENES) * len(structs) * 2 * 1
    if len(res["rows"]) != cells:
        fail(f"{len(res['rows'])} rows, expected {cells} cells")
    check_csv_equals_json(res, rows)
    orig = {(r["scene"], r["cull"], r["path"]): r for r in res["rows"] if r["structure"] == "original"}
    for r in res["rows"]:
        check_timing(r, 2, 4)
        o = orig[(r["scene"], r["cull"], r["path"])]
        close(r["fps_ratio"], r["fps"] / o["fps"], 1e-9, "fps_ratio")
        close(r["frame_ms_ratio"], r["frame_ms_median"] / o["frame_ms_median"], 1e-9, "frame_ms_ratio")
        if r["structure"] == "flat" and r["depth"] != 1:
            fail(f"flat has depth {r['depth']}")
        if r["cull"] == "none":
            # Without culling every node is visited and every part drawn, whatever the structure.
            if r["nodes_visited"] != r["nodes"] or r["parts_drawn"] != r["parts"]:
                fail(f"none: visited {r['nodes_visited']} of {r['nodes']}, drew {r['parts_drawn']} of {r['parts']}")
        if r["parts"] != o["parts"]:
            fail("a structure changed the part count")
    if res["machine"]["cores"] < 1 or "study structure" not in res["command"] or not res["gl"]:
        fail("machine / command / gl missing from results.json")
    md = open(os.path.join(out, "report.md")).read()
    for s in ("## Answer", "The thesis's lesson checked", res["command"], "GL:"):
        if s not in md:
            fail(f"report.md lacks {s!r}")
    if "best structure" not in p.stdout and "best" not in p.stdout:
        fail("no answer table on stdout")
    if have_matplotlib():
        plots = json.load(open(os.path.join(out, "plots", "plots.json")))
        if len(plots) < 3:
            fail(f"{len(plots)} plots")
        for pl in plots:
            for k in ("png", "svg"):
                if os.path.getsize(os.path.join(out, "plots", pl[k])) < 1000:
                    fail(f"plot {pl[k]} is tiny")
        if open(os.path.join(out, "report.html")).read().count("data:image/png;base64,") != len(plots):
            fail("report.html does not embed every plot")
    print(f"structure: {cells} rows checked")


def cmd_culling(cad2sg, out):
    shutil.rmtree(out, ignore_errors=True)
    run([cad2sg, "study", "culling", "--quick", "synthetic:city:2", "-o", out, "--no-plots"])
    res, rows = load(out)
    culls = ["none", "vfc", "vfc,backface", "vfc,contribution:4", "vfc,contribution:64"]
    got = [r["cull"] for r in res["rows"]]
    for c in culls:
        if c not in got:
            fail(f"mode {c} missing from {got}")
    check_csv_equals_json(res, rows)
    ref = {r["path"]: r for r in res["rows"] if r["cull"] == r["reference"]}
    for r in res["rows"]:
        check_timing(r, 2, 4)
        if r["conservative"] and r["diff_pixels_max"] != 0:
            fail(f"conservative {r['cull']} changed {r['diff_pixels_max']} pixels")
        close(r["fps_ratio_to_ref"], r["fps"] / ref[r["path"]]["fps"], 1e-9, "fps_ratio_to_ref")
        pooled = [d for rep in r["repeats"] for d in rep["diff_pixels"]]
        close(r["diff_pixels_mean"], sum(pooled) / len(pooled), 1e-9, "diff mean")
    big = next(r for r in res["rows"] if r["cull"] == "vfc,contribution:64")
    if big["parts_culled_beyond_ref"] <= 0 or big["diff_pixels_max"] <= 0:
        fail("contribution:64 culled nothing on the city at 160x120: the measurement is not working")
    print(f"culling: {len(res['rows'])} rows checked")


def cmd_tessellation(cad2sg, out, step):
    shutil.rmtree(out, ignore_errors=True)
    run([cad2sg, "study", "tessellation", "--quick", step, "-o", out, "--no-plots", "--absolute", "0.05",
         "--relative", "0.01,0.001"])
    res, rows = load(out)
    if len(res["rows"]) != 2 * 3:
        fail(f"{len(res['rows'])} rows, expected 2 meshers x 3 deflections")
    check_csv_equals_json(res, rows)
    for r in res["rows"]:
        check_timing(r, 2, 4)
        if r["triangles"] <= 0 or r["deviation_samples"] <= 0 or r["glb_bytes"] <= 0:
            fail(f"row {r['mesher']} {r['deflection']}: no triangles / deviation / size")
        if r["exceeds_requested"] != (r["deviation_max_m"] > r["requested_m"]):
            fail("flag inconsistent with the figures")
        tess = [rep["tessellate_s"] for rep in r["repeats"]]
        close(r["tessellate_s_median"], median(tess), 1e-9, "tessellation median")
    for m in ("delabella", "watson"):
        rel = {r["linear"]: r for r in res["rows"] if r["mesher"] == m and r["relative"]}
        if not (rel[0.001]["triangles"] > rel[0.01]["triangles"]):
            fail(f"{m}: finer deflection did not give more triangles")
    if not any(r["pareto"] for r in res["rows"]):
        fail("empty Pareto front")
    print(f"tessellation: {len(res['rows'])} rows checked")


def cells(out):
    d = os.path.join(out, "cells")
    return {f: open(os.path.join(d, f), "rb").read() for f in sorted(os.listdir(d)) if f.endswith(".json")}


def cmd_resume(cad2sg, out):
    shutil.rmtree(out, ignore_errors=True)
    args = [cad2sg, "study", "structure", "--quick", "synthetic:city:2", "-o", out, "--no-plots",
            "--structure", "original,flat,octree", "--frames", "3"]
    run(args + ["--stop-after", "3"])
    if os.path.exists(os.path.join(out, "results.csv")):
        fail("an interrupted study wrote results")
    first = cells(out)
    if len(first) != 3:
        fail(f"{len(first)} cells stored after --stop-after 3")
    p = run(args)
    second = cells(out)
    total = 3 * 2 * 2  # structures x culls (the default: vfc and the best occlusion mode, odt) x repeats
    if len(second) != total:
        fail(f"{len(second)} cells after the rerun, expected {total}")
    for k, v in first.items():
        if second.get(k) != v:
            fail(f"cell {k} was measured again")
    csv1 = open(os.path.join(out, "results.csv")).read()
    run(args)  # nothing left to measure: the same rows again
    if open(os.path.join(out, "results.csv")).read() != csv1:
        fail("a rerun of a finished study changed the rows")
    if cells(out) != second:
        fail("a rerun of a finished study measured again")
    res, rows = load(out)
    if len(rows) != 6:
        fail(f"{len(rows)} rows")
    if sorted({r["cull"] for r in res["rows"]}) != ["vfc", "vfc,odt"]:
        fail(f"default culling modes {sorted({r['cull'] for r in res['rows']})}, expected vfc and vfc,odt")
    # Different arguments into the same DIR: a clear error, or a fresh study with --fresh.
    p = run(args[:-2] + ["--frames", "2"], expect=64)
    if "other arguments" not in p.stderr or "--fresh" not in p.stderr:
        fail(f"unclear message: {p.stderr}")
    run(args[:-2] + ["--frames", "2", "--fresh"])
    if len(cells(out)) != total:
        fail("--fresh did not start over")
    print("resume: ok")


def cmd_errors(cad2sg, out):
    os.makedirs(out, exist_ok=True)
    d = os.path.join(out, "e")
    for extra, needle in (
        (["structure", "synthetic:city:2", "--cull", "bogus"], "bogus"),
        (["structure", "synthetic:city:2", "--structure", "depth:0"], "depth"),
        (["structure", "synthetic:city:2", "--frames", "0"], "--frames"),
        (["structure", "synthetic:city:2", "--size", "12"], "--size"),
        (["structure", "synthetic:city:2", "--path", "spiral"], "spiral"),
        (["structure", "sample:nosuch"], "nosuch"),
        (["culling", "synthetic:city:2", "--preset", "bogus"], "preset"),
        (["tessellation", "x.step", "--relative", "2"], "--relative"),
        (["tessellation", "x.step", "--mesh-algo", "foo"], "foo"),
        ([], ""),
    ):
        p = run([cad2sg, "study", *extra, "-o", d, "--quick"] if extra else [cad2sg, "study"], expect=64)
        if needle and needle not in p.stderr:
            fail(f"study {' '.join(extra)}: message lacks {needle!r}: {p.stderr}")
    # Every mode of the thesis preset exists (the frame runner's techniques): it must run.
    p = run([cad2sg, "study", "culling", "--quick", "synthetic:city:2", "-o", d, "--preset", "thesis",
             "--no-plots", "--fresh"], expect=0)
    blocker = os.path.join(out, "a_file")
    open(blocker, "w").write("x")
    p = run([cad2sg, "study", "structure", "--quick", "synthetic:city:2", "-o", os.path.join(blocker, "dir")], expect=3)
    if "a_file" not in p.stderr:
        fail(f"exit 3 without naming the directory: {p.stderr}")
    p = run([cad2sg, "study", "structure", "--help"])
    for s in ("--structure", "--cull", "--repeat", "--quick", "--fresh"):
        if s not in p.stdout:
            fail(f"--help lacks {s}")
    print("errors: ok")


def matplotlib_python():
    for py in ("/usr/bin/python3", sys.executable):
        if os.path.exists(py) and subprocess.run([py, "-c", "import matplotlib"],
                                                 capture_output=True).returncode == 0:
            return py
    return None


COUNT_COLOURED = """
import sys, numpy
from matplotlib import image
a = image.imread(sys.argv[1])[:, :, :3].astype(float)
sat = a.max(axis=2) - a.min(axis=2)
print(int((sat > 60 / 255).sum()), a.shape[0] * a.shape[1])
"""


def saturated_pixels(path):
    """Pixels with a clear colour (matplotlib's tab10 bars and markers); the report's text,
    tables and backgrounds are grey scale. Counted by the interpreter that has matplotlib
    (its PNG reader and numpy)."""
    p = run([matplotlib_python(), "-c", COUNT_COLOURED, path])
    sat, total = p.stdout.split()
    return int(sat), int(total)


def chromium_screenshot(chromium, html, shot):
    prof = tempfile.mkdtemp(prefix="cad2sg-chromium-")
    try:
        run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={prof}",
             "--hide-scrollbars", "--window-size=1100,4000", f"--screenshot={shot}",
             "file://" + os.path.abspath(html)], timeout=120)
    finally:
        shutil.rmtree(prof, ignore_errors=True)
    if not os.path.exists(shot):
        fail(f"chromium wrote no screenshot of {html}")
    return saturated_pixels(shot)


def cmd_browser(cad2sg, out):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("SKIP: chromium is not installed (scripts/setup.sh installs it)")
        sys.exit(77)
    if not matplotlib_python():
        print("SKIP: python3-matplotlib is not installed (scripts/setup.sh installs it)")
        sys.exit(77)
    shutil.rmtree(out, ignore_errors=True)
    d = os.path.join(out, "study")
    args = [cad2sg, "study", "structure", "--quick", "synthetic:city:2", "--structure", "original,flat,octree",
            "--repeat", "1", "-o", d]
    run(args)
    nplots = len(json.load(open(os.path.join(d, "plots", "plots.json"))))
    sat, total = chromium_screenshot(chromium, os.path.join(d, "report.html"), os.path.join(out, "plots.png"))
    # Control: the same study (every cell reused) reported without plots must show no colour,
    # or the check could not tell drawn plots from anything else on the page.
    run(args + ["--no-plots"])
    html = open(os.path.join(d, "report.html")).read()
    if "data:image/png" in html:
        fail("--no-plots still embedded plots")
    sat0, _ = chromium_screenshot(chromium, os.path.join(d, "report.html"), os.path.join(out, "noplots.png"))
    print(f"browser: {nplots} plots; {sat} coloured pixels of {total} in the screenshot, {sat0} without plots")
    if nplots < 3:
        fail(f"{nplots} plots")
    if sat < 0.003 * total:
        fail("the screenshot shows (almost) no plot colours: the plots are not drawn")
    if sat0 * 10 > sat:
        fail("the report without plots is as colourful: the pixel check cannot tell plots apart")


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 64
    what, cad2sg, out = sys.argv[1], sys.argv[2], sys.argv[3]
    {"structure": lambda: cmd_structure(cad2sg, out), "culling": lambda: cmd_culling(cad2sg, out),
     "tessellation": lambda: cmd_tessellation(cad2sg, out, sys.argv[4]), "resume": lambda: cmd_resume(cad2sg, out),
     "errors": lambda: cmd_errors(cad2sg, out), "browser": lambda: cmd_browser(cad2sg, out)}[what]()
    return 0


if __name__ == "__main__":
    sys.exit(main())
