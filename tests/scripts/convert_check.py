#!/usr/bin/env python3
"""End-to-end checks of `cad2sg convert` (used by tests/e2e/convert.cmake).

  convert_check.py make-obj OUT.obj                      write a 60-part OBJ assembly
  convert_check.py roundtrip CAD2SG IN OUT.glb MAXDEPTH -- ARGS...
      runs `cad2sg convert IN -o OUT.glb ARGS`, then `cad2sg info --json` on IN and OUT:
      the part and drawn-triangle counts must match (triangles only without --lod/--weld),
      and OUT's depth must not exceed MAXDEPTH + 1 (the glTF scene root) when MAXDEPTH >= 0.
  convert_check.py usage CAD2SG IN OUTDIR               bad options: exit 64, one clear
      error line naming the problem, and no output file written.
  convert_check.py help CAD2SG                          --help documents every option.
"""
import json
import os
import subprocess
import sys


def info(cad2sg, path):
    r = subprocess.run([cad2sg, "info", path, "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"cad2sg info {path} failed ({r.returncode}): {r.stderr}")
    return json.loads(r.stdout)


def make_obj(out):
    with open(out, "w") as f:
        v = 0
        for i in range(60):
            x, y, z = (i % 5) * 2.0, (i // 5 % 4) * 2.0, (i // 20) * 2.0
            f.write(f"o part{i}\n")
            for c in range(8):
                f.write(f"v {x + (c & 1) * 0.8} {y + (c >> 1 & 1) * 0.8} {z + (c >> 2 & 1) * 0.8}\n")
            for a, b, c, d in ((1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)):
                f.write(f"f {v + a} {v + b} {v + c} {v + d}\n")
            v += 8


def roundtrip(cad2sg, src, out, max_depth, args):
    if os.path.exists(out):
        os.remove(out)
    r = subprocess.run([cad2sg, "convert", src, "-o", out, *args], capture_output=True, text=True)
    print(r.stdout)
    if r.returncode != 0:
        sys.exit(f"convert failed ({r.returncode}): {r.stderr}")
    for word in ("build ms", "nodes", "depth", "inner vol"):
        if word not in r.stdout:
            sys.exit(f"convert did not print '{word}'")
    if "--draco" in args and "Draco position error" not in r.stdout:
        sys.exit("convert --draco did not print the position error")
    a, b = info(cad2sg, src), info(cad2sg, out)
    if a["parts"] != b["parts"]:
        sys.exit(f"parts {a['parts']} -> {b['parts']}")
    if "--lod" not in args and "--weld" not in args and a["triangles"] != b["triangles"]:
        sys.exit(f"triangles {a['triangles']} -> {b['triangles']}")
    if max_depth >= 0 and b["max_depth"] > max_depth + 1:
        sys.exit(f"depth {b['max_depth']} > {max_depth} (+1 for the glTF scene root)")
    print(f"ok: {b['parts']} parts, depth {b['max_depth']}")


def usage(cad2sg, src, outdir):
    cases = [
        (["--structure", "tree"], "unknown structure 'tree'"),
        (["--structure", "octree:0"], "octree:0"),
        (["--structure", "depth"], "depth needs a level count"),
        (["--structure", "flat:3"], "takes no level count"),
        (["--weld", "abc"], "--weld"),
        (["--lod", "0.5,1.5"], "--lod"),
        (["--normals", "270"], "--normals"),
        (["--leaf-size", "0"], "--leaf-size"),
    ]
    for i, (args, expect) in enumerate(cases):
        out = os.path.join(outdir, f"usage{i}.glb")
        r = subprocess.run([cad2sg, "convert", src, "-o", out, *args], capture_output=True, text=True)
        if r.returncode != 64:
            sys.exit(f"{args}: exit {r.returncode}, expected 64; stderr: {r.stderr}")
        if expect not in r.stderr:
            sys.exit(f"{args}: stderr does not mention '{expect}': {r.stderr}")
        if os.path.exists(out):
            sys.exit(f"{args}: output written despite the usage error")
    print(f"ok: {len(cases)} usage errors")


def help_text(cad2sg):
    r = subprocess.run([cad2sg, "convert", "--help"], capture_output=True, text=True)
    for opt in ("--structure", "--leaf-size", "--weld", "--normals", "--lod", "--check", "--draco",
                "--json", "--deflection", "octree:N", "depth:N", "bvh", "flat"):
        if opt not in r.stdout:
            sys.exit(f"--help does not document {opt}")
    print("ok: help")


def main():
    cmd = sys.argv[1]
    if cmd == "make-obj":
        make_obj(sys.argv[2])
    elif cmd == "roundtrip":
        sep = sys.argv.index("--")
        roundtrip(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), sys.argv[sep + 1:])
    elif cmd == "usage":
        usage(sys.argv[2], sys.argv[3], sys.argv[4])
    elif cmd == "help":
        help_text(sys.argv[2])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
