#!/usr/bin/env bash
# A first picture of a CAD file, side by side with Debian's F3D 1.3.1 (issue 18):
#   bench/render_vs_f3d.sh [CAD2SG] [REPS] [FILES...]
# For every file, REPS rounds, each round running both tools one after the other (the order
# alternates per round, so a noisy, shared machine hits both alike): `cad2sg render FILE -o
# X.png --size 1024x768` against `f3d --output X.png --resolution 1024,768 FILE`. F3D 1.3.1
# needs an X display even to render to a file: one Xvfb server is started for the whole run
# (its start-up is not charged to F3D). Wall time, CPU time (user + sys, all threads) and peak
# RSS by /usr/bin/time; the table gives medians and the ratios F3D / cad2sg. On a shared,
# overloaded machine the wall time mostly measures the scheduler; CPU time is steadier. cad2sg runs with --allow-partial so that both draw
# what they can (F3D keeps partial geometry silently).
set -u
CAD2SG=${1:-build/cli/cad2sg}
REPS=${2:-3}
shift 2 || true
FILES=("$@")
if [ ${#FILES[@]} -eq 0 ]; then
  FILES=(../shared/corpus/step/*.stp ../shared/corpus/step/*.step ../shared/corpus/iges/*.igs ../shared/corpus/iges/*.iges)
fi
TIMEOUT=${TIMEOUT:-180}
OUT=$(mktemp -d /tmp/render-vs-f3d.XXXXXX)
DISPLAY_NUM=:$(( 90 + RANDOM % 9 ))
Xvfb "$DISPLAY_NUM" -screen 0 1280x1024x24 >/dev/null 2>&1 &
XVFB=$!
trap 'kill $XVFB 2>/dev/null; rm -rf "$OUT"' EXIT
sleep 1

# one TOOL FILE PNG -> "seconds peak_kb user_s sys_s exit"
one() {
  local tool=$1 file=$2 png=$3 t
  if [ "$tool" = cad2sg ]; then
    /usr/bin/time -f "%e %M %U %S" -o "$OUT/time" timeout "$TIMEOUT" "$CAD2SG" render "$file" -o "$png" \
      --size 1024x768 --allow-partial -q >/dev/null 2>&1
  else
    DISPLAY=$DISPLAY_NUM /usr/bin/time -f "%e %M %U %S" -o "$OUT/time" timeout "$TIMEOUT" f3d --output "$png" \
      --resolution 1024,768 "$file" >/dev/null 2>&1
  fi
  local rc=$?
  t=$(grep -E '^[0-9.]+ [0-9]+ [0-9.]+ [0-9.]+$' "$OUT/time" | tail -1)
  echo "${t:-nan 0 nan nan} $rc"
}

median() { sort -g | awk '{a[NR]=$1} END {if (NR==0) print "nan"; else if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }

printf "| file | cad2sg s | F3D s | F3D / cad2sg | cad2sg CPU s | F3D CPU s | CPU ratio | cad2sg MB | F3D MB | exits (cad2sg, F3D) |\n"
printf "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n"
for f in "${FILES[@]}"; do
  [ -f "$f" ] || continue
  : > "$OUT/c"; : > "$OUT/f"; : > "$OUT/cm"; : > "$OUT/fm"; : > "$OUT/cu"; : > "$OUT/fu"
  ce=""; fe=""
  for r in $(seq 1 "$REPS"); do
    order="cad2sg f3d"; [ $((r % 2)) -eq 0 ] && order="f3d cad2sg"
    for tool in $order; do
      read -r s kb us ss rc < <(one "$tool" "$f" "$OUT/$tool.png")
      cpu=$(awk -v a="$us" -v b="$ss" 'BEGIN { print a + b }')
      if [ "$tool" = cad2sg ]; then echo "$s" >> "$OUT/c"; echo "$kb" >> "$OUT/cm"; echo "$cpu" >> "$OUT/cu"; ce=$rc
      else echo "$s" >> "$OUT/f"; echo "$kb" >> "$OUT/fm"; echo "$cpu" >> "$OUT/fu"; fe=$rc; fi
    done
  done
  c=$(median < "$OUT/c"); fs=$(median < "$OUT/f")
  cm=$(median < "$OUT/cm"); fm=$(median < "$OUT/fm")
  cu=$(median < "$OUT/cu"); fu=$(median < "$OUT/fu")
  ratio=$(awk -v a="$fs" -v b="$c" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "n/a" }')
  cratio=$(awk -v a="$fu" -v b="$cu" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "n/a" }')
  printf "| %s | %.2f | %.2f | %s | %.2f | %.2f | %s | %.0f | %.0f | %s, %s |\n" "$(basename "$f")" "$c" "$fs" "$ratio" "$cu" "$fu" "$cratio" \
    "$(awk -v k="$cm" 'BEGIN{print k/1024}')" "$(awk -v k="$fm" 'BEGIN{print k/1024}')" "$ce" "$fe"
done
