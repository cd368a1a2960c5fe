#!/usr/bin/env python3
"""End-to-end check of STEP AP242 tessellated files (read by cad2sg's own reader, not by
OpenCASCADE) through the real CLI.

  ap242_check.py CAD2SG FILE PARTS MESHES TRIANGLES [--bounds x0,y0,z0,x1,y1,z1 --tol T]
                 [--count K=V] [--note K=V] [--materials N] [--max-seconds S]

`cad2sg info FILE --json --validate`: exit 0, a valid scene, the part (instance), unique-mesh
and triangle counts, world bounds within T metres, exact report counts and notes, colours.
"""
import json
import subprocess
import sys
import time


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def main():
    if len(sys.argv) < 6:
        print(__doc__)
        sys.exit(2)
    cad2sg, path = sys.argv[1], sys.argv[2]
    parts, meshes, triangles = (int(v) for v in sys.argv[3:6])
    bounds, tol, counts, notes, max_seconds, materials = None, 1e-6, {}, {}, None, None
    args = sys.argv[6:]
    i = 0
    while i < len(args):
        a, v = args[i], args[i + 1] if i + 1 < len(args) else None
        if v is None:
            fail(f"option {a} needs a value")
        if a == "--bounds":
            bounds = [float(x) for x in v.split(",")]
        elif a == "--tol":
            tol = float(v)
        elif a == "--count":
            k, n = v.split("=")
            counts[k] = int(n)
        elif a == "--note":
            k, n = v.split("=")
            notes[k] = int(n)
        elif a == "--materials":
            materials = int(v)
        elif a == "--max-seconds":
            max_seconds = float(v)
        else:
            fail(f"unknown option {a}")
        i += 2
    t0 = time.time()
    p = subprocess.run([cad2sg, "info", path, "--json", "--validate"], capture_output=True,
                       text=True, timeout=300)
    secs = time.time() - t0
    if p.returncode != 0:
        fail(f"info exited {p.returncode}: {p.stderr.strip()[-400:]}")
    try:
        j = json.loads(p.stdout)
    except json.JSONDecodeError as e:
        fail(f"info --json printed something that is not JSON ({e}): {p.stdout[:200]!r}")
    if j.get("valid") is False:
        fail(f"scene invalid: {j.get('problems')}")
    for key, want in (("parts", parts), ("meshes", meshes), ("triangles", triangles)):
        if j.get(key) != want:
            fail(f"{key}: expected {want}, got {j.get(key)}")
    if materials is not None and j.get("materials") != materials:
        fail(f"materials: expected {materials}, got {j.get('materials')}")
    if bounds:
        got = j["bounds"]["min"] + j["bounds"]["max"]
        for g, w in zip(got, bounds):
            if abs(g - w) > tol:
                fail(f"bounds {got} differ from {bounds} by more than {tol} m")
    rc = j["import"]["counts"]
    for k, v in counts.items():
        if rc.get(k) != v:
            fail(f"report count {k}: expected {v}, got {rc.get(k)}")
    skipped = j.get("skipped", {})
    for k, v in notes.items():
        if skipped.get(k, 0) != v:
            fail(f"note {k}: expected {v}, got {skipped.get(k, 0)} (all: {skipped})")
    if j["import"].get("format") != "STEP":
        fail(f"format: {j['import'].get('format')}")
    if max_seconds and secs > max_seconds:
        fail(f"took {secs:.1f} s, limit {max_seconds} s")
    print(f"ok {path}: {parts} parts, {meshes} meshes, {triangles} triangles, {secs:.2f} s")


if __name__ == "__main__":
    main()
