#!/bin/bash
# Heavier samples (`cad2sg samples --detail N`, docs/samples.md): generates each (sample,
# detail) pair at scale 1 with the real CLI, imports it with `cad2sg info --json`, and prints
# one table row per pair: triangles drawn, unique triangles, STEP size, user CPU seconds of the
# generation and of the import (wall times on a shared machine say little).
#   bench/samples_detail.sh [CAD2SG] [OUTDIR] ["NAME DETAIL" ...]
set -euo pipefail
CAD2SG=${1:-build/cli/cad2sg}
OUT=${2:-/tmp/cad2sg-samples-detail}
shift 2 || true
PAIRS=("$@")
[ ${#PAIRS[@]} -eq 0 ] && PAIRS=("city 1" "city 20" "f1 1" "f1 9" "picker 1" "picker 2" "bigcity 1" "bigcity 20")
mkdir -p "$OUT"
echo "| sample | detail | triangles | unique triangles | STEP MB | generate s (user) | import s (user) |"
echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"
for pair in "${PAIRS[@]}"; do
  set -- $pair
  step="$OUT/$1-d$2.step"
  /usr/bin/time -f "%U" -o "$OUT/gen.t" "$CAD2SG" samples "$1" --scale 1 --detail "$2" -o "$step" --no-progress
  /usr/bin/time -f "%U" -o "$OUT/imp.t" "$CAD2SG" info "$step" --json > "$OUT/$1-d$2.json"
  gen=$(tail -1 "$OUT/gen.t"); imp=$(tail -1 "$OUT/imp.t")
  python3 - "$OUT/$1-d$2.json" "$step" "$1" "$2" "$gen" "$imp" <<'PY'
import json, os, sys
j = json.load(open(sys.argv[1]))
mb = os.path.getsize(sys.argv[2]) / 1048576
print("| %s | %s | %s | %s | %.2f | %s | %s |" % (sys.argv[3], sys.argv[4], format(j["triangles"], ","),
      format(j["unique_triangles"], ","), mb, sys.argv[5], sys.argv[6]))
PY
done
