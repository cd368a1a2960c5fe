#!/bin/bash
# cad2sg's main job vs the stock OpenCASCADE pipeline (Debian's occt-draw) on the corpus
# assemblies at the same absolute linear deflection (model units, mm here) and 20 degrees.
# Prints per tool: wall time per stage, peak RSS (/usr/bin/time -v), triangles, output size,
# and the ratios. Not a test.
#   [REPEAT=N] bench/step_vs_occt_draw.sh [CAD2SG] [DEFLECTION] [FILES...]
# REPEAT (default 3): each tool runs N times per file in a row, and the run with the
# shortest wall time is shown (its stages, memory and CPU come from that same run).
set -euo pipefail
REPEAT=${REPEAT:-3}
wall_of() { awk -F': ' '/Elapsed \(wall/ {split($2,a,":"); print (length(a)==3? a[1]*3600+a[2]*60+a[3] : a[1]*60+a[2])}' "$1"; }
# best_of NAME CMD...: runs CMD REPEAT times under /usr/bin/time; keeps the fastest run's
# time file as $OUT/NAME.time, its stdout+stderr as $OUT/NAME.log and, if the command
# wrote $OUT/NAME.json, that as well.
best_of() {
  local name=$1; shift
  local best="" best_k=1
  for k in $(seq 1 "$REPEAT"); do
    rm -f "$OUT/$name.json"
    /usr/bin/time -v -o "$OUT/$name.time.$k" "$@" > "$OUT/$name.log.$k" 2>&1 || true
    if [ -f "$OUT/$name.json" ]; then mv "$OUT/$name.json" "$OUT/$name.json.$k"; fi
    local w; w=$(wall_of "$OUT/$name.time.$k")
    if [ -z "$best" ] || python3 -c "import sys; sys.exit(0 if $w < $best else 1)"; then
      best=$w; best_k=$k
    fi
  done
  cp "$OUT/$name.time.$best_k" "$OUT/$name.time"; cp "$OUT/$name.log.$best_k" "$OUT/$name.log"
  if [ -f "$OUT/$name.json.$best_k" ]; then cp "$OUT/$name.json.$best_k" "$OUT/$name.json"; fi
}
CAD2SG=${1:-build-step/cli/cad2sg}; shift || true
DEFL=${1:-1.0}; shift || true
CORPUS=${CAD2SG_CORPUS_DIR:-$(dirname "$0")/../../shared/corpus}
FILES=("$@")
[ ${#FILES[@]} -eq 0 ] && FILES=("$CORPUS/step/as1-oc-214-mat.stp" "$CORPUS/step/as1_motor.step" \
                              "$CORPUS/step/trj4_pm2-ec-214.stp" "$CORPUS/step/bug31670_russian.stp")
OUT=$(mktemp -d /tmp/cad2sg-bench.XXXXXX)
echo "machine: $(nproc) cores, load: $(uptime | sed 's/.*load average: //'); best of $REPEAT runs"
printf "| file | tool | read s | mesh s | write s | total s | user+sys s | peak MB | triangles | output KB |\n"
printf "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
for f in "${FILES[@]}"; do
  n=$(basename "$f"); n=${n%.*}
  # --- stock pipeline
  cat > "$OUT/$n.tcl" <<TCL
pload XDE MODELING VISUALIZATION OCAFKERNEL
set t0 [clock milliseconds]
ReadStep D $f
XGetOneShape s D
set t1 [clock milliseconds]
incmesh s $DEFL -a 20 -parallel 1
set t2 [clock milliseconds]
WriteGltf D $OUT/$n-occt.glb
set t3 [clock milliseconds]
set tri [trinfo s]
regexp {([0-9]+) triangles} \$tri -> ntri
puts "BENCH [expr (\$t1-\$t0)/1000.0] [expr (\$t2-\$t1)/1000.0] [expr (\$t3-\$t2)/1000.0] \$ntri"
exit
TCL
  best_of "$n-occt" occt-draw -b -f "$OUT/$n.tcl"
  read -r _ r m w tri < <(grep '^BENCH' "$OUT/$n-occt.log" || echo "BENCH 0 0 0 0")
  wall=$(wall_of "$OUT/$n-occt.time")
  rss=$(awk -F': ' '/Maximum resident/ {printf "%.0f", $2/1024}' "$OUT/$n-occt.time")
  cpu=$(awk -F': ' '/(User|System) time/ {s+=$2} END {printf "%.2f", s}' "$OUT/$n-occt.time")
  size=$(( $(stat -c %s "$OUT/$n-occt.glb" 2>/dev/null || echo 0) / 1024 ))
  printf "| %s | occt-draw | %s | %s | %s | %s | %s | %s | %s | %s |\n" "$n" "$r" "$m" "$w" "$wall" "$cpu" "$rss" "$tri" "$size"
  o_wall=$wall; o_size=$size; o_cpu=$cpu
  # --- cad2sg (plain, KHR_mesh_quantization, that with triangle strips, Draco)
  for variant in plain quantize strips draco; do
    extra=(); [ $variant = draco ] && extra=(--draco); [ $variant = quantize ] && extra=(--quantize)
    [ $variant = strips ] && extra=(--quantize --strips)
    best_of "$n-$variant" "$CAD2SG" "$f" -o "$OUT/$n-$variant.glb" \
        --deflection "$DEFL" --angular 20 --json "$OUT/$n-$variant.json" "${extra[@]}"
    read -r r m w tri st < <(python3 -c "import json;j=json.load(open('$OUT/$n-$variant.json'));i=j['import'];s=i.get('stage_seconds',{});print(round(i['read_seconds'],2),round(i['tessellate_seconds'],2),round(j['seconds']['write'],2),j['triangles'],','.join('%s=%.2f'%(k,v) for k,v in sorted(s.items())))")
    wall=$(wall_of "$OUT/$n-$variant.time")
    rss=$(awk -F': ' '/Maximum resident/ {printf "%.0f", $2/1024}' "$OUT/$n-$variant.time")
    cpu=$(awk -F': ' '/(User|System) time/ {s+=$2} END {printf "%.2f", s}' "$OUT/$n-$variant.time")
    size=$(( $(stat -c %s "$OUT/$n-$variant.glb") / 1024 ))
    label=$variant; [ $variant = strips ] && label="quantize+strips"
    printf "| %s | cad2sg %s | %s | %s | %s | %s | %s | %s | %s | %s |\n" "$n" "$label" "$r" "$m" "$w" "$wall" "$cpu" "$rss" "$tri" "$size"
    python3 -c "print('|  | ratio occt/cad2sg $label | | | | %.2fx | %.2fx | | | %.2fx |' % ($o_wall/max($wall,1e-3), $o_cpu/max($cpu,1e-3), $o_size/max($size,1)))"
    echo "<!-- $n $variant stages: $st -->"
  done
done
echo "(outputs in $OUT)"
