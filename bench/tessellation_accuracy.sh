#!/bin/bash
# What accuracy costs in time: for each file, mesher and relative linear deflection, the
# main job's tessellation time (best of REPEAT), triangles, output size, and the measured
# distance of the triangles from the B-rep (`--measure-deviation`, a separate run so that
# the measurement does not count in the time). Not a test.
#   [REPEAT=N] bench/tessellation_accuracy.sh [CAD2SG] [FILES...]
set -euo pipefail
CAD2SG=${1:-build/cli/cad2sg}; shift || true
REPEAT=${REPEAT:-3}
CORPUS=${CAD2SG_CORPUS_DIR:-$(dirname "$0")/../../shared/corpus}
FILES=("$@")
[ ${#FILES[@]} -eq 0 ] && FILES=("$CORPUS/step/as1_motor.step" "$CORPUS/step/trj4_pm2-ec-214.stp" \
                              "$CORPUS/step/bug31670_russian.stp")
OUT=$(mktemp -d /tmp/cad2sg-accuracy.XXXXXX)
echo "machine: $(nproc) cores, load: $(uptime | sed 's/.*load average: //'); best of $REPEAT runs"
echo
echo "| file | mesher | relative deflection | triangles | tessellate s | glb KB | max deviation mm | rms deviation mm |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"
for f in "${FILES[@]}"; do
  n=$(basename "$f"); n=${n%.*}
  for d in 0.01 0.003 0.001 0.0003; do
    for algo in delabella watson; do
      best=""
      for k in $(seq 1 "$REPEAT"); do
        "$CAD2SG" "$f" -o "$OUT/$n.glb" --relative --deflection "$d" --mesh-algo "$algo" \
            --json "$OUT/$n.json" > /dev/null 2>&1
        t=$(python3 -c "import json; print(json.load(open('$OUT/$n.json'))['import']['tessellate_seconds'])")
        if [ -z "$best" ] || python3 -c "import sys; sys.exit(0 if $t < $best else 1)"; then
          best=$t; cp "$OUT/$n.json" "$OUT/$n-best.json"
        fi
      done
      "$CAD2SG" "$f" -o "$OUT/$n-m.glb" --relative --deflection "$d" --mesh-algo "$algo" \
          --measure-deviation --json "$OUT/$n-m.json" > /dev/null 2>&1
      python3 - "$OUT/$n-best.json" "$OUT/$n-m.json" "$n" "$algo" "$d" <<'PY'
import json, sys
t = json.load(open(sys.argv[1])); m = json.load(open(sys.argv[2]))
dev = m["import"]["deviation"]
print(f"| {sys.argv[3]} | {sys.argv[4]} | {sys.argv[5]} | {t['triangles']} | "
      f"{t['import']['tessellate_seconds']:.3f} | {t['output_bytes'] // 1024} | "
      f"{dev['max_m'] * 1e3:.4g} | {dev['rms_m'] * 1e3:.3g} |")
PY
    done
  done
done
echo
echo "(outputs in $OUT)"
