#!/usr/bin/env python3
"""Generates the hostile input files of issue 17 (damaged and malicious STEP, glTF and OBJ
files that valid syntax can express) into a folder, one file per case.

    hostile_inputs.py OUT_DIR [CASE ...]        (no CASE: all of them)

Each case is small to write and fast to generate; the big ones (deep chains, 100,000
parentheses) are a few MB at most. tests/scripts/hostile_check.py runs cad2sg on them.
"""
import base64
import json
import os
import struct
import sys

# ---- STEP (AP214, ISO 10303-21) --------------------------------------------------------

HEADER = """ISO-10303-21;
HEADER;
FILE_DESCRIPTION((''),'2;1');
FILE_NAME('{name}','2026-01-01T00:00:00',(''),(''),'','','');
FILE_SCHEMA(('AUTOMOTIVE_DESIGN {{ 1 0 10303 214 1 1 1 1 }}'));
ENDSEC;
DATA;
"""
TRAILER = "ENDSEC;\nEND-ISO-10303-21;\n"


class Step:
    """Entity writer: add() returns the new entity's number."""

    def __init__(self):
        self.lines = []
        self.n = 0
        self.ctx()

    def add(self, text):
        self.n += 1
        self.lines.append("#%d=%s;" % (self.n, text))
        return self.n

    def ctx(self):
        ac = self.add("APPLICATION_CONTEXT('automotive design')")
        self.add("APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',"
                 "2000,#%d)" % ac)
        self.pc = self.add("PRODUCT_CONTEXT('',#%d,'mechanical')" % ac)
        self.pdc = self.add("PRODUCT_DEFINITION_CONTEXT('part definition',#%d,'design')" % ac)
        lu = self.add("(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.))")
        au = self.add("(NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.))")
        su = self.add("(NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT())")
        um = self.add("UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#%d,"
                      "'distance_accuracy_value','')" % lu)
        self.gc = self.add("(GEOMETRIC_REPRESENTATION_CONTEXT(3) "
                           "GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#%d)) "
                           "GLOBAL_UNIT_ASSIGNED_CONTEXT((#%d,#%d,#%d)) "
                           "REPRESENTATION_CONTEXT('',''))" % (um, lu, au, su))
        self.origin = self.add("CARTESIAN_POINT('',(0.,0.,0.))")
        self.dz = self.add("DIRECTION('',(0.,0.,1.))")
        self.dx = self.add("DIRECTION('',(1.,0.,0.))")

    def point(self, p):
        return self.add("CARTESIAN_POINT('',(%s))" % ",".join("%r" % float(c) for c in p))

    def direction(self, d):
        return self.add("DIRECTION('',(%s))" % ",".join("%r" % float(c) for c in d))

    def axis(self, at=None, z=None, x=None):
        return self.add("AXIS2_PLACEMENT_3D('',#%d,#%d,#%d)" % (
            at or self.origin, z or self.dz, x or self.dx))

    def box_brep(self, size=10.0):
        """A closed B-rep cube [0, size]^3: MANIFOLD_SOLID_BREP number."""
        v = [(size * (i & 1), size * ((i >> 1) & 1), size * ((i >> 2) & 1)) for i in range(8)]
        pts = [self.point(p) for p in v]
        verts = [self.add("VERTEX_POINT('',#%d)" % p) for p in pts]
        # faces as vertex loops, counter-clockwise seen from outside, with outward normals
        faces = [((0, 2, 3, 1), (0, 0, -1)), ((4, 5, 7, 6), (0, 0, 1)),
                 ((0, 1, 5, 4), (0, -1, 0)), ((2, 6, 7, 3), (0, 1, 0)),
                 ((0, 4, 6, 2), (-1, 0, 0)), ((1, 3, 7, 5), (1, 0, 0))]
        edges = {}

        def edge(a, b):
            key = (min(a, b), max(a, b))
            if key not in edges:
                lo, hi = key
                d = [v[hi][k] - v[lo][k] for k in range(3)]
                ln = max(abs(c) for c in d)
                dirn = self.direction([c / ln for c in d])
                vec = self.add("VECTOR('',#%d,%r)" % (dirn, float(ln)))
                line = self.add("LINE('',#%d,#%d)" % (pts[lo], vec))
                edges[key] = self.add("EDGE_CURVE('',#%d,#%d,#%d,.T.)" % (
                    verts[lo], verts[hi], line))
            return edges[key], ".T." if a < b else ".F."

        fids = []
        for loop, n in faces:
            oes = []
            for k in range(4):
                e, sense = edge(loop[k], loop[(k + 1) % 4])
                oes.append(self.add("ORIENTED_EDGE('',*,*,#%d,%s)" % (e, sense)))
            el = self.add("EDGE_LOOP('',(%s))" % ",".join("#%d" % o for o in oes))
            fb = self.add("FACE_OUTER_BOUND('',#%d,.T.)" % el)
            a, b = v[loop[0]], v[loop[1]]
            d = [b[k] - a[k] for k in range(3)]
            ln = max(abs(c) for c in d)
            ax = self.axis(pts[loop[0]], self.direction(n), self.direction([c / ln for c in d]))
            pl = self.add("PLANE('',#%d)" % ax)
            fids.append(self.add("ADVANCED_FACE('',(#%d),#%d,.T.)" % (fb, pl)))
        shell = self.add("CLOSED_SHELL('',(%s))" % ",".join("#%d" % f for f in fids))
        return self.add("MANIFOLD_SOLID_BREP('box',#%d)" % shell)

    def product(self, name, brep=None, placement=None):
        """A product with its shape representation: (product_definition, representation)."""
        p = self.add("PRODUCT('%s','%s','',(#%d))" % (name, name, self.pc))
        f = self.add("PRODUCT_DEFINITION_FORMATION('','',#%d)" % p)
        d = self.add("PRODUCT_DEFINITION('design','',#%d,#%d)" % (f, self.pdc))
        s = self.add("PRODUCT_DEFINITION_SHAPE('','',#%d)" % d)
        ax = placement or self.axis()
        if brep:
            r = self.add("ADVANCED_BREP_SHAPE_REPRESENTATION('%s',(#%d,#%d),#%d)" % (
                name, ax, brep, self.gc))
        else:
            r = self.add("SHAPE_REPRESENTATION('%s',(#%d),#%d)" % (name, ax, self.gc))
        self.add("SHAPE_DEFINITION_REPRESENTATION(#%d,#%d)" % (s, r))
        return d, r

    def use(self, parent, child, k=0):
        """`child` (product_definition, representation) placed in `parent` at x = k."""
        (pd, pr), (cd, cr) = parent, child
        nauo = self.add("NEXT_ASSEMBLY_USAGE_OCCURRENCE('u%d','u%d','',#%d,#%d,$)" % (
            self.n, self.n, pd, cd))
        pds = self.add("PRODUCT_DEFINITION_SHAPE('','',#%d)" % nauo)
        to = self.axis(self.point((float(k), 0.0, 0.0))) if k else self.axis()
        it = self.add("ITEM_DEFINED_TRANSFORMATION('','',#%d,#%d)" % (self.axis(), to))
        rr = self.add("(REPRESENTATION_RELATIONSHIP('','',#%d,#%d) "
                      "REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION(#%d) "
                      "SHAPE_REPRESENTATION_RELATIONSHIP())" % (cr, pr, it))
        self.add("CONTEXT_DEPENDENT_SHAPE_REPRESENTATION(#%d,#%d)" % (rr, pds))

    def text(self, name):
        return HEADER.format(name=name) + "\n".join(self.lines) + "\n" + TRAILER


def step_box():
    s = Step()
    s.product("box", s.box_brep())
    return s.text("box")


def step_cycle(with_root):
    """A's product definition used in B and B's in A (and a root above A, or none)."""
    s = Step()
    box = s.product("box", s.box_brep())
    a, b = s.product("A"), s.product("B")
    s.use(a, b)
    s.use(b, a)
    s.use(a, box)
    if with_root:
        s.use(s.product("root"), a)
    return s.text("cycle")


def step_product_in_itself():
    """A product used inside itself, below the root."""
    s = Step()
    box = s.product("box", s.box_brep())
    a = s.product("A")
    s.use(a, box)
    s.use(a, a)
    s.use(s.product("root"), a)
    return s.text("product_in_itself")


def step_self_reference():
    """A placement whose location is the placement itself."""
    s = Step()
    ax = s.n + 1
    s.add("AXIS2_PLACEMENT_3D('',#%d,#%d,#%d)" % (ax, s.dz, s.dx))
    s.product("box", s.box_brep(), placement=ax)
    return s.text("self_reference")


def step_dangling_point():
    """A placement whose point reference names an entity that does not exist."""
    s = Step()
    ax = s.add("AXIS2_PLACEMENT_3D('',#999999,#%d,#%d)" % (s.dz, s.dx))
    s.product("box", s.box_brep(), placement=ax)
    return s.text("dangling_point")


def step_dangling(entity):
    """A box whose first `entity` (VECTOR, LINE, VERTEX_POINT) names #999999 instead of its
    first reference: each crashed OpenCASCADE 7.6's transfer."""
    import re
    text = step_box()
    out = re.sub(r"(#\d+=%s\('',)#\d+" % entity, r"\g<1>#999999", text, count=1)
    assert out != text
    return out


def step_parentheses(depth):
    """A box whose origin point's coordinates sit inside `depth` parentheses."""
    s = Step()
    s.lines[s.origin - 1] = "#%d=CARTESIAN_POINT('',%s0.,0.,0.%s);" % (
        s.origin, "(" * depth, ")" * depth)
    s.product("box", s.box_brep())
    return s.text("parentheses")


def step_chain(depth):
    """An assembly chain `depth` levels deep above one box."""
    s = Step()
    child = s.product("box", s.box_brep())
    for i in range(depth):
        parent = s.product("a%d" % i)
        s.use(parent, child)
        child = parent
    return s.text("chain")


def step_unreferenced_points(megabytes):
    """A box followed by `megabytes` MB of CARTESIAN_POINTs that nothing references."""
    s = Step()
    s.product("box", s.box_brep())
    head = s.text("points").rsplit(TRAILER, 1)[0]
    out, n, size = [head], s.n, len(head)
    target = megabytes * 1000 * 1000
    while size < target:
        n += 1
        line = "#%d=CARTESIAN_POINT('',(%d.125,%d.5,-%d.75));\n" % (n, n, n % 977, n % 31)
        out.append(line)
        size += len(line)
    out.append(TRAILER)
    return "".join(out)


# ---- glTF --------------------------------------------------------------------------------

def gltf_triangle(uri, byte_length=36):
    """A one-triangle .gltf whose only buffer is `uri` (byteLength 36: three VEC3 floats)."""
    return json.dumps({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"uri": uri, "byteLength": byte_length}],
    })


TRIANGLE_BIN = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)


def glb(doc, bin_bytes):
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    bin_bytes += b"\0" * (-len(bin_bytes) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(bin_bytes),
                                                                       0x004E4942) + bin_bytes
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


def glb_huge_count(count):
    """A 2 KB glb whose POSITION accessor declares `count` elements."""
    doc = json.loads(gltf_triangle("", 36))
    del doc["buffers"][0]["uri"]
    doc["accessors"][0]["count"] = count
    doc["asset"]["generator"] = "x" * 1500  # about 2 KB in all
    return glb(doc, TRIANGLE_BIN)


def glb_huge_index_count(count):
    doc = json.loads(gltf_triangle("", 36))
    del doc["buffers"][0]["uri"]
    doc["bufferViews"].append({"buffer": 0, "byteOffset": 36, "byteLength": 12})
    doc["buffers"][0]["byteLength"] = 48
    doc["accessors"].append({"bufferView": 1, "componentType": 5125, "count": count,
                             "type": "SCALAR"})
    doc["meshes"][0]["primitives"][0]["indices"] = 1
    return glb(doc, TRIANGLE_BIN + struct.pack("<3I", 0, 1, 2))


def glb_unbacked_count(count):
    """An accessor without a buffer view (all zeros by the spec) of `count` elements."""
    doc = json.loads(gltf_triangle("", 36))
    del doc["buffers"][0]["uri"]
    del doc["accessors"][0]["bufferView"]
    doc["accessors"][0]["count"] = count
    return glb(doc, TRIANGLE_BIN)


# ---- OBJ ----------------------------------------------------------------------------------

OBJ_TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n"
MTL_RED = "newmtl red\nKd 1 0 0\n"


def write(path, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(path, mode, **({} if mode == "wb" else {"encoding": "latin-1", "newline": "\n"})) as f:
        f.write(data)


def make_gltf_cases(out):
    """uri cases: each .gltf sits in out/gltf/, the files it must not reach lie above it."""
    d = os.path.join(out, "gltf")
    os.makedirs(os.path.join(d, "sub"), exist_ok=True)
    write(os.path.join(out, "outside.bin"), TRIANGLE_BIN)   # one folder up
    write(os.path.join(d, "sub", "inside.bin"), TRIANGLE_BIN)
    write(os.path.join(d, "inside.bin"), TRIANGLE_BIN)
    link = os.path.join(d, "link_out.bin")
    if os.path.lexists(link):
        os.remove(link)
    os.symlink(os.path.join("..", "outside.bin"), link)
    cases = {
        "uri_ok": "inside.bin",
        "uri_ok_sub": "sub/inside.bin",
        "uri_ok_sub_dotdot": "sub/../inside.bin",
        "uri_parent": "../outside.bin",
        "uri_parent_percent": "..%2Foutside.bin",
        "uri_absolute": os.path.abspath(os.path.join(out, "outside.bin")),
        "uri_etc_passwd": "/etc/passwd",
        "uri_dev_zero": "/dev/zero",
        "uri_dot": ".",
        "uri_symlink_out": "link_out.bin",
        "uri_missing": "missing.bin",
    }
    for name, uri in cases.items():
        write(os.path.join(d, name + ".gltf"), gltf_triangle(uri))
    write(os.path.join(d, "uri_short.gltf"), gltf_triangle("inside.bin", 4096))
    # images: same confinement (an image is not read for geometry, but never outside)
    doc = json.loads(gltf_triangle("inside.bin"))
    doc["images"] = [{"uri": "../outside.bin"}]
    write(os.path.join(d, "image_parent.gltf"), json.dumps(doc))


def make_obj_cases(out):
    d = os.path.join(out, "obj")
    os.makedirs(d, exist_ok=True)
    write(os.path.join(out, "outside.mtl"), MTL_RED)
    write(os.path.join(d, "inside.mtl"), MTL_RED)
    write(os.path.join(d, "mtl_ok.obj"), "mtllib inside.mtl\n" + OBJ_TRIANGLE)
    write(os.path.join(d, "mtl_parent.obj"), "mtllib ../outside.mtl\n" + OBJ_TRIANGLE)
    write(os.path.join(d, "mtl_absolute.obj"),
          "mtllib %s\n" % os.path.abspath(os.path.join(out, "outside.mtl")) + OBJ_TRIANGLE)
    link = os.path.join(d, "link_out.mtl")
    if os.path.lexists(link):
        os.remove(link)
    os.symlink(os.path.join("..", "outside.mtl"), link)
    write(os.path.join(d, "mtl_symlink_out.obj"), "mtllib link_out.mtl\n" + OBJ_TRIANGLE)
    write(os.path.join(d, "mtl_dev_zero.obj"), "mtllib /dev/zero\n" + OBJ_TRIANGLE)
    # Latin-1 names (as older exporters write them): "Würfel", "Stahl gebürstet"
    write(os.path.join(d, "latin1.mtl"), "newmtl Stahl geb\xfcrstet\nKd 0.5 0.5 0.5\n")
    write(os.path.join(d, "latin1_names.obj"),
          "mtllib latin1.mtl\no W\xfcrfel\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
          "usemtl Stahl geb\xfcrstet\nf 1 2 3\n")
    write(os.path.join(d, "bad_exponent.obj"),
          "v 0 0 0\nv 3.1+e2 0 0\nv 0 1 0\nf 1 2 3\n")


def step_huge_id():
    """A box whose last entity is renumbered #11111111111111 (beyond int): OpenCASCADE 7.6's
    reader wraps it and crashes in Interface_InterfaceModel::AddEntity (found by part21_fuzz)."""
    text = step_box()
    last = text.rindex("\n#") + 1
    end = text.index("=", last)
    return text[:last] + "#11111111111111" + text[end:]


def step_ragged_bspline():
    """A real OpenCASCADE 7.6 crasher: bug28366_fuselage.stp (corpus) with the first row of one
    B_SPLINE_SURFACE_WITH_KNOTS control-point grid 8 points longer than the others; every
    reference valid. OpenCASCADE sizes the grid by the first row and dereferences the null
    points of the shorter rows (SIGSEGV in StepToGeom::MakeBSplineSurface)."""
    corpus = os.environ.get("CAD2SG_CORPUS_DIR", "")
    text = open(os.path.join(corpus, "step", "bug28366_fuselage.stp"), encoding="latin-1").read()
    row = "((#56, #56, #56, #56),"
    if row not in text:
        raise SystemExit("bug28366_fuselage.stp changed: the ragged grid cannot be made")
    return text.replace(row, "((#56, #56, #56, #56" + ", #56" * 8 + "),", 1)


STEP_CASES = {
    "step_box": step_box,
    "step_cycle_no_root": lambda: step_cycle(False),
    "step_cycle_with_root": lambda: step_cycle(True),
    "step_product_in_itself": step_product_in_itself,
    "step_self_reference": step_self_reference,
    "step_dangling_point": step_dangling_point,
    "step_dangling_vector": lambda: step_dangling("VECTOR"),
    "step_dangling_line": lambda: step_dangling("LINE"),
    "step_dangling_vertex": lambda: step_dangling("VERTEX_POINT"),
    "step_parens_10000": lambda: step_parentheses(10000),
    "step_parens_100000": lambda: step_parentheses(100000),
    "step_chain_4000": lambda: step_chain(4000),
    "step_chain_6000": lambda: step_chain(6000),
    "step_chain_10000": lambda: step_chain(10000),
    "step_chain_10001": lambda: step_chain(10001),
    "step_ragged_bspline": step_ragged_bspline,
    "step_huge_id": step_huge_id,
}
# Not made by default (the bench script bench/hostile_memory.sh makes them).
BIG_CASES = {
    "step_points_200mb": lambda: step_unreferenced_points(200),
    "step_chain_1000": lambda: step_chain(1000),
    "step_chain_2000": lambda: step_chain(2000),
}
GLB_CASES = {
    "glb_count_2p32": lambda: glb_huge_count(2**32 - 1),
    "glb_count_2p62": lambda: glb_huge_count(2**62),
    "glb_index_count_2p62": lambda: glb_huge_index_count(2**62),
    "glb_unbacked_2p40": lambda: glb_unbacked_count(2**40),
}


def main():
    out = sys.argv[1]
    wanted = set(sys.argv[2:])
    os.makedirs(out, exist_ok=True)
    for name, make in {**STEP_CASES, **BIG_CASES}.items():
        if (wanted and name in wanted) or (not wanted and name in STEP_CASES):
            write(os.path.join(out, name + ".step"), make())
    for name, make in GLB_CASES.items():
        if not wanted or name in wanted:
            write(os.path.join(out, name + ".glb"), make())
    if not wanted or "gltf" in wanted:
        make_gltf_cases(out)
    if not wanted or "obj" in wanted:
        make_obj_cases(out)


if __name__ == "__main__":
    main()
