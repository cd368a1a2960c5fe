#!/bin/bash
# Generating the sample scenes at the thesis's size (scale 1) with the real CLI: wall time and
# peak RSS of `cad2sg samples NAME -o X.step --scale 1`, the STEP file's size, and what
# `cad2sg info X.step --json` imports at the default deflection (parts, unique parts,
# triangles drawn) plus its read+tessellate time. Prints a Markdown table. Not a test; the
# issue's target: picker and city under a minute each.
#   bench/samples_generate.sh [CAD2SG] [SCALE|default] [NAMES...]
#   (defaults: build-samples/cli/cad2sg, 1, picker city bigcity boombox f1; "default" = each
#   sample's default scale, as `cad2sg samples --list` prints it)
set -euo pipefail
CAD2SG=${1:-build-samples/cli/cad2sg}; shift || true
SCALE=${1:-1}; shift || true
NAMES=("$@")
[ ${#NAMES[@]} -eq 0 ] && NAMES=(picker city bigcity boombox f1)
[ -x "$CAD2SG" ] || { echo "samples_generate: no cad2sg at $CAD2SG" >&2; exit 2; }
OUT=$(mktemp -d /tmp/cad2sg-samples-bench.XXXXXX)
trap 'rm -rf "$OUT"' EXIT

wall_of() {  # seconds from /usr/bin/time -v's "Elapsed (wall clock)" line
  awk -F': ' '/Elapsed \(wall/ {n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' "$1"
}
rss_of() { awk -F': ' '/Maximum resident/ {printf "%.0f", $2/1024}' "$1"; }

printf "| sample | scale | generate s | peak MB | STEP MB | parts | unique parts | triangles | import s | under 60 s |\n"
printf "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n"
for n in "${NAMES[@]}"; do
  step="$OUT/$n.step"
  scale_args=(--scale "$SCALE")
  shown=$SCALE
  if [ "$SCALE" = default ]; then
    scale_args=()
    shown=$("$CAD2SG" samples "$n" --list --json | python3 -c 'import json,sys; print(json.load(sys.stdin)[0]["default_scale"])')
  fi
  /usr/bin/time -v -o "$OUT/$n.time" "$CAD2SG" samples "$n" -o "$step" "${scale_args[@]}" --seed 1 \
    --no-progress > "$OUT/$n.log" 2>&1 || { echo "| $n | $SCALE | failed: $(tail -1 "$OUT/$n.log") |"; continue; }
  gen=$(wall_of "$OUT/$n.time")
  rss=$(rss_of "$OUT/$n.time")
  mb=$(awk -v b="$(stat -c %s "$step")" 'BEGIN {printf "%.2f", b/1048576}')
  t0=$(date +%s.%N)
  "$CAD2SG" info "$step" --json > "$OUT/$n.json" 2> "$OUT/$n.info.log"
  t1=$(date +%s.%N)
  read -r parts meshes tris < <(python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
print(j["parts"], j["meshes"], j["triangles"])' "$OUT/$n.json")
  imp=$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b-a}')
  ok=$(awk -v g="$gen" 'BEGIN {print (g < 60 ? "yes" : "NO")}')
  printf "| %s | %s | %.2f | %s | %s | %s | %s | %s | %s | %s |\n" "$n" "$shown" "$gen" "$rss" "$mb" \
    "$parts" "$meshes" "$tris" "$imp" "$ok"
done
