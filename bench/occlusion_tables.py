#!/usr/bin/env python3
"""Markdown tables from the JSON reports of bench/occlusion_tables.sh.
Usage: occlusion_tables.py REPORT.json [...]  (one table per report, ratios within the report)"""
import json
import sys

for path in sys.argv[1:]:
    with open(path) as f:
        j = json.load(f)
    runs = j["runs"]
    base = runs[0]["frame_ms"]["median"]
    oracle = next((r for r in runs if r["traversal"] == "oracle"), None)
    print(f"\n**{j['file']}**, path {j['path']}, {j['size'][0]}x{j['size'][1]}, {j['frames']} frames "
          f"({j['warmup_rounds']} warm-up rounds, interleaved), {j['scene']['triangles']:,} triangles\n")
    print("| cull | frame ms median (p5-p95) | speedup over first | / oracle | parts drawn | queries | occluded | wait ms | batches | diff px max |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in runs:
        fm = r["frame_ms"]
        orc = f"{fm['median'] / oracle['frame_ms']['median']:.2f}" if oracle else "-"
        dp = r.get("diff_pixels", {}).get("max", "-")
        print(f"| {r['cull']} | {fm['median']:.1f} ({fm['p5']:.1f}-{fm['p95']:.1f}) | {base / fm['median']:.2f} | {orc} | "
              f"{r['parts']['mean']:.0f} | {r['queries']['mean']:.0f} | {r['queries_occluded']['mean']:.0f} | "
              f"{r['query_wait_ms']['mean']:.1f} | {r['batches']['mean']:.1f} | {dp} |")
