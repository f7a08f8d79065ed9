#!/usr/bin/python3
"""Work against precision of the collisional kernel: the error of tau_r against the CPU time of a
run (one core), from the JSON of bench/bsr_work_precision.cpp (docs/bsr.md, "collisional: how
fast").

    build/bench/tapdecay_bsr_work_precision --kernels collisional --n 20 --eps 0.9 \\
        --amplitude-over-d 2 --nodes 1,2 --methods bdf_band --rtol 1e-4,1e-5,1e-6 ... \\
        --out build/bench/bsr_collisional_wp.json
    /usr/bin/python3 bench/plot_bsr_collisional_wp.py build/bench/bsr_collisional_wp*.json \\
        -o bench/results [--converged TAU] [--target 0.02]

Each JSON is one grid (its scene's `discretisation`: the Lagrangian runs now; an Eulerian
collisional kernel is one more JSON from the same bench with `--discretisation eulerian`, drawn
in the same panel). Per (grid, kernel, N):
  converged   tau_r of the finest node count at the tightest tolerance (the `ref` group; without
              one, of the matrix), or --converged;
  tau_r error |tau_r - converged| / converged, of every `matrix` and `ref` run;
  chaos floor std/mean of tau_r over the `sens` members (tap amplitude changed by k * 1e-9),
              drawn as a band: below it no setting can be judged;
  fastest     the run of least CPU time whose error is <= --target (default 2 %).
Writes OUT/bsr_collisional_wp.png, .md and .json (the runs without their series).
"""
import argparse
import json
import math
import os
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

GRID_STYLE = {"lagrangian": "-", "eulerian": "--"}
METHOD_COLOR = {"bdf_band": "tab:blue", "adams": "tab:red", "bdf_gmres": "tab:green",
                "verlet": "tab:purple"}


def precision_label(x):
    """The precision of a run: CVODE's rtol, or verlet's step dt/t_c (its "rtol" field)."""
    return f"dt/t_c {x['rtol']:g}" if x["method"] == "verlet" else f"{x['rtol']:.0e}"
NODE_MARKER = {1: "o", 2: "s", 4: "^", 8: "v", 16: "D", 32: "P"}


def load(paths):
    runs = []
    for p in paths:
        with open(p) as f:
            d = json.load(f)
        grid = d["scene"].get("discretisation", "lagrangian")
        for r in d["runs"]:
            if r["status"] in ("pending", "running"):
                continue
            r = {k: v for k, v in r.items() if k != "e_over_e0"}
            r["grid"], r["source"], r["scene"] = grid, p, d["scene"]
            runs.append(r)
    return runs


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", nargs="+")
    ap.add_argument("-o", "--out", default="bench/results")
    ap.add_argument("--converged", type=float, default=None,
                    help="the converged tau_r (s), instead of the finest ref run")
    ap.add_argument("--converged-label", default="--converged",
                    help="where the --converged value comes from (printed)")
    ap.add_argument("--target", type=float, default=0.02)
    ap.add_argument("--stem", default="bsr_collisional_wp")
    ap.add_argument("--floor-method", default=None,
                    help="the chaos floor from the members of this method only (default: all)")
    a = ap.parse_args()
    runs = load(a.json)
    groups = defaultdict(list)
    for r in runs:
        groups[(r["kernel"], r["n"])].append(r)
    out = {"target": a.target, "groups": []}
    md = [f"# {', '.join(sorted({k for k, _ in groups}))}: tau_r error against CPU time "
          "(bench/plot_bsr_collisional_wp.py)", "",
          "Sources: " + ", ".join(f"`{p}`" for p in a.json) + ". CPU time: the run's own (its "
          "child process, one core), relaxation and tap; the sandbox is shared (wall times are "
          "longer).", ""]
    fig, axes = plt.subplots(1, len(groups), figsize=(6.4 * len(groups), 4.8), squeeze=False)
    for ax, ((kern, n), rs) in zip(axes[0], sorted(groups.items())):
        ok = [r for r in rs if r["status"] == "ok" and r.get("tau_r") is not None]
        # The reference group; without one, the finest node count's tightest matrix run.
        refs = [r for r in ok if r["group"] == "ref"] or [r for r in ok if r["group"] == "matrix"]
        if a.converged is not None:
            conv, conv_src = a.converged, a.converged_label
        elif refs:
            best = max(refs, key=lambda r: (r["nodes"], -r["rtol"]))
            conv = best["tau_r"]
            conv_src = f"{best['grid']}, {best['nodes']} nodes, {best['method']}, rtol {best['rtol']:g}"
        else:
            conv, conv_src = math.nan, "none"
        sens = [r["tau_r"] for r in ok if r["group"] == "sens"
                and a.floor_method in (None, r["method"])]
        floors = {}  # std/mean of the members of each method, for the table
        for m in sorted({r["method"] for r in ok if r["group"] == "sens"}):
            mem = [r["tau_r"] for r in ok if r["group"] == "sens" and r["method"] == m]
            if len(mem) > 1:
                floors[m] = (float(np.std(mem, ddof=1) / np.mean(mem)), len(mem),
                             float(np.mean(mem)))
        floor = float(np.std(sens, ddof=1) / np.mean(sens)) if len(sens) > 1 else math.nan
        rows = []
        for r in ok:
            if r["group"] == "sens":  # the members set the chaos floor only
                continue
            rows.append({"grid": r["grid"], "method": r["method"], "nodes": r["nodes"],
                         "rtol": r["rtol"], "group": r["group"], "tau_r": r["tau_r"],
                         "cpu_s": r["cpu_s"], "wall_s": r["wall_s"],
                         "steps": r["tap_stats"]["steps"] if "tap_stats" in r else None,
                         "error": abs(r["tau_r"] - conv) / conv})
        failed = [{"grid": r["grid"], "method": r["method"], "nodes": r["nodes"],
                   "rtol": r["rtol"], "status": r["status"], "message": r.get("message", "")}
                  for r in rs if r["status"] != "ok"]
        curves = defaultdict(list)
        for x in rows:
            curves[(x["grid"], x["method"], x["nodes"])].append(x)
        for (grid, meth, nodes), pts in sorted(curves.items()):
            pts.sort(key=lambda x: -x["rtol"])
            ax.plot([x["cpu_s"] for x in pts], [max(x["error"], 1e-6) for x in pts],
                    GRID_STYLE.get(grid, ":"), marker=NODE_MARKER.get(nodes, "x"),
                    color=METHOD_COLOR.get(meth, "k"), ms=5, lw=1,
                    label=f"{grid}, {meth}, {nodes}/particle")
            for x in pts:
                tag = (f"1/{1 / x['rtol']:.0f}" if meth == "verlet"
                       else f"{-math.log10(x['rtol']):.0f}")
                ax.annotate(tag, (x["cpu_s"], max(x["error"], 1e-6)),
                            fontsize=6, xytext=(3, 2), textcoords="offset points")
        ax.axhline(a.target, color="k", ls=":", lw=0.8, label=f"target {a.target:g}")
        ax.axvline(1.0, color="k", ls="-.", lw=0.6, label="1 s")
        if math.isfinite(floor):
            ax.axhspan(1e-6, floor, color="0.85", zorder=0,
                       label=f"chaos floor {floor:.1e} ({len(sens)} members)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU time per run [s] (one core)")
        ax.set_ylabel("|tau_r - tau_conv| / tau_conv")
        ax.set_title(f"{kern}, N = {n}: tau_conv = {conv:.5g} s\n({conv_src})", fontsize=8)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=6)
        fast = [x for x in rows if x["error"] <= a.target]
        best = min(fast, key=lambda x: x["cpu_s"]) if fast else None
        out["groups"].append({"kernel": kern, "n": n, "converged": conv, "converged_from": conv_src,
                              "chaos_floor": floor, "members": sens, "runs": rows,
                              "failed": failed, "fastest": best})
        md += [f"## {kern}, N = {n}", "",
               f"Converged tau_r = {conv:.6g} s ({conv_src}); chaos floor (std/mean over "
               f"{len(sens)} members) {floor:.2e}; by method: " + ", ".join(
                   f"{m} {f:.2e} ({k} members, mean tau_r {mu:.6g} s, error of the mean "
                   f"{abs(mu - conv) / conv:.2e})" for m, (f, k, mu) in floors.items()) + ".", "",
               "| grid | method | nodes | rtol (verlet: dt/t_c) | group | tau_r [s] | error | CPU [s] "
               "| wall [s] | steps |",
               "|---|---|---|---|---|---|---|---|---|---|"]
        for x in sorted(rows, key=lambda x: (x["grid"], x["method"], x["nodes"], -x["rtol"])):
            md.append(f"| {x['grid']} | {x['method']} | {x['nodes']} | {precision_label(x)} | "
                      f"{x['group']} | {x['tau_r']:.6g} | {x['error']:.2e} | {x['cpu_s']:.3f} | "
                      f"{x['wall_s']:.2f} | {x['steps']} |")
        for x in failed:
            md.append(f"| {x['grid']} | {x['method']} | {x['nodes']} | {x['rtol']:.0e} | | "
                      f"{x['status']} | | | | {x['message'][:80]} |")
        md += ["", "Fastest within the target: " + (
            f"{best['grid']}, {best['method']}, {best['nodes']} node(s) per particle, "
            f"{precision_label(best)}: error {best['error']:.2e} in {best['cpu_s']:.3f} CPU-s"
            if best else "none") + ".", ""]
    fig.tight_layout()
    os.makedirs(a.out, exist_ok=True)
    png = os.path.join(a.out, f"{a.stem}.png")
    fig.savefig(png, dpi=110)
    with open(os.path.join(a.out, f"{a.stem}.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(a.out, f"{a.stem}.json"), "w") as f:
        json.dump(out, f, indent=1)
    print(f"wrote {png}, {a.stem}.md, {a.stem}.json in {a.out}")


if __name__ == "__main__":
    main()
