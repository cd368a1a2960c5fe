#!/usr/bin/env python3
"""Plots of a `cad2sg study` directory: reads DIR/results.json, writes DIR/plots/*.png and
*.svg and DIR/plots/plots.json (the list report.html embeds). Run by the study command; can
be run by hand after installing python3-matplotlib:  python3 scripts/study_plots.py DIR

Exit codes: 0 plots written, 2 unusable DIR, 3 matplotlib missing."""
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("study_plots: matplotlib is not installed (Debian: apt-get install python3-matplotlib)",
          file=sys.stderr)
    sys.exit(3)

plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "svg.hashsalt": "cad2sg",
                     "svg.fonttype": "none"})


def grid(n, w=4.2, h=3.2):
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    # One panel is drawn wider: the figure's title must fit.
    fig, axes = plt.subplots(rows, cols, figsize=(max(w * cols, 7.0), h * rows), squeeze=False)
    flat = [a for r in axes for a in r]
    for a in flat[n:]:
        a.set_visible(False)
    return fig, flat[:n]


def uniq(seq):
    out = []
    for x in seq:
        if x not in out:
            out.append(x)
    return out


class Out:
    def __init__(self, d):
        self.dir = os.path.join(d, "plots")
        os.makedirs(self.dir, exist_ok=True)
        self.items = []

    def save(self, fig, name, title):
        fig.suptitle(title)
        fig.tight_layout()
        for ext in ("png", "svg"):
            tmp = os.path.join(self.dir, f".{name}.tmp.{ext}")
            fig.savefig(tmp, dpi=90, format=ext, metadata={"Date": None} if ext == "svg" else None)
            os.replace(tmp, os.path.join(self.dir, f"{name}.{ext}"))
        plt.close(fig)
        self.items.append({"png": f"{name}.png", "svg": f"{name}.svg", "title": title})

    def finish(self):
        tmp = os.path.join(self.dir, ".plots.json.tmp")
        with open(tmp, "w") as f:
            json.dump(self.items, f, indent=1)
        os.replace(tmp, os.path.join(self.dir, "plots.json"))


def structure_plots(res, out):
    rows = res["rows"]
    scenes = uniq(r["scene"] for r in rows)
    configs = uniq((r["cull"], r["path"]) for r in rows)
    structs = uniq(r["structure"] for r in rows)
    # 1. fps by structure per culling mode: the Table 6.4 picture.
    fig, axes = grid(len(scenes))
    width = 0.8 / max(1, len(configs))
    for ax, sc in zip(axes, scenes):
        for k, (cu, p) in enumerate(configs):
            xs, ys, lo, hi = [], [], [], []
            for i, st in enumerate(structs):
                r = next((r for r in rows if r["scene"] == sc and r["structure"] == st and r["cull"] == cu
                          and r["path"] == p), None)
                if not r:
                    continue
                xs.append(i + (k - (len(configs) - 1) / 2) * width)
                ys.append(r["fps"])
                # Whiskers: the slowest and fastest repeat (fps of each repeat's median frame).
                rep = [1000.0 / m for m in r.get("frame_ms_repeat_medians", []) if m > 0] or [r["fps"]]
                lo.append(max(0.0, r["fps"] - min(rep)))
                hi.append(max(0.0, max(rep) - r["fps"]))
            ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, label=f"{cu} / {p}")
        ax.set_xticks(range(len(structs)))
        ax.set_xticklabels(structs, rotation=35, ha="right")
        ax.set_ylabel("fps (median; whiskers: slowest / fastest repeat)")
        ax.set_title(sc)
        ax.legend(fontsize=7)
    out.save(fig, "fps_by_structure", "fps by graph structure per culling mode (cf. thesis Table 6.4)")

    # 2. nodes visited vs hierarchy depth.
    fig, axes = grid(len(configs))
    for ax, (cu, p) in zip(axes, configs):
        for sc in scenes:
            rs = [r for r in rows if r["scene"] == sc and r["cull"] == cu and r["path"] == p]
            ax.plot([r["depth"] for r in rs], [max(1.0, r["nodes_visited"]) for r in rs], "o", label=sc)
            for r in rs:
                ax.annotate(r["structure"], (r["depth"], max(1.0, r["nodes_visited"])), fontsize=6,
                            xytext=(3, 2), textcoords="offset points")
        ax.set_yscale("log")
        ax.set_xlabel("hierarchy depth")
        ax.set_ylabel("nodes visited per frame")
        ax.set_title(f"{cu} / {p}")
        ax.legend(fontsize=7)
    out.save(fig, "nodes_visited_vs_depth", "Nodes visited per frame vs hierarchy depth")

    # 3. cull vs draw vs finish, stacked.
    panels = [(sc, cu, p) for sc in scenes for (cu, p) in configs]
    fig, axes = grid(len(panels))
    for ax, (sc, cu, p) in zip(axes, panels):
        rs = [next((r for r in rows if r["scene"] == sc and r["structure"] == st and r["cull"] == cu
                    and r["path"] == p), None) for st in structs]
        rs = [r for r in rs if r]
        x = range(len(rs))
        c = [r["cull_ms_median"] for r in rs]
        d = [r["draw_ms_median"] for r in rs]
        f = [max(0.0, r["finish_ms_median"]) for r in rs]
        ax.bar(x, c, label="cull (CPU)")
        ax.bar(x, d, bottom=c, label="draw (CPU)")
        ax.bar(x, f, bottom=[a + b for a, b in zip(c, d)], label="glFinish wait")
        ax.set_xticks(list(x))
        ax.set_xticklabels([r["structure"] for r in rs], rotation=35, ha="right")
        ax.set_ylabel("ms per frame (medians)")
        ax.set_title(f"{sc}: {cu} / {p}")
        ax.legend(fontsize=7)
    out.save(fig, "cull_vs_draw", "Cull vs draw time per frame, stacked")


def culling_plots(res, out):
    rows = res["rows"]
    scenes = uniq((r["scene"], r["path"]) for r in rows)
    fig, axes = grid(len(scenes))
    for ax, (sc, p) in zip(axes, scenes):
        rs = [r for r in rows if r["scene"] == sc and r["path"] == p]
        for cons, mk, lab in ((True, "s", "conservative"), (False, "o", "aggressive")):
            sel = [r for r in rs if r["conservative"] == cons]
            ax.plot([r["diff_pixels_mean"] for r in sel], [r["frame_ms_median"] for r in sel], mk, label=lab)
            for r in sel:
                ax.annotate(r["cull"].replace("vfc,", ""), (r["diff_pixels_mean"], r["frame_ms_median"]),
                            fontsize=6, xytext=(3, 2), textcoords="offset points")
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_xlabel("differing pixels per frame vs none (mean)")
        ax.set_ylabel("frame time, ms (median)")
        ax.set_title(f"{sc} / {p}")
        ax.legend(fontsize=7)
    out.save(fig, "frame_time_vs_error", "Frame time vs image error per culling mode")

    fig, axes = grid(len(scenes))
    for ax, (sc, p) in zip(axes, scenes):
        rs = [r for r in rows if r["scene"] == sc and r["path"] == p]
        ax.plot([r["parts_culled_beyond_ref"] for r in rs], [r["fps_ratio_to_ref"] for r in rs], "o")
        for r in rs:
            ax.annotate(r["cull"].replace("vfc,", ""), (r["parts_culled_beyond_ref"], r["fps_ratio_to_ref"]),
                        fontsize=6, xytext=(3, 2), textcoords="offset points")
        ax.axhline(1.0, color="grey", lw=0.8)
        ax.set_xlabel(f"parts per frame culled beyond {rs[0]['reference'] if rs else 'ref'}")
        ax.set_ylabel(f"fps / {rs[0]['reference'] if rs else 'ref'}")
        ax.set_title(f"{sc} / {p}")
    out.save(fig, "speedup_vs_parts_cut", "Speed-up vs parts culled beyond the conservative reference")


def tessellation_plots(res, out):
    rows = res["rows"]
    files = uniq(r["file"] for r in rows)
    meshers = uniq(r["mesher"] for r in rows)
    marks = {m: mk for m, mk in zip(meshers, "os^v")}

    def panel(xkey, xlabel, name, title, front_key=None):
        fig, axes = grid(len(files))
        for ax, f in zip(axes, files):
            rs = [r for r in rows if r["file"] == f]
            for m in meshers:
                sel = [r for r in rs if r["mesher"] == m]
                ax.plot([r[xkey] for r in sel], [r["deviation_max_m"] * 1e3 for r in sel], marks[m], label=m)
            over = [r for r in rs if r["exceeds_requested"]]
            if over:
                ax.plot([r[xkey] for r in over], [r["deviation_max_m"] * 1e3 for r in over], "x", color="red",
                        ms=10, label="measured > requested")
            # Pareto front of (x, error), lower-left.
            pts = sorted((r[xkey], r["deviation_max_m"] * 1e3) for r in rs)
            front, best = [], float("inf")
            for x, y in pts:
                if y < best:
                    front.append((x, y))
                    best = y
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="k", lw=0.8,
                    label="Pareto front")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("max deviation from B-rep, mm")
            ax.set_title(f)
            ax.legend(fontsize=7)
        out.save(fig, name, title)

    panel("tessellate_s_median", "tessellation time, s (median)", "pareto_error_vs_tessellation",
          "Error vs tessellation time: Pareto front")
    panel("frame_ms_median", "frame time of the result, ms (median)", "pareto_error_vs_frame_time",
          "Error vs frame time of rendering the result: Pareto front")
    panel("triangles", "triangles", "error_vs_triangles", "Error vs triangles")


def main():
    if len(sys.argv) != 2:
        print("usage: study_plots.py STUDY_DIR", file=sys.stderr)
        return 2
    d = sys.argv[1]
    try:
        with open(os.path.join(d, "results.json")) as f:
            res = json.load(f)
    except (OSError, ValueError) as e:
        print(f"study_plots: {d}/results.json: {e}", file=sys.stderr)
        return 2
    out = Out(d)
    kind = res.get("study")
    if not res.get("rows"):
        out.finish()
        return 0
    if kind == "structure":
        structure_plots(res, out)
    elif kind == "culling":
        culling_plots(res, out)
    elif kind == "tessellation":
        tessellation_plots(res, out)
    else:
        print(f"study_plots: unknown study kind {kind!r}", file=sys.stderr)
        return 2
    out.finish()
    return 0


if __name__ == "__main__":
    sys.exit(main())
