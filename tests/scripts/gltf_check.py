#!/usr/bin/env python3
"""Checks on cad2sg's glTF output for the end-to-end tests (tests/e2e/gltf.cmake).

  gltf_check.py counts FILE.glb [--meshes N] [--instances N] [--draco]
      the glb's glTF mesh count, the number of nodes that reference a mesh, and (--draco)
      that every primitive carries KHR_draco_mesh_compression.
  gltf_check.py same-parts CAD2SG FILE_A FILE_B
      `cad2sg info --json` gives the same part and triangle counts for both files.
Exit 0 on success, 1 with one line per failed check.
"""
import json
import struct
import subprocess
import sys


def load_gltf_json(path):
    data = open(path, "rb").read()
    if data[:4] == b"glTF":
        (json_len,) = struct.unpack_from("<I", data, 12)
        return json.loads(data[20:20 + json_len])
    return json.loads(data)


def counts(args):
    path = args[0]
    doc = load_gltf_json(path)
    meshes = len(doc.get("meshes", []))
    instances = sum(1 for n in doc.get("nodes", []) if "mesh" in n)
    problems = []
    if "--meshes" in args and meshes != int(args[args.index("--meshes") + 1]):
        problems.append(f"{path}: {meshes} glTF meshes, expected {args[args.index('--meshes') + 1]}")
    if "--instances" in args and instances != int(args[args.index("--instances") + 1]):
        problems.append(f"{path}: {instances} mesh instances, expected {args[args.index('--instances') + 1]}")
    if "--draco" in args:
        for i, m in enumerate(doc.get("meshes", [])):
            for j, p in enumerate(m["primitives"]):
                if "KHR_draco_mesh_compression" not in p.get("extensions", {}):
                    problems.append(f"{path}: meshes[{i}].primitives[{j}] is not Draco-compressed")
    print(f"{path}: {meshes} meshes, {instances} instances")
    return problems


def info(cad2sg, path):
    out = subprocess.run([cad2sg, "info", path, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def same_parts(args):
    cad2sg, a, b = args
    ia, ib = info(cad2sg, a), info(cad2sg, b)
    problems = []
    for key in ("parts", "triangles", "meshes"):
        print(f"{key}: {ia.get(key)} ({a}) vs {ib.get(key)} ({b})")
        if ia.get(key) != ib.get(key):
            problems.append(f"{key} differ: {ia.get(key)} in {a}, {ib.get(key)} in {b}")
    return problems


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    cmd, args = sys.argv[1], sys.argv[2:]
    problems = {"counts": counts, "same-parts": same_parts}[cmd](args)
    for p in problems:
        print("FAIL " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
