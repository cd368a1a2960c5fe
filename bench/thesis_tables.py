#!/usr/bin/env python3
"""Markdown tables of `cad2sg bench --json` reports (bench/occlusion_tables.sh), with the
ratios the thesis reports: frame rate over vfc (the thesis's "no OC" / "only vfc" baseline),
frame time over the exact oracle and over the box bound (`oracle:box`).

  bench/thesis_tables.py REPORT.json [REPORT.json ...]

Per configuration: median frame ms; "x vfc" = vfc's median / this one's (frame-rate ratio)
and, in brackets, the median over the path frames of vfc's frame / this one's frame on the
same path frame (the configurations run interleaved, so a slow stretch of a shared machine
hits both); "/ oracle", "/ box" = this median over the oracle's / the box bound's; parts drawn,
queries (occluded), query wait and queries saved by avoidance stages, per frame (means).
An `uptime` file beside a report (NAME.uptime, as occlusion_tables.sh writes) is quoted.
"""
import json
import os
import sys


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from auto_vs_best import per_frame_ratio  # noqa: E402  (median over path frames of a / b)


def table(path):
    j = json.load(open(path))
    runs = j["runs"]
    by = {r["cull"]: r for r in runs}
    vfc = by.get("vfc")
    oracle = by.get("vfc,oracle")
    box = by.get("vfc,oracle:box")
    name = os.path.splitext(os.path.basename(path))[0]
    sc = j["scene"]
    size = "x".join(str(v) for v in j["size"])
    out = [f"**{name}**: {os.path.basename(j['file'])}, {sc['triangles']:,} triangles, {sc['parts']:,} parts, "
           f"path {j['path']}, {size}, {j['frames']} frames after {j['warmup_rounds']} warm-up rounds, interleaved"]
    up = os.path.splitext(path)[0] + ".uptime"
    if os.path.exists(up):
        loads = [l.split("load average:")[-1].strip() for l in open(up) if "load average" in l]
        if loads:
            out[0] += f"; load {' / '.join(loads)}"
    out.append("")
    out.append("| cull | frame ms | x vfc (per frame) | / oracle | / box | parts | queries (occluded) | wait ms | saved |")
    out.append("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in runs:
        m = r["frame_ms"]["median"]
        xv = f"{vfc['frame_ms']['median'] / m:.2f} ({per_frame_ratio(vfc['per_frame'], r['per_frame']):.2f})" if vfc else "-"
        xo = f"{m / oracle['frame_ms']['median']:.2f}" if oracle else "-"
        xb = f"{m / box['frame_ms']['median']:.2f}" if box else "-"
        q, qo = r["queries"]["mean"], r["queries_occluded"]["mean"]
        qs = r.get("queries_saved") or {}
        vals = qs.values() if isinstance(qs, dict) else qs
        saved = sum(v["mean"] if isinstance(v, dict) else float(v) for v in vals)
        out.append(f"| {r['cull']} | {m:.2f} | {xv} | {xo} | {xb} | {r['parts']['mean']:.1f} | "
                   f"{q:.1f} ({qo:.1f}) | {r['query_wait_ms']['mean']:.2f} | {saved:.1f} |")
    out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for p in sys.argv[1:]:
        print(table(p))
