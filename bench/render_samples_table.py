#!/usr/bin/env python3
"""Markdown tables from bench/render_samples.sh output: render_samples_table.py OUTDIR"""
import json
import os
import sys

d = sys.argv[1]
samples = ["boombox", "f1", "city", "picker", "picker_s1"]
print("| sample | parts | triangles | depth complexity (covered px) | over all px | max | coverage |")
print("|---|---:|---:|---:|---:|---:|---:|")
for s in samples:
    p = os.path.join(d, f"{s}_depth.json")
    if not os.path.exists(p):
        continue
    j = json.load(open(p))
    sc = j["scene"]
    print(f"| {s} | {sc['parts']:,} | {sc['triangles']:,} | {j['mean_covered']:.2f} | {j['mean_all']:.2f} | "
          f"{j['max']} | {100 * j['coverage']:.1f}% |")
print()
print("| sample | path | cull | frame ms mean ± sd | median | min | fps (median) | fps / none | parts drawn | triangles drawn | diff px max (frames) |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for s in samples:
    for path in ("orbit", "zoom", "walk"):
        p = os.path.join(d, f"{s}_{path}.json")
        if not os.path.exists(p):
            continue
        j = json.load(open(p))
        base = None
        for r in j["runs"]:
            ft = sorted(f["frame_ms"] for f in r["per_frame"])
            med = ft[len(ft) // 2] if len(ft) % 2 else 0.5 * (ft[len(ft) // 2 - 1] + ft[len(ft) // 2])
            fps = 1000.0 / med
            if r["cull"] == "none":
                base = fps
            ratio = f"{fps / base:.2f}" if base else "-"
            dp = r.get("diff_pixels", {})
            print(f"| {s} | {path} | {r['cull']} | {r['frame_ms']['mean']:.1f} ± {r['frame_ms']['stddev']:.1f} | {med:.1f} | {ft[0]:.1f} | "
                  f"{fps:.1f} | {ratio} | {r['parts']['mean']:.0f} | {r['triangles']['mean']:,.0f} | "
                  f"{dp.get('max', '-')} ({dp.get('frames_with_diff', '-')}) |")
