#!/bin/bash
# The isolated batch (`cad2sg DIR -o OUT`, worker processes) against the in-process batch
# (`--in-process`, threads in one process, no isolation) and against the stock OpenCASCADE
# pipeline run one process per file (Debian's occt-draw: ReadStep, incmesh, WriteGltf, as in
# bench/step_vs_occt_draw.sh), all with --jobs 2 / two at once and the same absolute
# deflection, on two batches: the corpus's STEP files and a generated batch of small sample
# assemblies (`cad2sg samples` at several seeds and scales). The configurations are
# interleaved in every round; the table shows medians over the rounds and ratios of those
# medians, plus the peak memory per file from the isolated batch's summary. Not a test.
#   [ROUNDS=3] [SAMPLES=300] [GEN_DISTINCT=SAMPLES] [SCALES="0.05 0.1 0.15"] [DEFL=1.0] [CORPUS_MAX_KB=0]
#     bench/batch_bench.sh [CAD2SG]
# CORPUS_MAX_KB > 0 keeps the corpus files up to that size (a shorter run).
set -euo pipefail
CAD2SG=$(realpath "${1:-build/cli/cad2sg}")
ROUNDS=${ROUNDS:-3}
SAMPLES=${SAMPLES:-300}
DEFL=${DEFL:-1.0}
CORPUS=$(realpath "${CAD2SG_CORPUS_DIR:-$(dirname "$0")/../../shared/corpus}")
OUT=$(mktemp -d /tmp/cad2sg-batch-bench.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
now() { date +%s.%N; }

# The corpus batch: the STEP files that convert (bug32314_corrupted is kept: it fails fast).
mkdir -p "$OUT/corpus"
CORPUS_MAX_KB=${CORPUS_MAX_KB:-0}
for f in "$CORPUS"/step/*.st*p; do
  if [ "$CORPUS_MAX_KB" -gt 0 ] && [ "$(stat -c %s "$f")" -gt $((CORPUS_MAX_KB * 1024)) ]; then continue; fi
  ln -s "$f" "$OUT/corpus/"
done
# The generated batch: SAMPLES small assemblies, cycling samples, seeds and scales;
# GEN_DISTINCT < SAMPLES generates that many and copies them round to SAMPLES files (a shorter
# run on a slow machine: the copies are converted like any other file).
GEN_DISTINCT=${GEN_DISTINCT:-$SAMPLES}
mkdir -p "$OUT/gen"
names=(gearbox picker city boombox)
read -r -a scales <<< "${SCALES:-0.05 0.1 0.15}"
t0=$(now)
i=0
while [ "$i" -lt "$GEN_DISTINCT" ]; do
  n=${names[$((i % ${#names[@]}))]}
  s=${scales[$(((i / ${#names[@]}) % ${#scales[@]}))]}
  "$CAD2SG" samples "$n" -o "$OUT/gen/$n-$i.step" --scale "$s" --seed "$i" --no-progress >/dev/null 2>&1 \
    || "$CAD2SG" samples "$n" -o "$OUT/gen/$n-$i.step" --seed "$i" --no-progress >/dev/null
  i=$((i + 1))
done
distinct=("$OUT"/gen/*.step)
while [ "$i" -lt "$SAMPLES" ]; do
  f=${distinct[$((i % ${#distinct[@]}))]}
  cp "$f" "${f%.step}-copy$i.step"
  i=$((i + 1))
done
echo "generated $GEN_DISTINCT sample files, $SAMPLES in the batch ($(du -sh "$OUT/gen" | cut -f1)), in $(python3 -c "print(round($(now)-$t0,1))") s"

stock() {  # stock OpenCASCADE, one occt-draw process per file, two at once
  local dir=$1 dest=$2
  mkdir -p "$dest"
  for f in "$dir"/*; do
    n=$(basename "$f"); n=${n%.*}
    cat > "$dest/$n.tcl" <<TCL
pload XDE MODELING VISUALIZATION OCAFKERNEL
ReadStep D $(realpath "$f")
XGetOneShape s D
incmesh s $DEFL -a 20 -parallel 1
WriteGltf D $dest/$n.glb
exit
TCL
  done
  ls "$dest"/*.tcl | xargs -P 2 -I{} sh -c 'occt-draw -b -f {} >/dev/null 2>&1 || true'
}

declare -A T
for batch in corpus gen; do
  for r in $(seq 1 "$ROUNDS"); do
    for cfg in inproc isolated isolated1 stock; do
      dest="$OUT/out-$batch-$cfg"
      rm -rf "$dest"
      t=$(now)
      case $cfg in
        inproc) "$CAD2SG" "$OUT/$batch"/* -o "$dest" --jobs 2 --deflection "$DEFL" --in-process >/dev/null 2>&1 || true ;;
        isolated) "$CAD2SG" "$OUT/$batch" -o "$dest" --jobs 2 --deflection "$DEFL" \
                    --json "$OUT/$batch-summary.json" >/dev/null 2>&1 || true ;;
        isolated1) "$CAD2SG" "$OUT/$batch" -o "$dest" --jobs 2 --deflection "$DEFL" --worker-files 1 >/dev/null 2>&1 || true ;;
        stock) stock "$OUT/$batch" "$dest" ;;
      esac
      T[$batch-$cfg]="${T[$batch-$cfg]:-} $(python3 -c "print($(now)-$t)")"
    done
  done
done

echo "machine: $(nproc) cores (shared), load: $(uptime | sed 's/.*load average: //'); $ROUNDS rounds, medians"
python3 - "$OUT" "$ROUNDS" <<PY
import json, statistics, sys
out = sys.argv[1]
T = {$(for k in "${!T[@]}"; do printf '"%s": [%s], ' "$k" "$(echo ${T[$k]} | tr ' ' ',')"; done)}
print("| batch | files | in-process s | isolated s | isolated, 1 file/worker s | stock OCCT s | isolation cost | isolated vs stock | peak MB/file median | max |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for b in ("corpus", "gen"):
    m = {c: statistics.median(T[f"{b}-{c}"]) for c in ("inproc", "isolated", "isolated1", "stock")}
    s = json.load(open(f"{out}/{b}-summary.json"))
    rss = [f["peak_rss_mb"] for f in s["files"] if "peak_rss_mb" in f]
    print(f"| {b} | {len(s['files'])} | {m['inproc']:.2f} | {m['isolated']:.2f} | {m['isolated1']:.2f} | {m['stock']:.2f} "
          f"| {100 * (m['isolated'] / m['inproc'] - 1):+.1f} % | {m['stock'] / m['isolated']:.2f}x "
          f"| {statistics.median(rss):.0f} | {max(rss):.0f} |")
    print(f"<!-- {b} rounds: " + ", ".join(f"{c}={T[f'{b}-{c}']}" for c in m) + f"; counts {s['counts']} -->")
PY
