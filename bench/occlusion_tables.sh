#!/usr/bin/env bash
# The occlusion-culling tables of issue 12 section 5 (docs/benchmarks-occlusion.md): every
# configuration of a table in ONE `cad2sg bench` run, interleaved frame by frame, so the
# ratios come from the same run on the same (shared, noisy) machine. COMPARE=1 adds
# --compare-to none (reference image, tie-aware pixel diff, oracle wasted/missed parts).
# Usage: bench/occlusion_tables.sh CAD2SG_BINARY OUTDIR [FRAMES] [TABLES] [WARMUP]
#   TABLES: a subset of "t41 t52 t62 tchc tfree tauto t62anim thiz t52h t62h t62animh" (default t41 t52 t62). tchc: picker and bigcity,
#   odt / oq:0 / vfc / oracle against chc++ and hiz; tfree: bigcity seen from straight above
#   (little occluded: the oracle finds 43 % of the parts visible) and synthetic:parts:60 (nothing
#   occluded), odt / chc++ / hiz / auto against vfc. Samples are generated at --scale 1 into
#   OUTDIR and converted to .glb once (the STEP import would dominate every run).
#   tauto: `auto` against every fixed mode on picker orbit, bigcity walk, bigcity from above,
#   synthetic:parts:60 (nothing occluded) and f1anim (moving; the glb plays its animation) -
#   the rows of issue 15's "within 10 % of the best fixed mode"; t62anim: Table 6.2's F1
#   Animation row (vfc / synchronous oq / odt, + auto) on f1anim.
#   thiz: two-phase Hi-Z's pyramid paths (hiz = the faster one for this GL, hiz:gpu = compute
#   shader, hiz:readback = CPU) against odt, vfc and the oracle on picker orbit, bigcity walk
#   and synthetic:parts:60 (nothing occluded) - issue 12's "hiz >= 1.2x odt" row.
#   t52h t62h t62animh: the same tables on the heavy samples, at the thesis's triangle budgets
#   (`samples --detail`, docs/samples.md: f1 9 -> 0.72 M, city 20 -> 4.0 M, picker 2 ->
#   10.8 M, f1anim 9 -> 2.2 M; boombox and bigcity as designed), with the box bound
#   (`oracle:box`: the parts whose query box shows against the final depth) beside the oracle;
#   t62animh adds a chase camera behind the first car (`--path follow`).
#   WARMUP: bench --warmup (default auto).
set -euo pipefail
B=${1:?cad2sg binary}; OUT=${2:?output dir}; FRAMES=${3:-40}; TABLES=${4:-"t41 t52 t62"}; WARMUP=${5:-auto}
mkdir -p "$OUT"; cd "$OUT"
gen() {  # NAME [DETAIL]: NAME.glb (detail 1) or NAME-dDETAIL.glb
  local d=${2:-1} f=$1; [ "$d" = 1 ] || f=$1-d$d
  [ -f "$f.glb" ] && return
  [ -f "$f.step" ] || "$B" samples "$1" --scale 1 --detail "$d" -o "$f.step" --no-progress
  "$B" convert "$f.step" -o "$f.glb" > /dev/null
}
heavy() {  # the thesis's triangle budget for a sample (docs/samples.md)
  case $1 in f1|f1anim) echo 9 ;; city) echo 20 ;; picker) echo 2 ;; *) echo 1 ;; esac
}
hfile() { local d; d=$(heavy "$1"); if [ "$d" = 1 ]; then echo "$1.glb"; else echo "$1-d$d.glb"; fi; }
run() {  # name file path size culls...
  local name=$1 file=$2 path=$3 size=$4; shift 4
  local args=()
  for c in "$@"; do args+=(--cull "$c"); done
  uptime > "$name.uptime"
  "$B" bench "$file" --path "$path" --frames "$FRAMES" --size "$size" --warmup "$WARMUP" \
    ${COMPARE:+--compare-to none} "${args[@]}" --json "$name.json" | tee "$name.txt"
}
top_path() {  # top.json: bigcity from straight above (little occluded)
  gen bigcity
  [ -f top.json ] && return
  "$B" info bigcity.glb --json bigcity.info.json > /dev/null
  python3 - bigcity.info.json > top.json <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))["bounds"]
lo, hi = b["min"], b["max"]
c = [(lo[i] + hi[i]) / 2 for i in range(3)]
h = hi[1] + 1.2 * max(hi[0] - lo[0], hi[2] - lo[2])
keys = [{"eye": [c[0] + dx, h, c[2] + dz], "target": [c[0] + dx, lo[1], c[2] + dz + 1e-3 * h], "fov_y": 50}
        for dx, dz in [(-0.1 * h, 0), (0.1 * h, 0.05 * h), (0, -0.1 * h)]]
print(json.dumps(keys))
PY
}
for t in $TABLES; do
  case $t in
    t41)  # Table 4.1: f1, everything in view (orbit), the chapter-4 tests
      gen f1
      run t41_f1 f1.glb orbit 1140x755 vfc vfc,stencil vfc,zread vfc,oqany vfc,oq vfc,oracle ;;
    t52)  # Tables 5.2-5.5 at 1140x755: no OC, oq, +om, +sdb, +om+sdb, +tc, +tc:aggressive
      for s in picker f1 city; do
        gen $s
        p=orbit; [ $s = city ] && p=walk
        run t52_$s $s.glb $p 1140x755 vfc vfc,oq vfc,odt vfc,chc++ vfc,chc++:sync vfc,hiz vfc,oracle
      done ;;
    t62)  # Table 6.2 at 800x600: vfc / synchronous oq / odt
      for s in boombox f1 picker bigcity; do
        gen $s
        p=orbit; [ $s = bigcity ] && p=walk
        run t62_$s $s.glb $p 800x600 vfc vfc,oq vfc,odt vfc,odt,oqany vfc,chc++ vfc,chc++:sync vfc,hiz vfc,oracle
      done ;;
    tchc)  # CHC++ and Hi-Z against odt, synchronous oq:0, vfc and the oracle (issue 12 targets)
      for s in picker bigcity; do
        gen $s
        p=orbit; [ $s = bigcity ] && p=walk
        run tchc_$s $s.glb $p 800x600 vfc,odt vfc,chc++ vfc,chc++:sync vfc,hiz vfc,auto vfc,oq vfc vfc,oracle
      done ;;
    tfree)  # little occluded: bigcity from straight above (a keyframe path over its box)
      top_path
      run tfree_bigcity bigcity.glb top.json 800x600 vfc vfc,odt vfc,chc++ vfc,chc++:sync vfc,hiz vfc,auto vfc,oracle
      # nothing occluded: a flat field of parts seen from above (synthetic, no file)
      run tfree_parts synthetic:parts:60 orbit 800x600 vfc vfc,odt vfc,chc++ vfc,chc++:sync vfc,hiz vfc,auto vfc,oracle ;;
    tauto)  # auto against the best fixed mode (issue 15): every side of auto and chc++
      for s in picker city bigcity f1anim; do
        gen $s
        p=orbit; [ $s = bigcity ] || [ $s = city ] && p=walk
        run tauto_$s $s.glb $p 800x600 vfc vfc,odt vfc,hiz vfc,chc++ vfc,auto
      done
      top_path
      run tauto_bigcity_top bigcity.glb top.json 800x600 vfc vfc,odt vfc,hiz vfc,chc++ vfc,auto
      run tauto_parts synthetic:parts:60 orbit 800x600 vfc vfc,odt vfc,hiz vfc,chc++ vfc,auto ;;
    thiz)  # Hi-Z's pyramid built by a compute shader or read back, against odt (issue 12)
      for s in picker bigcity; do
        gen $s
        p=orbit; [ $s = bigcity ] && p=walk
        run thiz_$s $s.glb $p 800x600 vfc,odt vfc,hiz vfc,hiz:gpu vfc,hiz:readback vfc vfc,oracle
      done
      run thiz_parts synthetic:parts:60 orbit 800x600 vfc vfc,odt vfc,hiz vfc,hiz:gpu vfc,hiz:readback vfc,oracle ;;
    t52h)  # Tables 5.2-5.5 on the heavy samples
      for s in picker f1 city; do
        gen $s "$(heavy $s)"
        p=orbit; [ $s = city ] && p=walk
        run t52h_$s "$(hfile $s)" $p 1140x755 vfc vfc,oq vfc,oq,om vfc,oq,sdb vfc,oq,om,sdb vfc,oq,tc \
          vfc,oq,om,sdb,tc:aggressive vfc,odt vfc,chc++ vfc,hiz vfc,oracle:box vfc,oracle
      done ;;
    t62h)  # Table 6.2 on the heavy samples
      for s in boombox f1 picker bigcity; do
        gen $s "$(heavy $s)"
        p=orbit; [ $s = bigcity ] && p=walk
        run t62h_$s "$(hfile $s)" $p 800x600 vfc vfc,oq vfc,odt vfc,chc++ vfc,hiz vfc,oracle:box vfc,oracle
      done ;;
    t62animh)  # Table 6.2's F1 Animation row on the heavy f1anim: the orbit (the whole track in
      # view, the cars ~15 px long) and a chase camera behind car 1 (--path follow)
      gen f1anim "$(heavy f1anim)"
      run t62animh_f1anim "$(hfile f1anim)" orbit 800x600 vfc vfc,oq vfc,odt vfc,chc++ vfc,hiz vfc,auto vfc,oracle:box vfc,oracle
      run t62animh_follow "$(hfile f1anim)" follow 800x600 vfc vfc,oq vfc,odt vfc,chc++ vfc,hiz vfc,auto vfc,oracle:box vfc,oracle ;;
    t62anim)  # Table 6.2, F1 Animation row: f1anim plays its animation (in the glb)
      gen f1anim
      run t62anim_f1anim f1anim.glb orbit 800x600 vfc vfc,oq vfc,odt vfc,auto ;;
  esac
done
