#!/usr/bin/python3
"""Plot bench/results/bsr_kernel_sum.txt (build/bench/tapdecay_bsr_kernel_sum): CPU time of one
2D/3D kernel-sum force evaluation against the number of cells, FFT and direct sums, with an
n log n line through the largest FFT point (docs/bsr.md, "2D/3D kernel sums by FFT").

    /usr/bin/python3 bench/bsr_kernel_sum_plot.py [results.txt] [figure.png]
"""
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    rows = []
    header = None
    with open(path) as f:
        for line in f:
            words = line.split()
            if not words or line.startswith("#"):
                if header and rows and line.startswith("#"):
                    break  # the material-window table follows
                continue
            if words[0] == "n":
                header = words
                continue
            if header and len(words) == len(header):
                rows.append(dict(zip(header, (float(w) for w in words))))
    return rows


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else "bench/results/bsr_kernel_sum.txt"
    out = sys.argv[2] if len(sys.argv) > 2 else "docs/figures/bsr_kernel_sum.png"
    rows = read(src)
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    colours = {3.0: "tab:blue", 7.0: "tab:red"}
    for k in sorted({r["K"] for r in rows}):
        sel = [r for r in rows if r["K"] == k]
        c = colours.get(k, "k")
        label = f"K = {int(k)} (d/{4 if k == 3 else 8} cells)"
        cells = [r["cells"] for r in sel]
        ax.loglog(cells, [r["fft_est_s"] for r in sel], "o-", color=c, label=f"FFT, {label}")
        pts = [(r["cells"], r["direct_s"]) for r in sel if not math.isnan(r["direct_s"])]
        ax.loglog(*zip(*pts), "s--", color=c, label=f"direct stencil, {label}")
        pts = [(r["cells"], r["pairwise_s"]) for r in sel if not math.isnan(r["pairwise_s"])]
        if pts:
            ax.loglog(*zip(*pts), "^:", color=c, label=f"pair by pair, {label}")
        # n log n through the largest FFT point (n = cells of the FFT box ~ cells).
        n1, t1 = cells[-1], sel[-1]["fft_est_s"]
        xs = [cells[0], n1]
        ax.loglog(xs, [t1 * x * math.log(x) / (n1 * math.log(n1)) for x in xs], "-", color=c,
                  alpha=0.3, lw=4, label=f"n log n, K = {int(k)}")
    ax.set_xlabel("cells n (3D, n^(1/3) per side)")
    ax.set_ylabel("CPU time of one force evaluation [s]")
    ax.set_title("pure_bsr kernel sum in 3D: FFT against direct sums")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print("wrote", out)


if __name__ == "__main__":
    main()
