#!/usr/bin/env python3
"""Writes the small seed inputs of the fuzzers into importers/fuzz/corpus/<fuzzer>/ (run once
by hand when a generator changes; the seeds are committed, a few KB each).

    make_seeds.py [DRACO_GLB]    DRACO_GLB: a glb with one Draco primitive (cad2sg --draco
                                 output) whose payload seeds draco_fuzz
"""
import json
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tests", "scripts"))
import hostile_inputs as h  # noqa: E402


def put(fuzzer, name, data):
    d = os.path.join(HERE, "corpus", fuzzer)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode("latin-1"))


def main():
    # Part 21: the hostile cases small enough to mutate, and a plain box.
    for name, text in [("box.step", h.step_box()), ("cycle.step", h.step_cycle(True)),
                       ("in_itself.step", h.step_product_in_itself()),
                       ("self_reference.step", h.step_self_reference()),
                       ("dangling.step", h.step_dangling_point()),
                       ("parens.step", h.step_parentheses(40)), ("chain.step", h.step_chain(3))]:
        put("part21", name, text)
    # AP242 tessellated: a tetrahedron as one TRIANGULATED_FACE of a TESSELLATED_SOLID (the
    # corpus file tessellated_tetrahedron_ap242.step is added to the scratch corpus at test
    # time: corpus files are never copied into the repository).
    s = h.Step()
    c = s.add("COORDINATES_LIST('',4,((0.,0.,0.),(10.,0.,0.),(0.,10.,0.),(0.,0.,10.)))")
    f = s.add("TRIANGULATED_FACE('',#%d,0,(),$,(1,2,3,4),((1,3,2),(1,2,4),(2,3,4),(1,4,3)))" % c)
    solid = s.add("TESSELLATED_SOLID('',(#%d),$)" % f)
    p = s.add("PRODUCT('tet','tet','',(#%d))" % s.pc)
    pf = s.add("PRODUCT_DEFINITION_FORMATION('','',#%d)" % p)
    pd = s.add("PRODUCT_DEFINITION('design','',#%d,#%d)" % (pf, s.pdc))
    ps = s.add("PRODUCT_DEFINITION_SHAPE('','',#%d)" % pd)
    r = s.add("TESSELLATED_SHAPE_REPRESENTATION('tet',(#%d),#%d)" % (solid, s.gc))
    s.add("SHAPE_DEFINITION_REPRESENTATION(#%d,#%d)" % (ps, r))
    put("ap242", "tetrahedron.step", s.text("tet"))
    put("mtl", "basic.mtl", "newmtl red\nKd 1 0 0\nKs 0 0 0\nNs 10\nd 0.5\n"
        "newmtl pbr\nKd 0.2 0.3 0.4\nPr 0.7\nPm 1\nTr 0.25\n")
    put("mtl", "odd.mtl", "# comment\nnewmtl  spaced name \nKa 0.1 0.2 0.3\nKd 2 -1 nan\n"
        "illum 2\nmap_Kd tex.png\nnewmtl\nKd 1\n")
    put("mtl", "latin1.mtl", "newmtl Stahl geb\xfcrstet\nKd 0.5 0.5 0.5\n")
    tri = json.loads(h.gltf_triangle("data:application/octet-stream;base64,"
                                     + __import__("base64").b64encode(h.TRIANGLE_BIN).decode()))
    put("gltf", "triangle.gltf", json.dumps(tri))
    doc = json.loads(h.gltf_triangle("", 36))
    del doc["buffers"][0]["uri"]
    put("gltf", "triangle.glb", h.glb(doc, h.TRIANGLE_BIN))
    put("gltf", "indexed.glb", h.glb_huge_index_count(3))
    put("gltf", "count.glb", h.glb_huge_count(2**32 - 1))
    put("camera_path", "orbit.json", json.dumps([
        {"eye": [10, 0, 0], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 45, "time": 0},
        {"eye": [0, 10, 0], "target": [0, 0, 0], "time": 1},
        {"eye": [-10, 0, 0], "target": [0, 0, 1], "time": 2.5}]))
    put("camera_path", "far.json", json.dumps({"keyframes": [
        {"eye": [1e308, 0, 0], "target": [0, 0, 0]}, {"eye": [0, 1, 0], "target": [0, 0, 0]}]}))
    if len(sys.argv) > 1:
        with open(sys.argv[1], "rb") as f:
            data = f.read()
        jlen = struct.unpack_from("<I", data, 12)[0]
        doc = json.loads(data[20:20 + jlen])
        bin_at = 20 + jlen + 8
        for prim in (p for m in doc["meshes"] for p in m["primitives"]):
            ext = prim.get("extensions", {}).get("KHR_draco_mesh_compression")
            if ext:
                v = doc["bufferViews"][ext["bufferView"]]
                off = bin_at + v.get("byteOffset", 0)
                put("draco", "box.drc", data[off:off + v["byteLength"]])
                break


if __name__ == "__main__":
    main()
