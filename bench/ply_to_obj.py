#!/usr/bin/env python3
"""Writes an ASCII PLY mesh (vertices x y z, faces as index lists) as a Wavefront OBJ, one
`o` object, faces 1-based. Used by bench/real_obj.sh for the Stanford dragon scan.
    ply_to_obj.py IN.ply[.gz] OUT.obj"""
import gzip
import sys


def main():
    src, dst = sys.argv[1], sys.argv[2]
    opener = gzip.open if src.endswith(".gz") else open
    with opener(src, "rt") as f:
        if f.readline().strip() != "ply" or "ascii" not in f.readline():
            sys.exit(f"{src}: not an ASCII PLY file")
        nv = nf = 0
        for line in f:
            w = line.split()
            if w[:2] == ["element", "vertex"]:
                nv = int(w[2])
            elif w[:2] == ["element", "face"]:
                nf = int(w[2])
            elif w and w[0] == "end_header":
                break
        with open(dst + ".tmp", "w") as out:
            out.write(f"# {src}: {nv} vertices, {nf} faces\no scan\n")
            for _ in range(nv):
                x, y, z = f.readline().split()[:3]
                out.write(f"v {x} {y} {z}\n")
            for _ in range(nf):
                w = f.readline().split()
                n = int(w[0])
                out.write("f " + " ".join(str(int(i) + 1) for i in w[1:1 + n]) + "\n")
    import os
    os.replace(dst + ".tmp", dst)


if __name__ == "__main__":
    main()
