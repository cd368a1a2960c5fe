#!/usr/bin/env bash
# Renderer figures on the generated samples (docs/samples-rendering.md): depth complexity from
# 8 orbit views and `cad2sg bench` fps per cull mode with pixel differences against --cull none.
# Usage: bench/render_samples.sh CAD2SG_BINARY OUTDIR [FRAMES] [SIZE] [WARMUP]
# (WARMUP untimed frames per run, default 10: the first run of a process is slow for its first
# ~10 frames on llvmpipe, whatever its cull mode.)
set -euo pipefail
B=${1:?cad2sg binary}; OUT=${2:?output dir}; FRAMES=${3:-60}; SIZE=${4:-1024x768}; WARMUP=${5:-10}
mkdir -p "$OUT"; cd "$OUT"
gen() { [ -f "$1.step" ] || "$B" samples "$2" -o "$1.step" "${@:3}"; }
gen boombox boombox --scale 1
gen f1 f1 --scale 1
gen city city --scale 1
gen picker picker              # default scale (0.2)
gen picker_s1 picker --scale 1 # thesis size, depth complexity only
uptime | tee uptime_start.txt
for s in boombox f1 city picker picker_s1; do
  "$B" depth "$s.step" --up z --views 8 --size 256x192 --json "${s}_depth.json" | tee "${s}_depth.txt"
done
for s in boombox f1 city picker; do
  paths="orbit zoom"; [ "$s" = city ] && paths="orbit zoom walk"
  for p in $paths; do
    "$B" bench "$s.step" --up z --path "$p" --frames "$FRAMES" --size "$SIZE" --warmup "$WARMUP" \
      --cull none --cull vfc --cull vfc,backface --compare-to none --json "${s}_${p}.json" | tee "${s}_${p}.txt"
    uptime | tee -a uptime_runs.txt
  done
done
