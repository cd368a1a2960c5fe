#!/bin/bash
# STEP text parsing: cad2sg's own Part 21 parser against OpenCASCADE's flex/bison one, same
# binary, same files (--step-parser cad2sg | occt), runs interleaved. Prints per file the
# parse stage (text to OpenCASCADE's StepData model: best of REPEAT), MB/s, the ratio, the
# whole conversion's total, and whether the two glbs are byte-identical. Not a test.
#   [REPEAT=N] bench/step_parse.sh [CAD2SG] [FILES...]
set -euo pipefail
REPEAT=${REPEAT:-5}
CAD2SG=${1:-build/cli/cad2sg}; shift || true
CORPUS=${CAD2SG_CORPUS_DIR:-$(dirname "$0")/../../shared/corpus}
FILES=("$@")
if [ ${#FILES[@]} -eq 0 ]; then
  # AP242 tessellated-only files go to cad2sg's tessellation reader, not to StepData.
  for f in "$CORPUS"/step/*; do
    case "$f" in *tessellat*|*nist_ftc*) continue ;; esac
    FILES+=("$f")
  done
fi
OUT=$(mktemp -d /tmp/cad2sg-parse.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
echo "machine: $(nproc) cores, load: $(uptime | sed 's/.*load average: //'); best of $REPEAT, interleaved"
printf "| file | MB | occt parse s | cad2sg parse s | ratio | occt MB/s | cad2sg MB/s | occt total s | cad2sg total s | same glb |\n"
printf "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n"
for f in "${FILES[@]}"; do
  n=$(basename "$f")
  for k in $(seq 1 "$REPEAT"); do
    for p in occt cad2sg; do
      "$CAD2SG" "$f" -o "$OUT/$p.glb" --step-parser "$p" --json "$OUT/$p.$k.json" -q \
        > /dev/null 2>&1 || true
    done
  done
  python3 - "$f" "$OUT" "$REPEAT" <<'PY'
import json, os, sys, filecmp
f, out, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
mb = os.path.getsize(f) / 1e6
best = {}
for p in ("occt", "cad2sg"):
    runs = []
    for k in range(1, repeat + 1):
        try:
            j = json.load(open(f"{out}/{p}.{k}.json"))
        except (OSError, ValueError):
            continue
        st = j.get("import", {}).get("stage_seconds", {})
        if "parse" in st:
            runs.append((st["parse"], j["seconds"]["total"]))
    best[p] = (min(r[0] for r in runs), min(r[1] for r in runs)) if runs else None
name = os.path.basename(f)
if not best["occt"] or not best["cad2sg"]:
    print(f"| {name} | {mb:.2f} | (failed) | | | | | | | |")
    sys.exit(0)
(po, to), (pc, tc) = best["occt"], best["cad2sg"]
same = os.path.exists(f"{out}/occt.glb") and os.path.exists(f"{out}/cad2sg.glb") and \
    filecmp.cmp(f"{out}/occt.glb", f"{out}/cad2sg.glb", shallow=False)
print(f"| {name} | {mb:.2f} | {po:.3f} | {pc:.3f} | {po / max(pc, 1e-6):.2f}x | "
      f"{mb / max(po, 1e-6):.1f} | {mb / max(pc, 1e-6):.1f} | {to:.2f} | {tc:.2f} | "
      f"{'yes' if same else 'NO'} |")
PY
  rm -f "$OUT"/*.json "$OUT"/*.glb
done
