#!/usr/bin/env bash
# Peak memory and time of `cad2sg info` on the big hostile inputs of issue 17, interleaved
# and repeated (medians): a STEP file of about 200 MB that is mostly CARTESIAN_POINTs nothing
# references, and assembly chains (glb size linear in the depth). Prints a table.
#   bench/hostile_memory.sh BUILD_DIR [REPEATS] [OLD_CAD2SG]
# OLD_CAD2SG: another cad2sg binary to compare with (e.g. a build of main), run in the same
# loop. Inputs go to $TMPDIR/cad2sg-hostile-bench (about 220 MB).
set -euo pipefail
build=$1; reps=${2:-3}; old=${3:-}
src=$(cd "$(dirname "$0")/.." && pwd)
dir=${TMPDIR:-/tmp}/cad2sg-hostile-bench
mkdir -p "$dir"
[ -f "$dir/step_points_200mb.step" ] || \
  python3 "$src/tests/scripts/hostile_inputs.py" "$dir" step_points_200mb step_chain_1000 step_chain_2000 step_chain_4000
bins=("$build/cli/cad2sg")
[ -n "$old" ] && bins+=("$old")
measure() {  # bin file -> "seconds peak_kb glb_bytes"
  local out="$dir/out.glb"
  rm -f "$out"
  /usr/bin/time -f "%e %M" -o "$dir/time.txt" "$1" "$2" -o "$out" -q >/dev/null 2>&1 || true
  echo "$(cat "$dir/time.txt" | tail -1) $(stat -c %s "$out" 2>/dev/null || echo 0)"
}
printf "%-26s %-8s %10s %12s %12s %12s\n" file binary "size MB" "median s" "peak MB" "glb bytes"
for f in step_points_200mb step_chain_1000 step_chain_2000 step_chain_4000; do
  path="$dir/$f.step"
  declare -A t m g
  for ((r = 0; r < reps; ++r)); do
    for i in "${!bins[@]}"; do
      read -r s kb glb <<<"$(measure "${bins[$i]}" "$path")"
      t[$i]+="$s "; m[$i]+="$kb "; g[$i]=$glb
    done
  done
  for i in "${!bins[@]}"; do
    med() { tr ' ' '\n' | grep -v '^$' | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
    name=$([ "$i" = 0 ] && echo this || echo old)
    printf "%-26s %-8s %10.1f %12s %12d %12s\n" "$f" "$name" "$(echo "$(stat -c %s "$path") / 1000000" | bc -l)" \
      "$(echo "${t[$i]}" | med)" "$(( $(echo "${m[$i]}" | med) / 1024 ))" "${g[$i]}"
  done
  unset t m g
done
