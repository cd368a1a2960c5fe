#!/usr/bin/env python3
"""End-to-end checks of the STEP/IGES importers through the real cad2sg CLI.

  info    CAD2SG FILE PARTS MESHES [--bounds x0,y0,z0,x1,y1,z1 --tol T] [--note K=V]
          [--count-min K=V] [--max-seconds S] [--brep-skip REASON] [--name-contains TEXT]
      `cad2sg info FILE --json`: exit 0, part (instance) and unique-mesh counts, world bounds
      equal to the file's exact B-rep bounds within the deflection (unless --brep-skip),
      optionally equal to regression values within T metres, notes (what was skipped),
      report counts, a node name containing TEXT (UTF-8).
  convert CAD2SG FILE OUT.glb PARTS MESHES [extra cad2sg args]
      the main job with --json: exit 0, the report's counts, the glb exists; then the glb is
      read back with `cad2sg info` and must give the same part and mesh counts (exit 77 =
      skipped when no glTF importer is built).
  bad     CAD2SG FILE OUT.glb TEXT
      the main job must exit 2 with TEXT and the file's name on stderr, and leave nothing at
      OUT.glb nor any temporary beside it.
"""
import json
import os
import subprocess
import sys
import time


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def run(cmd, env=None):
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    return p, time.time() - t0


def parse_opts(args):
    opts = {"notes": {}, "count_min": {}, "bounds": None, "tol": 1e-4, "max_seconds": None,
            "extra": [], "brep_skip": None, "name_contains": []}
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--bounds":
            opts["bounds"] = [float(v) for v in args[i + 1].split(",")]
            i += 2
        elif a == "--tol":
            opts["tol"] = float(args[i + 1])
            i += 2
        elif a == "--note":
            k, v = args[i + 1].split("=")
            opts["notes"][k] = int(v)
            i += 2
        elif a == "--count-min":
            k, v = args[i + 1].split("=")
            opts["count_min"][k] = int(v)
            i += 2
        elif a == "--brep-skip":
            opts["brep_skip"] = args[i + 1]
            i += 2
        elif a == "--name-contains":
            opts["name_contains"].append(args[i + 1])
            i += 2
        elif a == "--max-seconds":
            opts["max_seconds"] = float(args[i + 1])
            i += 2
        else:
            opts["extra"].append(a)
            i += 1
    return opts


def check_info(cad2sg, path, parts, meshes, opts):
    p, secs = run([cad2sg, "info", path, "--json", "--validate"] + opts["extra"])
    if p.returncode != 0:
        fail(f"info exited {p.returncode}: {p.stderr.strip()[-400:]}")
    try:
        j = json.loads(p.stdout)
    except json.JSONDecodeError as e:
        fail(f"info --json printed something that is not JSON ({e}): {p.stdout[:200]!r}")
    if j.get("parts") != parts:
        fail(f"parts: expected {parts}, got {j.get('parts')}")
    if j.get("meshes") != meshes:
        fail(f"unique meshes: expected {meshes}, got {j.get('meshes')}")
    if j.get("valid") is False:
        fail(f"scene invalid: {j.get('problems')}")
    if opts["bounds"]:
        b = j["bounds"]["min"] + j["bounds"]["max"]
        for got, want in zip(b, opts["bounds"]):
            if abs(got - want) > opts["tol"]:
                fail(f"bounds {b} differ from {opts['bounds']} by more than {opts['tol']} m")
    check_brep_bounds(j, opts)
    if opts["name_contains"]:
        names = converted_node_names(cad2sg, path)
        for want in opts["name_contains"]:
            if not any(want in n for n in names):
                fail(f"no node name contains {want!r}: {names[:8]}")
    skipped = j.get("skipped", {})
    for k, v in opts["notes"].items():
        if skipped.get(k, 0) != v:
            fail(f"note {k}: expected {v}, got {skipped.get(k, 0)} (all: {skipped})")
    counts = j["import"]["counts"]
    for k, v in opts["count_min"].items():
        if counts.get(k, 0) < v:
            fail(f"report count {k}: expected at least {v}, got {counts.get(k, 0)}")
    for name in j.get("names", []):
        if "=>" in name or "\r" in name or "\n" in name:
            fail(f"bad node name {name!r}")
    if opts["max_seconds"] and secs > opts["max_seconds"]:
        fail(f"took {secs:.1f} s, limit {opts['max_seconds']} s")
    print(f"ok {os.path.basename(path)}: {parts} parts, {meshes} meshes, "
          f"{j.get('triangles')} triangles, {secs:.1f} s")


def converted_node_names(cad2sg, path):
    """Node names of the main job's glb (the JSON chunk), as Python str from UTF-8."""
    import struct
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "names.glb")
        p, _ = run([cad2sg, path, "-o", out, "-q"])
        if p.returncode != 0:
            fail(f"main job exited {p.returncode}: {p.stderr.strip()[-400:]}")
        with open(out, "rb") as f:
            data = f.read()
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != 0x4E4F534A:
        fail("glb: first chunk is not JSON")
    try:
        doc = json.loads(data[20:20 + length].decode("utf-8"))
    except UnicodeDecodeError as e:
        fail(f"glb JSON is not UTF-8: {e}")
    return [n.get("name", "") for n in doc.get("nodes", [])]


def check_brep_bounds(j, opts):
    """The mesh's world bounds must equal the exact B-rep bounds (BRepBndLib::AddOptimal on
    the free shapes) within the tessellation deflection: nodes lie on the surfaces, so the
    mesh box is inside the B-rep box and at most one chord sag away from it. The info run
    uses the default deflection, 0.001 of each part's box diagonal (<= the scene's)."""
    if opts["brep_skip"]:
        print(f"(B-rep bounds not compared: {opts['brep_skip']})")
        return
    bb = j.get("brep_bounds")
    if not bb:
        fail("info --json gives no brep_bounds")
    brep = bb["min"] + bb["max"]
    mesh = j["bounds"]["min"] + j["bounds"]["max"]
    diag = sum((brep[k + 3] - brep[k]) ** 2 for k in range(3)) ** 0.5
    tol = 0.001 * diag + 1e-6 * diag + 1e-9
    for k in range(6):
        if abs(mesh[k] - brep[k]) > tol:
            fail(f"mesh bounds {mesh} differ from the B-rep bounds {brep} by more than the "
                 f"deflection ({tol:.3g} m) at coordinate {k}")


def check_convert(cad2sg, path, out, parts, meshes, extra):
    report = out + ".json"
    for f in (out, report):
        if os.path.exists(f):
            os.remove(f)
    p, secs = run([cad2sg, path, "-o", out, "--json", report] + extra)
    if p.returncode != 0:
        fail(f"main job exited {p.returncode}: {p.stderr.strip()[-400:]}")
    if not os.path.isfile(out) or os.path.getsize(out) == 0:
        fail(f"no output at {out}")
    r = json.load(open(report))
    if r.get("instances", r.get("parts")) != parts:
        fail(f"report instances: expected {parts}, got {r.get('instances')}")
    if r.get("meshes") != meshes:
        fail(f"report meshes: expected {meshes}, got {r.get('meshes')}")
    g = r.get("gltf", {})
    if g and g.get("meshes") != meshes:
        fail(f"glTF meshes: expected {meshes} (one per unique part), got {g.get('meshes')}")
    print(f"ok {os.path.basename(path)} -> {os.path.basename(out)} "
          f"({os.path.getsize(out)} bytes, {secs:.1f} s)")
    back, _ = run([cad2sg, "info", out, "--json"])
    if back.returncode != 0:
        if "unknown file format" in back.stderr or "not supported" in back.stderr:
            print("skip read-back: no glTF importer in this build")
            sys.exit(77)
        fail(f"reading the glb back failed: {back.stderr.strip()[-300:]}")
    j = json.loads(back.stdout)
    if j.get("parts") != parts or j.get("meshes") != meshes:
        fail(f"glb read back: {j.get('parts')} parts / {j.get('meshes')} meshes, "
             f"expected {parts} / {meshes}")
    # Lists and strips draw every triangle of the scene (Draco may drop degenerate ones).
    if "--draco" in extra:
        if j.get("triangles", 0) > r.get("triangles", 0) or j.get("triangles", 0) == 0:
            fail(f"glb read back: {j.get('triangles')} triangles, written {r.get('triangles')}")
    elif j.get("triangles") != r.get("triangles"):
        fail(f"glb read back: {j.get('triangles')} triangles, written {r.get('triangles')}")
    if "--strips" in extra and not r.get("indices_per_triangle", 3) < 2.0:
        fail(f"--strips: {r.get('indices_per_triangle')} indices per triangle (lists: 3)")
    print(f"ok read back: {parts} parts, {meshes} meshes, {j.get('triangles')} triangles")


def check_mesher(cad2sg, path, out, min_remeshes):
    """The default mesher (Delabella, Watson again for parts it leaves bare) triangulates at
    least every face that the stock Watson mesher does, at the same deflection."""
    counts = {}
    for algo in ("delabella", "watson"):
        report = f"{out}-{algo}.json"
        # --allow-partial: this test counts the faces each mesher leaves bare itself.
        p, secs = run([cad2sg, path, "-o", f"{out}-{algo}.glb", "--json", report,
                       "--mesh-algo", algo, "--allow-partial"])
        if p.returncode != 0:
            fail(f"--mesh-algo {algo} exited {p.returncode}: {p.stderr.strip()[-300:]}")
        c = json.load(open(report))["import"]["counts"]
        counts[algo] = c
        print(f"{algo}: {c.get('triangulated_faces')}/{c.get('faces')} faces, "
              f"{c.get('watson_remeshes', 0)} Watson remeshes, {secs:.1f} s")
    d, w = counts["delabella"], counts["watson"]
    if d["faces"] != w["faces"]:
        fail(f"face counts differ: {d['faces']} vs {w['faces']}")
    if d["triangulated_faces"] < w["triangulated_faces"]:
        fail(f"default mesher lost faces: {d['triangulated_faces']} triangulated, "
             f"Watson {w['triangulated_faces']}")
    if d.get("watson_remeshes", 0) < min_remeshes:
        fail(f"expected at least {min_remeshes} Watson remeshes, got {d.get('watson_remeshes', 0)}")
    if w.get("watson_remeshes", 0) != 0:
        fail("--mesh-algo watson reported Watson remeshes")
    print("ok no face lost by the default mesher")


def check_deviation(cad2sg, path, out, deflection):
    """At an absolute deflection (model units) the default mesher (Delabella, faces that stray
    more than 1.5x the deflection from the B-rep meshed again with Watson) is never farther
    from the surfaces than the larger of 1.5x the deflection and what the stock Watson mesher
    gives (BRepMesh does not guarantee the deflection: Watson strays 5.8x on trj4_pm2), and no
    less accurate on average (RMS within 20 %). Measured by `--measure-deviation`."""
    dev = {}
    for algo in ("delabella", "watson"):
        report = f"{out}-{algo}.json"
        p, secs = run([cad2sg, path, "-o", f"{out}-{algo}.glb", "--json", report,
                       "--deflection", str(deflection), "--measure-deviation", "--mesh-algo", algo,
                       "--allow-partial"])
        if p.returncode != 0:
            fail(f"--mesh-algo {algo} exited {p.returncode}: {p.stderr.strip()[-300:]}")
        i = json.load(open(report))["import"]
        if "deviation" not in i or i["deviation"]["samples"] <= 0:
            fail(f"{algo}: no deviation measured")
        d = dict(i["deviation"])
        d["deflection_m"] = deflection * i["unit_to_metre"]
        dev[algo] = d
        print(f"{algo}: max {d['max_m']:.4g} m ({d['max_m'] / d['deflection_m']:.2f}x the deflection), "
              f"rms {d['rms_m']:.4g} m over {d['samples']} points, {secs:.1f} s")
    d, w = dev["delabella"], dev["watson"]
    if not 0.0 < d["max_m"] < 100.0 * d["deflection_m"]:
        fail(f"implausible deviation {d['max_m']} m at a deflection of {d['deflection_m']} m")
    limit = 1.01 * max(1.5 * d["deflection_m"], w["max_m"])
    if d["max_m"] > limit:
        fail(f"default mesher strays {d['max_m']:.4g} m, more than {limit:.4g} m")
    if d["rms_m"] > 1.2 * w["rms_m"]:
        fail(f"default mesher RMS {d['rms_m']:.4g} m vs Watson {w['rms_m']:.4g} m")
    print("ok the default mesher is as close to the B-rep as Watson")


def read_glb_triangles(path):
    """The triangles of every primitive of a plain (not Draco, float POSITION) .glb, each as
    three (x, y, z) tuples in its mesh's frame, per glTF mesh index."""
    import struct
    data = open(path, "rb").read()
    jlen = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + jlen])
    bin_start = 20 + jlen + 8
    def accessor(i):
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        base = bin_start + v.get("byteOffset", 0) + a.get("byteOffset", 0)
        fmt, size = {5126: ("f", 4), 5125: ("I", 4), 5123: ("H", 2)}[a["componentType"]]
        n = {"SCALAR": 1, "VEC3": 3}[a["type"]]
        stride = v.get("byteStride", size * n)
        return [struct.unpack_from("<" + fmt * n, data, base + k * stride) for k in range(a["count"])]
    meshes = []
    for m in doc["meshes"]:
        tris = []
        for p in m["primitives"]:
            pos = accessor(p["attributes"]["POSITION"])
            idx = [i[0] for i in accessor(p["indices"])]
            for t in range(0, len(idx) - 2, 3):
                tris.append((pos[idx[t]], pos[idx[t + 1]], pos[idx[t + 2]]))
        meshes.append(tris)
    return meshes


def check_sphere_deviation(cad2sg, path, out, radius_m, deflection):
    """`--measure-deviation` against geometry: on a sphere of known radius the distance of a
    chord point m from the surface is R - |m - c|. The reported maximum must equal the
    maximum of that over the centroids and edge midpoints of the glb's triangles."""
    report = out + ".json"
    p, _ = run([cad2sg, path, "-o", out, "--json", report, "--deflection", str(deflection),
                "--measure-deviation", "--mesh-algo", "watson"])
    if p.returncode != 0:
        fail(f"main job exited {p.returncode}: {p.stderr.strip()[-300:]}")
    reported = json.load(open(report))["import"]["deviation"]["max_m"]
    (tris,) = read_glb_triangles(out)
    pts = sorted(set(v for t in tris for v in t))
    # The centre: least squares on |v - c| = R (Gauss-Newton from the box centre).
    c = [0.5 * (min(q[k] for q in pts) + max(q[k] for q in pts)) for k in range(3)]
    for _ in range(20):
        jtj = [[0.0] * 3 for _ in range(3)]
        jtr = [0.0] * 3
        for q in pts:
            d = [q[k] - c[k] for k in range(3)]
            n = sum(x * x for x in d) ** 0.5
            g = [-x / n for x in d]  # d|v - c| / dc
            r = n - radius_m
            for i in range(3):
                jtr[i] += g[i] * r
                for j in range(3):
                    jtj[i][j] += g[i] * g[j]
        # solve jtj * dx = -jtr (3x3, Cramer)
        def det(m):
            return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                    - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
        D = det(jtj)
        dx = []
        for i in range(3):
            m = [row[:] for row in jtj]
            for k in range(3):
                m[k][i] = -jtr[k]
            dx.append(det(m) / D)
        c = [c[k] + dx[k] for k in range(3)]
    def dev(q):
        return radius_m - sum((q[k] - c[k]) ** 2 for k in range(3)) ** 0.5
    worst = 0.0
    for a, b, d in tris:
        mid = lambda u, v: [(u[k] + v[k]) / 2 for k in range(3)]
        cen = [(a[k] + b[k] + d[k]) / 3 for k in range(3)]
        worst = max(worst, dev(cen), dev(mid(a, b)), dev(mid(b, d)), dev(mid(d, a)))
    print(f"reported max {reported:.6g} m, from the glb's triangles {worst:.6g} m")
    if abs(reported - worst) > 0.02 * worst + 1e-9:
        fail(f"reported deviation {reported} m, the triangles give {worst} m")
    print("ok measured deviation matches the sphere")


def check_batch(cad2sg, corpus, out_dir):
    """Several files in one call (the isolated batch, cli/batch.h): each converted into the -o
    directory, a bad one reported (exit 6, some files failed) without stopping the others, the JSON report listing every file;
    -o naming a file, or two inputs with one output name, are usage errors (exit 64)."""
    import shutil
    shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir)
    bad = os.path.join(out_dir, "cut.stp")
    src = open(os.path.join(corpus, "step", "as1-oc-214-mat.stp"), "rb").read()
    open(bad, "wb").write(src[: len(src) // 2])
    good = [os.path.join(corpus, "step", "as1-oc-214-mat.stp"), os.path.join(corpus, "iges", "bearing.iges")]
    dest = os.path.join(out_dir, "glb")
    report = os.path.join(out_dir, "batch.json")
    p, secs = run([cad2sg, good[0], bad, good[1], "-o", dest, "--json", report])
    if p.returncode != 6:
        fail(f"expected exit 6 (one bad file), got {p.returncode}: {p.stderr.strip()[-300:]}")
    if "cut.stp" not in p.stderr:
        fail(f"the bad file is not named on stderr: {p.stderr.strip()[-300:]}")
    written = sorted(f for f in os.listdir(dest) if f != ".cad2sg-batch")  # the resume journal
    if written != ["as1-oc-214-mat.glb", "bearing.glb"]:
        fail(f"expected the two good files' glb and nothing else, got {written}")
    r = json.load(open(report))
    if r["converted"] != 2 or r["failed"] != 1 or len(r["files"]) != 3:
        fail(f"report: {r['converted']} converted, {r['failed']} failed, {len(r['files'])} entries")
    if "error" not in r["files"][1] or "cut.stp" not in r["files"][1]["error"]:
        fail(f"report entry of the bad file: {r['files'][1]}")
    if r["files"][0].get("parts") != 18 or r["files"][2].get("parts") != 1:
        fail("report entries of the good files lack their counts")
    print(f"ok batch: 2 of 3 converted, the bad one reported ({secs:.1f} s)")
    # Two at once (the default, --jobs 2) and one after the other give the same files, the
    # same report order and the same lines.
    dest1 = os.path.join(out_dir, "glb1")
    report1 = os.path.join(out_dir, "batch1.json")
    p1, secs1 = run([cad2sg, good[0], bad, good[1], "-o", dest1, "--json", report1, "--jobs", "1"])
    if p1.returncode != 6:
        fail(f"--jobs 1: expected exit 6, got {p1.returncode}")
    for name in written:
        if open(os.path.join(dest, name), "rb").read() != open(os.path.join(dest1, name), "rb").read():
            fail(f"{name}: --jobs 2 and --jobs 1 wrote different bytes")
    r1 = json.load(open(report1))
    if [f["input"] for f in r1["files"]] != [f["input"] for f in r["files"]]:
        fail("--jobs 1 and --jobs 2 list the files in different orders")
    if [f.get("status") for f in r1["files"]] != [f.get("status") for f in r["files"]]:
        fail("--jobs 1 and --jobs 2 give the files different statuses")
    # One line per file as it finishes: with one worker, in input order.
    order = [l for l in p1.stdout.splitlines() if l.startswith("[")]
    if [l.split("] ")[1].split(" ")[0] for l in order] != [good[0], bad, good[1]]:
        fail(f"files not reported in order: {order}")
    print(f"ok batch --jobs 1 = --jobs 2: same bytes, order and lines ({secs1:.1f} s one at a time)")
    for args, what in (([good[0], good[1], "-o", report], "-o naming a file"),
                       ([good[0], good[0], "-o", os.path.join(out_dir, "twice")], "two inputs, one output")):
        p, _ = run([cad2sg] + args)
        if p.returncode != 64:
            fail(f"{what}: expected exit 64, got {p.returncode}")
        if os.path.exists(os.path.join(out_dir, "twice")):
            fail(f"{what}: something was written")
        print(f"ok {what}: exit 64, {p.stderr.strip().splitlines()[-1]}")


def check_bad(cad2sg, path, out, text):
    if os.path.exists(out):
        os.remove(out)
    env = dict(os.environ)
    env.setdefault("CAD2SG_TESSELLATION_TIMEOUT", "5")
    p, secs = run([cad2sg, path, "-o", out], env=env)
    if p.returncode != 2:
        fail(f"expected exit 2, got {p.returncode}; stderr: {p.stderr.strip()[-300:]}")
    err = p.stderr
    if text not in err:
        fail(f"expected {text!r} on stderr, got: {err.strip()[-400:]}")
    if os.path.basename(path) not in err:
        fail(f"the message does not name the file: {err.strip()[-300:]}")
    if len([l for l in err.splitlines() if l.strip()]) > 5:
        fail(f"expected one clear line, got:\n{err}")
    if os.path.exists(out):
        fail(f"output {out} was left behind")
    d = os.path.dirname(out) or "."
    base = os.path.basename(out)
    left = [f for f in os.listdir(d) if f.startswith(base) and f != base]
    if left:
        fail(f"temporaries left behind: {left}")
    print(f"ok {os.path.basename(path)}: exit 2, {text!r}, nothing written ({secs:.1f} s)")


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        sys.exit(2)
    mode, cad2sg, path = sys.argv[1], sys.argv[2], sys.argv[3]
    if mode == "info":
        check_info(cad2sg, path, int(sys.argv[4]), int(sys.argv[5]), parse_opts(sys.argv[6:]))
    elif mode == "convert":
        check_convert(cad2sg, path, sys.argv[4], int(sys.argv[5]), int(sys.argv[6]), sys.argv[7:])
    elif mode == "batch":
        # path = the corpus directory
        check_batch(cad2sg, path, sys.argv[4])
    elif mode == "sphere-deviation":
        check_sphere_deviation(cad2sg, path, sys.argv[4], float(sys.argv[5]), float(sys.argv[6]))
    elif mode == "deviation":
        check_deviation(cad2sg, path, sys.argv[4], float(sys.argv[5]))
    elif mode == "mesher":
        check_mesher(cad2sg, path, sys.argv[4], int(sys.argv[5]))
    elif mode == "bad":
        check_bad(cad2sg, path, sys.argv[4], sys.argv[5])
    elif mode == "make-bad":
        # path = output directory: generated bad inputs.
        os.makedirs(path, exist_ok=True)
        src = open(os.path.join(cad2sg, "step", "as1-oc-214-mat.stp"), "rb").read()
        open(os.path.join(path, "truncated.stp"), "wb").write(src[: len(src) // 2])
        open(os.path.join(path, "garbage.stp"), "wb").write(bytes((i * 7919 + 13) & 0xFF
                                                                  for i in range(20000)))
        open(os.path.join(path, "nogeometry.stp"), "w").write(
            "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\n"
            "FILE_NAME('x','2024-01-01',(''),(''),'','','');\n"
            "FILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n"
            "#1=CARTESIAN_POINT('',(0.,0.,0.));\nENDSEC;\nEND-ISO-10303-21;\n")
        # A scope (Part 21's &SCOPE ... ENDSCOPE): OpenCASCADE 7.6's parser aborts on it.
        open(os.path.join(path, "scope.stp"), "w").write(
            "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\n"
            "FILE_NAME('x','2024-01-01',(''),(''),'','','');\n"
            "FILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n"
            "#1=&SCOPE\n#2=CARTESIAN_POINT('',(0.,0.,0.));\nENDSCOPE\n"
            "CARTESIAN_POINT('',(1.,0.,0.));\nENDSEC;\nEND-ISO-10303-21;\n")
        ig = open(os.path.join(cad2sg, "iges", "BIGES.igs"), "rb").read()
        open(os.path.join(path, "truncated.igs"), "wb").write(ig[: len(ig) // 2])
        print("ok made bad inputs in " + path)
    else:
        fail("unknown mode " + mode)


if __name__ == "__main__":
    main()
