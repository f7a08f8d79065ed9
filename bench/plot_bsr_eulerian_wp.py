#!/usr/bin/python3
"""Work-precision of the collisional_eulerian single ball (docs/bsr.md, "collisional_eulerian:
measured"): tau_r's distance to the finest run against the run's wall time, from the summaries
that bench/bsr_eulerian_collisional_rest.sh prints (one file per bsr.method).

  /usr/bin/python3 bench/plot_bsr_eulerian_wp.py bench/results/bsr_eulerian_collisional_rest.txt \
      bench/results/bsr_eulerian_collisional_rest_adams.txt -o docs/figures/bsr_eulerian_wp.png
"""
import argparse
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def runs(path, default_method):
    """(cells per d, rtol, method, tau_r, wall s) per run in one file of summaries."""
    out, head = [], None
    for line in open(path):
        m = re.match(r"## d/(\d+), rtol (\S+?)(?:, (\S+))?$", line.strip())
        if m:
            head = [int(m.group(1)), float(m.group(2)), m.group(3) or default_method, None]
        elif head and line.startswith("rest time tau_r"):
            head[3] = float(line.split("=")[1].split()[0])
        elif head and line.startswith("CVODE:") and head[3] is not None:
            wall = float(re.search(r"wall time ([0-9.e+-]+) s", line).group(1))
            out.append((*head, wall))
            head = None
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    data = [r for f in a.files for r in runs(f, "bdf_band")]
    # The reference: the finest cells at the tightest tolerance with bdf_band.
    ref = min((r for r in data if r[2] == "bdf_band"), key=lambda r: (r[1], -r[0]))
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for method, marker in (("bdf_band", "o"), ("adams", "s")):
        for rtol, colour in ((1e-6, "C0"), (1e-8, "C3")):
            pts = sorted((r for r in data if r[2] == method and r[1] == rtol), key=lambda r: r[0])
            if not pts:
                continue
            err = [max(abs(r[3] / ref[3] - 1), 1e-7) for r in pts]
            ax.plot([r[4] for r in pts], err, marker=marker, color=colour,
                    label=f"{method}, rtol {rtol:g}")
            for r, e in zip(pts, err):
                ax.annotate(f"d/{r[0]}", (r[4], e), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
    ax.set_xscale("log"), ax.set_yscale("log")
    ax.set_xlabel("wall time (s, 2-core sandbox, loaded)")
    ax.set_ylabel(f"|tau_r / {ref[3]:.5f} s - 1|")
    ax.set_title("collisional_eulerian, N = 1, eps = 0.9, A/d = 2\n(the reference run drawn at 1e-7)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.output, dpi=120)
    for r in sorted(data, key=lambda r: (r[2], r[1], r[0])):
        print(f"{r[2]:9s} rtol {r[1]:g} d/{r[0]:<3d} tau_r {r[3]:.5f} s  "
              f"error {abs(r[3] / ref[3] - 1):.1e}  wall {r[4]:.3g} s")


if __name__ == "__main__":
    main()
