#!/usr/bin/env python3
"""Checks of cad2sg as an installed package (tests/e2e/package.cmake runs them).

  package_check.py install BUILD SOURCE WORK CORPUS_FILE PYTHON
      `cmake --install BUILD` into WORK/prefix-a; configure, build and run the consumer project
      (tests/package/consumer, find_package(cad2sg)) on CORPUS_FILE and compare its part count
      with `cad2sg info --json`; move the prefix to WORK/prefix-b and do it again from scratch;
      there, check that no installed text file names the build or source tree, that the installed
      cad2sg finds its data (share/cad2sg) and that the installed Python module imports with
      PYTHON and finds it too.
  package_check.py deb BUILD WORK PYTHON
      `cpack -G DEB` the build; check each package's control fields, that the runtime Depends
      name the Debian packages of every library the ELF files need (derived, not hand-listed),
      and the file lists; unpack the runtime and Python packages into a throwaway root and run
      the tool and the module from there.
Exit 0 when every check holds; each failed check prints one line.
"""
import json
import os
import shutil
import subprocess
import sys

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)
    return cond


def run(cmd, **kw):
    kw.setdefault("stdout", subprocess.PIPE)
    kw.setdefault("stderr", subprocess.PIPE)
    kw.setdefault("text", True)
    r = subprocess.run(cmd, **kw)
    if r.returncode != 0:
        print("$", " ".join(map(str, cmd)), "->", r.returncode)
        print(r.stdout[-4000:], r.stderr[-4000:])
    return r


def keyvals(text):
    out = {}
    for line in text.splitlines():
        k, _, v = line.partition(" ")
        out[k] = v
    return out


def consumer(source, prefix, work, name, corpus_file):
    """Configures, builds and runs the consumer against `prefix`; returns its key/values."""
    b = os.path.join(work, name)
    shutil.rmtree(b, ignore_errors=True)
    cfg = ["cmake", "-S", os.path.join(source, "tests/package/consumer"), "-B", b, "-G", "Ninja",
           "-DCMAKE_BUILD_TYPE=Release", "-DCMAKE_PREFIX_PATH=" + prefix,
           # only the package under test: no user or system registry, no other cad2sg
           "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF", "-DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF"]
    if shutil.which("ccache"):
        cfg.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
    r = run(cfg)
    if not check(r.returncode == 0, f"{name}: consumer configures against {prefix}"):
        return {}
    cache = open(os.path.join(b, "CMakeCache.txt")).read()
    found = [l for l in cache.splitlines() if l.startswith("cad2sg_DIR:")]
    check(found and found[0].split("=", 1)[1] == os.path.join(prefix, "lib/cmake/cad2sg"),
          f"{name}: cad2sg_DIR is the installed package under {prefix}: {found}")
    r = run(["cmake", "--build", b, "-j2"])
    if not check(r.returncode == 0, f"{name}: consumer builds"):
        return {}
    glb = os.path.join(work, name + ".glb")
    r = run([os.path.join(b, "count_parts"), corpus_file, glb])
    if not check(r.returncode == 0, f"{name}: consumer runs on {corpus_file}"):
        return {}
    print(f"{name}: {r.stdout.strip()!r}")
    kv = keyvals(r.stdout)
    check(os.path.getsize(glb) > 0, f"{name}: consumer wrote {glb}")
    # Bad input: the library's typed error reaches the consumer.
    bad = os.path.join(work, "missing.step")
    r = run([os.path.join(b, "count_parts"), bad])
    check(r.returncode == 2 and bad in r.stderr, f"{name}: a missing file is an InputError naming it: {r.stderr!r}")
    return kv


def is_elf(path):
    with open(path, "rb") as f:
        return f.read(4) == b"\x7fELF"


def cmd_install(build, source, work, corpus_file, python):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    a = os.path.join(work, "prefix-a")
    b = os.path.join(work, "prefix-b")
    r = run(["cmake", "--install", build, "--prefix", a])
    if not check(r.returncode == 0, "cmake --install into a temporary prefix"):
        return
    for rel in ["bin/cad2sg", "share/cad2sg/samples/gearbox.step", "lib/cmake/cad2sg/cad2sgConfig.cmake",
                "lib/cmake/cad2sg/cad2sgConfigVersion.cmake", "lib/cmake/cad2sg/cad2sgTargets.cmake",
                "include/cad2sg/graph/scene.h", "include/cad2sg/importers/importer.h",
                "include/cad2sg/importers/info.h", "lib/libcad2sg_graph.a", "lib/libcad2sg_importers.a"]:
        check(os.path.isfile(os.path.join(a, rel)), f"installed {rel}")

    info = run([os.path.join(build, "cli/cad2sg"), "info", corpus_file, "--json"])
    expected = json.loads(info.stdout)
    check(expected["parts"] > 1, f"the corpus file has parts: {expected['parts']}")

    kv = consumer(source, a, work, "consumer-a", corpus_file)
    check(kv.get("parts") == str(expected["parts"]),
          f"consumer's part count {kv.get('parts')} == cad2sg info's {expected['parts']}")
    check(kv.get("nodes") == str(expected["nodes"]), f"consumer's node count == cad2sg info's")
    check(kv.get("flat_parts") == str(expected["parts"]), "converters: flat keeps every part")
    check(kv.get("written_triangles") == str(expected["unique_triangles"]),
          f"converters: the glb holds the unique triangles ({kv.get('written_triangles')})")
    check(int(kv.get("samples", "0")) > 0 and int(kv.get("orbit_keyframes", "0")) > 1,
          "samples and render targets link and work")

    # Move the prefix: nothing may point back at prefix-a, the build or the source tree.
    os.rename(a, b)
    kv = consumer(source, b, work, "consumer-b", corpus_file)
    check(kv.get("parts") == str(expected["parts"]), f"moved prefix: consumer's part count {kv.get('parts')}")

    build_real = os.path.realpath(build)
    source_real = os.path.realpath(source)
    baked = []
    for root, _, files in os.walk(b):
        for f in files:
            p = os.path.join(root, f)
            if is_elf(p) or p.endswith(".a"):
                continue
            text = open(p, "rb").read()
            for needle in (build_real, source_real, a):
                if needle.encode() in text:
                    baked.append(f"{os.path.relpath(p, b)} names {needle}")
    check(not baked, f"no installed text file names the build, source or old prefix: {baked[:5]}")

    exe = os.path.join(b, "bin/cad2sg")
    r = run([exe, "data", "samples/gearbox.step"])
    gearbox = os.path.join(b, "share/cad2sg/samples/gearbox.step")
    check(r.returncode == 0 and os.path.realpath(r.stdout.strip()) == os.path.realpath(gearbox),
          f"the moved cad2sg finds its sample under the new prefix: {r.stdout.strip()!r}")
    r = run([exe, "info", gearbox, "--json"])
    check(r.returncode == 0 and json.loads(r.stdout)["parts"] > 0, "the moved cad2sg reads its sample")
    env = dict(os.environ, PYTHONPATH=os.path.join(b, "lib/python3/dist-packages"))
    env.pop("CAD2SG_DATA_DIR", None)
    r = run([python, "-c", "import cad2sg, json; print(json.dumps([cad2sg.__file__, "
             "str(cad2sg.data_file('samples/gearbox.step')), cad2sg.import_file(str(cad2sg.data_file("
             "'samples/gearbox.step')), brep_bounds=False).stats()['parts']]))"], env=env, cwd=work)
    if check(r.returncode == 0, "the installed Python module imports from the moved prefix"):
        mod, data, parts = json.loads(r.stdout)
        check(os.path.realpath(mod).startswith(os.path.realpath(b) + "/"), f"module from the prefix: {mod}")
        check(os.path.realpath(data) == os.path.realpath(gearbox), f"module finds the prefix's data: {data}")
        check(parts > 0, "module reads the sample")


def deb_field(deb, field):
    r = run(["dpkg-deb", "-f", deb, field])
    return r.stdout.strip()


def deb_files(deb):
    r = run(["dpkg-deb", "-c", deb])
    return [line.split()[-1] for line in r.stdout.splitlines()]


def needed_packages(elf):
    """The Debian packages owning the libraries `elf` names as NEEDED, found through ldd."""
    needed = set()
    for line in run(["readelf", "-d", elf]).stdout.splitlines():
        if "(NEEDED)" in line:
            needed.add(line.split("[", 1)[1].split("]", 1)[0])
    paths = []
    for line in run(["ldd", elf]).stdout.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0] in needed and parts[1] == "=>":
            paths.append(parts[2])
    # One dpkg -S for every candidate name (usrmerge: dpkg may know a file under /lib or /usr/lib).
    cands = {}
    for p in paths:
        real = os.path.realpath(p)
        cands[p] = list(dict.fromkeys([p, real, real.replace("/usr/lib/", "/lib/", 1)]))
    r = subprocess.run(["dpkg", "-S"] + sorted({c for cs in cands.values() for c in cs}),
                       stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    owner = {}
    for line in r.stdout.splitlines():
        pkg, _, path = line.partition(": ")
        owner[path.strip()] = pkg.split(":", 1)[0]
    pkgs = {}
    for p, cs in cands.items():
        found = [owner[c] for c in cs if c in owner]
        pkgs[found[0] if found else "<no package owns %s>" % p] = set()
    real_pkgs = [k for k in pkgs if not k.startswith("<")]
    q = subprocess.run(["dpkg-query", "-W", "-f=${Package}\t${Provides}\n"] + real_pkgs,
                       stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    for line in q.stdout.splitlines():
        name, _, provides = line.partition("\t")
        if name in pkgs:
            pkgs[name] = {x.strip().split(" ")[0] for x in provides.split(",") if x.strip()}
    return needed, pkgs


def cmd_deb(build, work, python):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    r = run(["cpack", "-G", "DEB", "--config", os.path.join(build, "CPackConfig.cmake"), "-B", work])
    if not check(r.returncode == 0, "cpack -G DEB"):
        return
    debs = {f.split("_", 1)[0]: os.path.join(work, f) for f in os.listdir(work) if f.endswith(".deb")}
    print("packages:", sorted(os.path.basename(d) for d in debs.values()))
    for name in ("cad2sg", "cad2sg-dev", "python3-cad2sg"):
        check(name in debs, f"package {name} built")
    if "cad2sg" not in debs:
        return
    version = open(os.path.join(build, "CPackConfig.cmake")).read().split('CPACK_PACKAGE_VERSION "', 1)[1].split('"', 1)[0]
    arch = run(["dpkg", "--print-architecture"]).stdout.strip()
    for name, deb in debs.items():
        check(deb_field(deb, "Package") == name, f"{name}: Package field")
        check(deb_field(deb, "Version") == version, f"{name}: Version {deb_field(deb, 'Version')} == {version}")
        check(deb_field(deb, "Architecture") == arch, f"{name}: Architecture {arch}")
        check(deb_field(deb, "Maintainer") != "", f"{name}: Maintainer set")
        synopsis = deb_field(deb, "Description").splitlines()
        check(synopsis and "built using CMake" not in synopsis[0] and len(synopsis) > 1,
              f"{name}: Description with its own synopsis and a body: {synopsis[:1]}")

    # Runtime: Depends derived from the executable's libraries.
    deb = debs["cad2sg"]
    depends = deb_field(deb, "Depends")
    print("cad2sg Depends:", depends)
    dep_names = {d.strip().split(" ")[0] for d in depends.replace("|", ",").split(",") if d.strip()}
    needed, pkgs = needed_packages(os.path.join(build, "cli/cad2sg"))
    check(len(needed) > 10 and len(pkgs) > 5, f"the executable needs Debian libraries: {sorted(needed)}")
    # a library's package, or a name it Provides (libspdlog1.10 provides libspdlog1.10-fmt9)
    missing = sorted(p for p, provides in pkgs.items() if p not in dep_names and not provides & dep_names)
    check(not missing, f"Depends names the package of every NEEDED library; missing {missing}")
    check(any(d.startswith("libocct-") for d in dep_names), "Depends has OpenCASCADE's runtime packages")
    check(not any(d.endswith("-dev") for d in dep_names), "runtime Depends has no -dev package")
    # Loaded with dlopen by libepoxy, so invisible to dpkg-shlibdeps: listed in Install.cmake.
    check({"libegl1", "libgl1"} <= dep_names, "Depends has the GL libraries libepoxy loads at run time")
    check("libgl1-mesa-dri" in deb_field(deb, "Recommends"), "Recommends the llvmpipe driver")
    files = deb_files(deb)
    for f in ("./usr/bin/cad2sg", "./usr/share/cad2sg/samples/gearbox.step"):
        check(f in files, f"cad2sg.deb holds {f}")
    check(not any(f.startswith("./usr/include") or f.endswith(".a") for f in files),
          "cad2sg.deb holds no headers or archives")

    dev = debs.get("cad2sg-dev")
    if dev:
        files = deb_files(dev)
        for f in ("./usr/include/cad2sg/graph/scene.h", "./usr/include/cad2sg/importers/importer.h",
                  "./usr/lib/libcad2sg_graph.a", "./usr/lib/libcad2sg_importers.a",
                  "./usr/lib/cmake/cad2sg/cad2sgConfig.cmake", "./usr/lib/cmake/cad2sg/cad2sgTargets.cmake"):
            check(f in files, f"cad2sg-dev.deb holds {f}")
        dd = deb_field(dev, "Depends")
        check(f"cad2sg (= {version})" in dd and "libocct-data-exchange-dev" in dd,
              f"cad2sg-dev Depends on cad2sg and the -dev packages: {dd}")
    py = debs.get("python3-cad2sg")
    if py:
        files = deb_files(py)
        mods = [f for f in files if f.startswith("./usr/lib/python3/dist-packages/cad2sg.") and f.endswith(".so")]
        check(len(mods) == 1, f"python3-cad2sg.deb holds the module in /usr/lib/python3/dist-packages: {mods}")
        pd = deb_field(py, "Depends")
        print("python3-cad2sg Depends:", pd)
        check("python3 (>= 3." in pd and "python3 (<< 3." in pd and "libc6" in pd,
              f"python3-cad2sg Depends on its Python version and (derived) libraries: {pd}")

    # Unpack into a throwaway root (what dpkg would install) and run from there.
    root = os.path.join(work, "root")
    for name in ("cad2sg", "python3-cad2sg"):
        if name in debs:
            run(["dpkg-deb", "-x", debs[name], root])
    exe = os.path.join(root, "usr/bin/cad2sg")
    r = run([exe, "--version"])
    check(r.returncode == 0 and version in r.stdout, f"unpacked cad2sg runs: {r.stdout.strip()!r}")
    r = run([exe, "data", "samples/gearbox.step"])
    gearbox = os.path.join(root, "usr/share/cad2sg/samples/gearbox.step")
    check(r.returncode == 0 and os.path.realpath(r.stdout.strip()) == os.path.realpath(gearbox),
          f"unpacked cad2sg finds its data in the root: {r.stdout.strip()!r}")
    r = run([exe, "info", gearbox, "--json"])
    check(r.returncode == 0 and json.loads(r.stdout)["parts"] > 0, "unpacked cad2sg reads its sample")
    if "python3-cad2sg" in debs:
        env = dict(os.environ, PYTHONPATH=os.path.join(root, "usr/lib/python3/dist-packages"))
        env.pop("CAD2SG_DATA_DIR", None)
        r = run([python, "-c", "import cad2sg; print(cad2sg.data_file('samples/gearbox.step'))"], env=env, cwd=work)
        check(r.returncode == 0 and os.path.realpath(r.stdout.strip()) == os.path.realpath(gearbox),
              f"unpacked Python module finds the root's data: {r.stdout.strip()!r}")


def main():
    mode = sys.argv[1]
    if mode == "install":
        cmd_install(*sys.argv[2:7])
    elif mode == "deb":
        cmd_deb(*sys.argv[2:5])
    else:
        sys.exit(f"unknown mode {mode}")
    if failures:
        print(f"{len(failures)} check(s) failed")
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
