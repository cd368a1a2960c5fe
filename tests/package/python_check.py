#!/usr/bin/env python3
"""The Python module against the CLI (tests/e2e/package.cmake runs it with the interpreter the
module was built for and PYTHONPATH at build/python):

  python_check.py CAD2SG_EXE CORPUS_STEP WORK

* a corpus STEP file and the bundled sample: Scene.stats() equals `cad2sg info --json` key for
  key and value for value (timings aside); names, kinds, parents, depths, per-level counts and
  bounds agree with it;
* bad input raises cad2sg.InputError (a ValueError) with the message the CLI prints; an unknown
  format UnsupportedFormatError; a bad structure UsageError; an unwritable output OutputError;
* restructure + write_gltf round-trips: the written glb reads back with the same parts and
  triangles, in the new hierarchy, and `cad2sg info` agrees;
* the GIL is released during an import: another Python thread runs meanwhile;
* with the render module, Scene.bench() gives the parts and triangles per frame that
  `cad2sg bench --json` gives for the same path, frames, size and culling.
Exit 0 when every check holds; each failed check prints one line.
"""
import json
import os
import shutil
import subprocess
import sys
import threading
import time

import cad2sg

failures = []
TIMING_KEYS = {"read_seconds", "tessellate_seconds", "stage_seconds"}


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)
    return cond


def cli(exe, *args):
    r = subprocess.run([exe, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return r


def cli_json(exe, *args):
    r = cli(exe, *args)
    if r.returncode != 0:
        raise SystemExit(f"cad2sg {' '.join(args)} failed: {r.stderr}")
    return json.loads(r.stdout)


def without_timings(d):
    d = dict(d)
    d["import"] = {k: v for k, v in d["import"].items() if k not in TIMING_KEYS}
    return d


def compare_with_info(exe, path, label):
    expected = cli_json(exe, "info", path, "--json")
    t0 = time.perf_counter()
    s = cad2sg.import_file(path)
    dt = time.perf_counter() - t0
    got = s.stats()
    print(f"{label}: {s!r} ({dt:.2f} s)")
    check(set(got) == set(expected), f"{label}: stats() keys {sorted(set(got) ^ set(expected))} differ")
    check(set(got["import"]) == set(expected["import"]), f"{label}: import keys differ")
    a, b = without_timings(got), without_timings(expected)
    for k in sorted(set(a) | set(b)):
        check(a.get(k) == b.get(k), f"{label}: stats()[{k!r}] {a.get(k)!r:.200} != info's {b.get(k)!r:.200}")
    check(expected["parts"] > 0, f"{label}: has parts")

    # Node arrays agree with the figures and with each other.
    n = expected["nodes"]
    check(len(s) == n and len(s.names) == n and len(s.kinds) == n and len(s.parents) == n,
          f"{label}: {n} nodes in every array")
    check(s.kinds.count("geometry") == expected["parts"], f"{label}: geometry nodes == parts")
    check(s.kinds.count("group") == expected["groups"], f"{label}: group nodes == groups")
    check(s.parents[0] == -1 and all(0 <= p < i for i, p in enumerate(s.parents) if i > 0),
          f"{label}: pre-order parents")
    depths = s.depths
    levels = [0] * (max(depths) + 1)
    for d in depths:
        levels[d] += 1
    check(levels == expected["nodes_per_level"] == s.nodes_per_level,
          f"{label}: per-level counts from depths {levels[:8]} == info's {expected['nodes_per_level'][:8]}")
    check(max(depths) == expected["max_depth"], f"{label}: max depth")
    bmin, bmax = s.bounds
    check([list(bmin), list(bmax)] == [expected["bounds"]["min"], expected["bounds"]["max"]],
          f"{label}: bounds {s.bounds} == info's {expected['bounds']}")
    root = s.node(0)
    check(root["parent"] == -1 and root["subtree_size"] == n and root["children"] == s.children(0),
          f"{label}: node(0) is the root of all {n} nodes")
    first_part = s.kinds.index("geometry")
    node = s.node(first_part)
    check(node["name"] == s.names[first_part] and node["mesh"] >= 0 and node["triangles"] > 0,
          f"{label}: node({first_part}) is a part with a mesh: {node['name']!r}")
    check(s.node(-1)["id"] == n - 1, f"{label}: node(-1) is the last node")
    try:
        s.node(n)
        check(False, f"{label}: node({n}) raises IndexError")
    except IndexError:
        pass
    check(s.validate() == [] and s.stats(validate=True)["valid"] is True, f"{label}: valid")
    return s, expected


def expect_error(cls, fn, message, label):
    try:
        fn()
    except cls as e:
        check(str(e) == message, f"{label}: message {str(e)!r} == {message!r}")
        return e
    except Exception as e:  # noqa: BLE001 - report the wrong class
        check(False, f"{label}: raised {type(e).__name__}({e}) instead of {cls.__name__}")
        return None
    check(False, f"{label}: no exception")
    return None


def cli_error_line(exe, *args):
    """The message of the CLI's one error line on stderr ("error: MESSAGE")."""
    r = cli(exe, *args)
    lines = [l for l in r.stderr.splitlines() if l.startswith("error: ")]
    return r.returncode, lines[-1][len("error: "):] if lines else None


def main():
    exe, corpus_step, work = (os.path.abspath(a) for a in sys.argv[1:4])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    os.chdir(work)  # an output written to the working folder by mistake shows up here

    # 1. A corpus file and the bundled sample, against `cad2sg info --json`.
    s, expected = compare_with_info(exe, corpus_step, "corpus")
    sample = str(cad2sg.data_file("samples/gearbox.step"))
    check(os.path.isfile(sample), f"bundled sample found in the data folder: {sample}")
    compare_with_info(exe, sample, "sample")

    # 2. Errors: classes and the CLI's messages.
    check(issubclass(cad2sg.InputError, ValueError) and issubclass(cad2sg.InputError, cad2sg.Error)
          and issubclass(cad2sg.UnsupportedFormatError, cad2sg.InputError)
          and issubclass(cad2sg.OutputError, OSError) and issubclass(cad2sg.UsageError, ValueError),
          "exception hierarchy")
    bad = os.path.join(work, "broken.step")
    with open(bad, "w") as f:
        f.write("ISO-10303-21;\nHEADER;\nFILE_NAME('x');\nENDSEC;\nDATA;\n#1=CARTESIAN_POINT(,;\n")
    code, msg = cli_error_line(exe, "info", bad)
    check(code == 2 and msg and bad in msg, f"the CLI rejects {bad} with exit 2: {msg!r}")
    if msg:
        expect_error(cad2sg.InputError, lambda: cad2sg.import_file(bad), msg, "broken STEP")
    missing = os.path.join(work, "missing.step")
    code, msg = cli_error_line(exe, "info", missing)
    if check(code == 2 and msg, f"the CLI rejects a missing file: {msg!r}"):
        e = expect_error(cad2sg.InputError, lambda: cad2sg.import_file(missing), msg, "missing file")
        check(isinstance(e, ValueError), "InputError is caught as ValueError")
    unknown = os.path.join(work, "notes.xyz")
    with open(unknown, "w") as f:
        f.write("just some text\n")
    code, msg = cli_error_line(exe, "info", unknown)
    if check(code == 2 and msg, f"the CLI rejects an unknown format: {msg!r}"):
        expect_error(cad2sg.UnsupportedFormatError, lambda: cad2sg.import_file(unknown), msg, "unknown format")
    code, msg = cli_error_line(exe, "convert", corpus_step, "-o", os.path.join(work, "x.glb"),
                               "--structure", "octree:zero")
    if check(code == 64 and msg, f"the CLI rejects a bad structure: {msg!r}"):
        expect_error(cad2sg.UsageError, lambda: s.restructure("octree:zero"), msg, "bad structure")
    try:
        s.write_gltf(os.path.join(work, "no-such-dir", "x.glb"))
        check(False, "writing into a missing folder raises OutputError")
    except cad2sg.OutputError as e:
        check("no-such-dir" in str(e), f"OutputError names the path: {e}")
    check(not os.path.exists(os.path.join(work, "no-such-dir")), "nothing left behind")
    try:
        cad2sg.import_file(corpus_step, deflection=-1.0)
        check(False, "a negative deflection raises UsageError")
    except cad2sg.UsageError:
        pass
    try:
        cad2sg.import_file(corpus_step, no_such_option=1)
        check(False, "an unknown import option raises TypeError")
    except TypeError:
        pass

    # 3. Restructure + write round-trips.
    oc = s.restructure("octree:3")
    h = oc.hierarchy()
    check(h["parts"] == expected["parts"] and h["depth"] <= 4 and h["build_seconds"] >= 0,
          f"octree:3 keeps {expected['parts']} parts within 4 levels: {h}")
    glb = os.path.join(work, "octree.glb")
    w = oc.write_gltf(glb)
    check(os.path.getsize(glb) == w["bytes"] and w["triangles"] == expected["unique_triangles"],
          f"write_gltf report: {w['bytes']} bytes, {w['triangles']} triangles")
    back = cad2sg.import_file(glb)
    bs = back.stats()
    info_back = cli_json(exe, "info", glb, "--json")
    check(bs["parts"] == expected["parts"] and bs["triangles"] == expected["triangles"],
          f"glb reads back with {bs['parts']} parts, {bs['triangles']} triangles")
    check(without_timings(bs) == without_timings(info_back), "read-back stats() == cad2sg info on the glb")
    check(sorted(n for n, k in zip(back.names, back.kinds) if k == "geometry")
          == sorted(n for n, k in zip(s.names, s.kinds) if k == "geometry"),
          "the same part names after the round trip")
    check(back.hierarchy()["depth"] == h["depth"] + 1 or back.hierarchy()["depth"] == h["depth"],
          f"the written hierarchy is the octree's (depth {back.hierarchy()['depth']} vs {h['depth']})")
    flat = s.restructure("flat")
    check(flat.hierarchy()["depth"] == 1 and flat.stats()["parts"] == expected["parts"], "flat: depth 1")

    # 4. The GIL is released during an import: this thread counts while another imports.
    ticks = 0
    done = threading.Event()
    holder = {}

    def work_thread():
        t0 = time.perf_counter()
        holder["scene"] = cad2sg.import_file(corpus_step, brep_bounds=True)
        holder["seconds"] = time.perf_counter() - t0
        done.set()

    t = threading.Thread(target=work_thread)
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    print(f"GIL: {ticks} ticks during a {holder['seconds']:.2f} s import")
    check(holder["seconds"] < 0.05 or ticks >= 10, f"another thread ran during the import ({ticks} ticks)")

    # 5. The benchmark against `cad2sg bench --json`.
    if cad2sg.has_render:
        args = dict(path="orbit", frames=4, culls=["none", "vfc"], width=128, height=96)
        try:
            r = s.bench(**args)
        except cad2sg.RenderError as e:
            check(False, f"bench: {e}")
            r = None
        if r:
            ref = cli_json(exe, "bench", corpus_step, "--path", "orbit", "--frames", "4", "--cull", "none",
                           "--cull", "vfc", "--size", "128x96", "--json", "-")
            check([run["cull"] for run in r["runs"]] == [run["cull"] for run in ref["runs"]], "bench runs")
            for mine, theirs in zip(r["runs"], ref["runs"]):
                per = lambda run, k: [f[k] for f in run["per_frame"]]  # noqa: E731
                check(per(mine, "parts") == per(theirs, "parts") and per(mine, "triangles") == per(theirs, "triangles"),
                      f"bench {mine['cull']}: parts/triangles per frame equal the CLI's")
                check(mine["frame_ms"]["count"] == 4 and mine["frame_ms"]["mean"] > 0, f"bench {mine['cull']}: timed")
            check(r["runs"][0]["parts"]["mean"] == expected["parts"], "no culling draws every part")
            check(not os.path.exists("none") and not os.path.exists("vfc"), "no images written unasked")
            print(f"bench: {[(x['cull'], round(x['mean_fps'], 1)) for x in r['runs']]}")

    if failures:
        print(f"{len(failures)} check(s) failed")
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
