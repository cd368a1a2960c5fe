#!/bin/bash
# Byte-for-byte comparison of two cad2sg builds: the proof that a restructuring changed no
# output (issue 16). Every corpus file (STEP, IGES), every sample (generated once, by OLD, at
# a small scale), and the glTF and OBJ readers (on files made from those) are converted by
# both builds; the .glb files, the exit codes, the stderr lines (timings stripped) and the
# `info --json` reports (timings stripped) must be equal. Option variants (Draco,
# quantization, strips, absolute and relative deflection, each shape-healing mode, the OCCT
# parser, deviation measurement) run on a few small files.
#   [ONLY=REGEX] tests/scripts/compare_builds.sh OLD_CAD2SG NEW_CAD2SG [WORKDIR]
# Exit 0: all equal; 1: a difference (listed); 2: usage. Not a ctest test: it needs the old
# build (e.g. `git worktree add /tmp/old a0e2015` built with ccache). Run time on the shared
# 2-core machine: about 10 minutes (the corpus twice at the default deflection).
set -uo pipefail
OLD=${1:?usage: compare_builds.sh OLD_CAD2SG NEW_CAD2SG [WORKDIR]}
NEW=${2:?usage: compare_builds.sh OLD_CAD2SG NEW_CAD2SG [WORKDIR]}
WORK=${3:-$(mktemp -d /tmp/cad2sg-compare.XXXXXX)}
HERE=$(cd "$(dirname "$0")" && pwd)
CORPUS=${CAD2SG_CORPUS_DIR:-$HERE/../../../shared/corpus}
[ -d "$CORPUS" ] || CORPUS=/work/shared/corpus
for b in "$OLD" "$NEW"; do [ -x "$b" ] || { echo "compare_builds: no executable $b" >&2; exit 2; }; done
mkdir -p "$WORK/in" "$WORK/old" "$WORK/new"
export CAD2SG_NO_PROGRESS=1
fail=0
runs=0
# `info --json` without the timings (only with INFO=1: the corpus pass).
STRIP_JSON='
import json, sys
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if "second" not in k}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
try:
    print(json.dumps(strip(json.load(sys.stdin)), sort_keys=True, indent=1))
except Exception as e:
    print("no json:", e)
'

# One comparison: NAME INPUT [ARGS...]. Converts INPUT with both builds and compares.
# With SUB set (e.g. SUB=convert), runs that command instead of the main job.
compare() {
  local name=$1 input=$2
  shift 2
  [[ "$name" =~ ${ONLY:-.} ]] || return 0  # ONLY=REGEX: just the comparisons it names
  local side bin
  local sub=()
  [ -n "${SUB:-}" ] && sub=("$SUB")
  for side in old new; do
    bin=$OLD
    [ $side = new ] && bin=$NEW
    # The two builds run side by side (two processes: the machine's two cores).
    (
      rm -f "$WORK/$side/$name.glb"
      timeout 600 "$bin" "${sub[@]}" "$input" -o "$WORK/$side/$name.glb" "$@" \
        > "$WORK/$side/$name.out" 2> "$WORK/$side/$name.err"
      echo "exit $?" >> "$WORK/$side/$name.out"
      # Timings vary from run to run and the output paths by side: both become fixed text.
      # (`convert` prints its build time in ms as the table's second column.)
      sed -E -i -e "s|$WORK/$side/|OUT/|g" -e 's/[0-9]+(\.[0-9]+)? ?(s|ms)\b/T/g' \
        -e 's/^([a-z][a-z0-9:]*) +[0-9]+\.[0-9]+ /\1 T /' \
        "$WORK/$side/$name.err" "$WORK/$side/$name.out"
      if [ "${INFO:-0}" = 1 ]; then
        timeout 600 "$bin" info "$input" --json - "$@" 2> /dev/null | python3 -c "$STRIP_JSON"
      fi > "$WORK/$side/$name.info"
    ) &
  done
  wait
  runs=$((runs + 1))
  local what=""
  if [ -f "$WORK/old/$name.glb" ] || [ -f "$WORK/new/$name.glb" ]; then
    cmp -s "$WORK/old/$name.glb" "$WORK/new/$name.glb" || what+=" glb"
  fi
  cmp -s "$WORK/old/$name.out" "$WORK/new/$name.out" || what+=" stdout/exit"
  cmp -s "$WORK/old/$name.err" "$WORK/new/$name.err" || what+=" stderr"
  cmp -s "$WORK/old/$name.info" "$WORK/new/$name.info" || what+=" info"
  if [ -n "$what" ]; then
    echo "DIFFERENT $name:$what"
    fail=1
  else
    echo "same      $name ($(stat -c %s "$WORK/new/$name.glb" 2> /dev/null || echo no) bytes)"
  fi
}

# 1. The corpus at the default options.
for f in "$CORPUS"/step/* "$CORPUS"/iges/*; do
  INFO=1 compare "corpus-$(basename "$f")" "$f"
done

# 2. Option variants on small files (each importer stage and each writer part).
small_step=$CORPUS/step/as1-oc-214-mat.stp
compare variant-draco "$small_step" --draco
compare variant-quantize-strips "$small_step" --quantize --strips
compare variant-quantize "$small_step" --quantize
compare variant-strips "$CORPUS/step/bug31670_russian.stp" --strips
compare variant-absolute "$small_step" --deflection 0.5
compare variant-relative "$small_step" --deflection 0.01 --relative
compare variant-angular "$CORPUS/step/screw.step" --angular 5
for h in -1 0 1 2; do
  compare "variant-healing$h" "$CORPUS/step/bug32314_corrupted.stp" --shape-healing $h
  compare "variant-healing$h-iges" "$CORPUS/iges/bearing.iges" --shape-healing $h
done
compare variant-occt-parser "$CORPUS/step/trj6_as1-ec-214.stp" --step-parser occt
compare variant-watson "$CORPUS/step/linkrods.step" --mesh-algo watson
compare variant-deviation "$CORPUS/step/linkrods.step" --measure-deviation
compare variant-codepage "$CORPUS/step/bug31670_russian.stp" --step-codepage CP1252
compare variant-serial "$CORPUS/step/as1_motor.step" --threads 1
# The converters (restructuring, weld, normals, LOD) and the writer behind `convert`.
for st in flat depth:2 octree bvh; do
  SUB=convert compare "convert-$st" "$CORPUS/step/as1_motor.step" --structure "$st"
done
SUB=convert compare convert-weld-normals "$CORPUS/step/as1-oc-214-mat.stp" --weld --normals 40
SUB=convert compare convert-lod "$CORPUS/step/as1-oc-214-mat.stp" --lod 0.5,0.25
SUB=convert compare convert-lod-quantize "$CORPUS/step/as1-oc-214-mat.stp" --lod 0.5 --quantize

# 3. Every sample, generated once by OLD at a small scale (SAMPLE_SCALE, default 0.1; the
# samples module is not under comparison here: its STEP files are the inputs).
for s in $("$OLD" samples --list --json | python3 -c 'import json,sys; print(" ".join(e["name"] for e in json.load(sys.stdin)))'); do
  [[ "sample-$s" =~ ${ONLY:-.} ]] || continue
  if ! timeout 300 "$OLD" samples "$s" -o "$WORK/in/$s.step" --scale "${SAMPLE_SCALE:-0.1}" \
      --seed 1 --no-progress > /dev/null 2>&1; then
    echo "skipped   sample-$s: OLD cannot generate it at scale ${SAMPLE_SCALE:-0.1}"
    continue
  fi
  compare "sample-$s" "$WORK/in/$s.step"
done

# 4. The glTF reader: glbs written by OLD (plain, Draco, quantized + strips) read back.
for pair in "as1:corpus-as1-oc-214-mat.stp" "as1-draco:variant-draco" "as1-qs:variant-quantize-strips"; do
  g=${pair%%:*} src=${pair#*:}
  [ -f "$WORK/old/$src.glb" ] || continue
  cp "$WORK/old/$src.glb" "$WORK/in/$g.glb"
  compare "gltf-$g" "$WORK/in/$g.glb"
done

# 5. The OBJ reader: the OBJ files of the e2e tests (tests/scripts/obj_check.py make).
python3 "$HERE/obj_check.py" make "$WORK/in/obj" > /dev/null 2>&1
for o in "$WORK"/in/obj/*.obj; do
  [ -f "$o" ] || continue
  compare "obj-$(basename "$o")" "$o"
  compare "obj-groups-$(basename "$o")" "$o" --obj-groups
done

echo "compare_builds: $runs comparisons, $([ $fail = 0 ] && echo "all equal" || echo "DIFFERENCES") (work dir $WORK)"
exit $fail
