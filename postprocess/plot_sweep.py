#!/usr/bin/python3
"""Figures 2-4 of Windows-Yule, Blackmore & Rosato (PRE 96, 042902, 2017) from tapdecay sweeps.

fig2  (one PNG per results file, OUTDIR/<tag>_fig2.png): rest time tau_r against N per data set;
      ensemble means with the standard error of the mean as error bars, the theory of Sec. III
      (Eq. 5 with beta = 1, launch at v_peak: /points/theory_tau_r) dashed, and the same theory
      with the measured mean launch speed (/points/theory_tau_r_launch) dotted, in the set's colour.
fig3  (all files together, OUTDIR/fig3.png): the collapse tau' = (tau_r - gamma)/alpha against N
      on log-log axes with the 1/N line; (a) with the theory's alpha, gamma (launch at v_peak),
      (b) with alpha, gamma for the measured launch speed.
fig4  (all files together, OUTDIR/fig4.png): [(tau_r - gamma)/alpha]^(1/beta) against N with
      beta the mean of the fitted per-set betas of all files (or --beta), against 1/N; panels as
      in fig3.
Points with tau_r <= gamma cannot be drawn on a log axis; they are left out and counted in a
note on the figure, as are points none of whose ensemble members came to rest.

<tag> is the name of the folder holding results.h5 (or the file's stem if it has another name).

Sample runs:
    postprocess/plot_sweep.py runs/fig2a/results.h5 runs/fig2b/results.h5 -o runs/figures
    postprocess/plot_sweep.py runs/fig2a/results.h5 -o out --figures fig2
"""

import argparse
import math
import os

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

import tdio
import tdplot
import tdtheory
from tdplot import plt

FIGURES = ("fig2", "fig3", "fig4")
BASE_COLS = ("point", "set", "n_particles", "n_members", "n_at_rest", "tau_r_mean",
             "tau_r_sem")
NEEDS = {
    # fig2 also uses theory_alpha, theory_gamma when present, for a smooth theory curve
    "fig2": BASE_COLS + ("theory_tau_r", "theory_tau_r_launch"),
    "fig3": BASE_COLS + ("theory_alpha", "theory_gamma", "theory_alpha_launch",
                         "theory_gamma_launch"),
    "fig4": BASE_COLS + ("theory_alpha", "theory_gamma", "theory_alpha_launch",
                         "theory_gamma_launch"),
}
FIT_COLS = ("set", "label", "beta", "converged")
N_LABEL = r"number of particles, $N$"


# ----------------------------------------------------------------------------- data sets

class DataSet:
    """The points of one data set (one /points 'set' of one file), sorted by N."""

    def __init__(self, file_index, tag, set_id, label, rows, index, n_failed=0):
        self.n_failed = n_failed  # points left out: every member failed, N unknown
        self.file_index = file_index
        self.tag = tag
        self.set_id = set_id
        self.label = label
        self.rows = rows  # dict column -> array, sorted by N
        self.colour = tdplot.colour(index)
        self.marker = tdplot.marker(index)

    def col(self, key):
        return np.asarray(self.rows[key], dtype=float)


def label_from_columns(points, sel, keys):
    """'eps=0.98, A/d=2'-style label for a set without a /fits row, from the swept keys."""
    parts = []
    for key in keys:
        col = key.rsplit(".", 1)[-1]
        if col == "n_particles" or col not in points:
            continue
        vals = np.asarray(points[col][sel], dtype=float)
        vals = np.unique(vals[np.isfinite(vals)])
        if vals.size == 0:
            continue
        symbol, unit = tdplot.KEY_COLUMNS.get(col, (col.replace("_", " "), ""))
        parts.append(f"{symbol} = {tdplot.fmt_num(vals[0])}{unit}")
    return ", ".join(parts)


def build_sets(results_list, tags):
    sets = []
    for fi, (res, tag) in enumerate(zip(results_list, tags)):
        pts = res["points"]
        fit_labels = {int(r["set"]): str(r["label"]) for r in tdio.fit_rows(res)
                      if "label" in r and "set" in r}
        keys = tdio.swept_keys(res)
        set_col = np.asarray(pts["set"], dtype=np.int64)
        n_col = np.asarray(pts["n_particles"], dtype=float)
        for sid in np.unique(set_col):
            in_set = set_col == sid
            # a point whose members all failed has NaN parameters (N included): count, don't draw
            sel = in_set & np.isfinite(n_col)
            n_failed = int(np.sum(in_set & ~np.isfinite(n_col)))
            order = np.argsort(n_col[sel], kind="stable")
            rows = {k: np.asarray(v)[sel][order] for k, v in pts.items()
                    if not k.startswith("_")}
            if int(sid) in fit_labels:
                label = tdplot.pretty_label(fit_labels[int(sid)])
            else:
                label = label_from_columns(pts, in_set, keys) or f"set {int(sid)}"
            sets.append(DataSet(fi, tag, int(sid), label, rows, len(sets), n_failed))
    return sets


def fixed_parameters(points):
    """Title text for the parameters that are the same for every point of a file."""
    parts = []
    for col in ("restitution", "amplitude_over_d", "frequency"):
        if col in points:
            vals = np.asarray(points[col], dtype=float)
            vals = np.unique(vals[np.isfinite(vals)])  # points whose members all failed: NaN
            if vals.size == 1:
                symbol, unit = tdplot.KEY_COLUMNS[col]
                parts.append(f"{symbol} = {tdplot.fmt_num(vals[0])}{unit}")
    return ", ".join(parts)


# ----------------------------------------------------------------------------- axes helpers

def _g(x, _pos=None):
    return f"{x:g}"


def log_axis_labels(ax, which="both"):
    """Label log axes with plain numbers at 1, 2, 5 x 10^k where they span < 3 decades."""
    for name in ("x", "y") if which == "both" else (which,):
        axis = ax.xaxis if name == "x" else ax.yaxis
        lo, hi = ax.get_xlim() if name == "x" else ax.get_ylim()
        if lo <= 0 or hi <= 0:
            continue
        decades = math.log10(hi / lo)
        if decades < 3.2 and 1e-3 <= lo and hi <= 1e5:
            axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(FuncFormatter(_g))
            axis.set_minor_formatter(NullFormatter())


def clip_lower(y, err):
    """Error bar lengths that stay above zero on a log axis."""
    err = np.where(np.isfinite(err), err, 0.0)
    return np.vstack([np.minimum(err, 0.9 * y), err])


def measured(ds):
    """N, mean tau_r, sem, and masks for the points with a measured mean."""
    n = ds.col("n_particles")
    tau = ds.col("tau_r_mean")
    sem = ds.col("tau_r_sem")
    ok = np.isfinite(tau) & (ds.col("n_at_rest") > 0)
    return n, tau, sem, ok


def member_text(sets):
    members = np.concatenate([ds.col("n_members") for ds in sets]) if sets else np.array([])
    members = members[np.isfinite(members)]
    if members.size == 0:
        return ""
    lo, hi = int(members.min()), int(members.max())
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


# ----------------------------------------------------------------------------- fig2

def theory_curve(ds):
    """A smooth theory tau_r(N) for the set, if /points' theory_tau_r is alpha/N + gamma with
    one alpha and gamma for the whole set; else None (the caller joins the points)."""
    if "theory_alpha" not in ds.rows or "theory_gamma" not in ds.rows:
        return None
    n = ds.col("n_particles")
    a, g, t = ds.col("theory_alpha"), ds.col("theory_gamma"), ds.col("theory_tau_r")
    if n.size < 2 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(g))):
        return None
    if not (np.allclose(a, a[0], rtol=1e-9) and np.allclose(g, g[0], rtol=1e-9)):
        return None
    if not np.allclose(tdtheory.rest_time_model(n, a[0], 1.0, g[0]), t, rtol=1e-6):
        return None
    nn = np.geomspace(n.min(), n.max(), 200)
    return nn, tdtheory.rest_time_model(nn, a[0], 1.0, g[0])


def without_fixed(label, fixed):
    """Drop the parts of a set label ('a, b') that the title already gives as fixed."""
    parts = [p.strip() for p in label.split(",")]
    fixed_parts = {p.strip() for p in fixed.split(",")} if fixed else set()
    kept = [p for p in parts if p not in fixed_parts]
    return ", ".join(kept) if kept else label


def fig2(res, tag, sets, out):
    tdplot.setup()
    fixed = fixed_parameters(res["points"])
    fig, ax = plt.subplots(figsize=(7.6, 5.0))
    n_missing = n_partial = 0
    n_failed = sum(ds.n_failed for ds in sets)
    ally = []
    for ds in sets:
        n, tau, sem, ok = measured(ds)
        n_missing += int(np.sum(~ok))
        n_partial += int(np.sum(ok & (ds.col("n_at_rest") < ds.col("n_members"))))
        curve = theory_curve(ds)
        th = ds.col("theory_tau_r")
        if curve is not None:
            ax.plot(*curve, color=ds.colour, ls="--", lw=1.3, zorder=2)
            ally.extend(curve[1])
        else:
            good = np.isfinite(th)
            ax.plot(n[good], th[good], color=ds.colour, ls="--", lw=1.3, zorder=2)
            ally.extend(th[good])
        thl = ds.col("theory_tau_r_launch")
        good = np.isfinite(thl)
        ax.plot(n[good], thl[good], color=ds.colour, ls=":", lw=1.6, zorder=2)
        ally.extend(thl[good])
        if ok.any():
            ax.errorbar(n[ok], tau[ok], yerr=clip_lower(tau[ok], sem[ok]), fmt=ds.marker,
                        color=ds.colour, mfc="white", mew=1.3, ms=6, capsize=2.5, lw=1.0,
                        ls="none", zorder=3, label=without_fixed(ds.label, fixed))
            ally.extend(tau[ok])
    # log-log as in the paper: tau_r falls as alpha/N towards the plateau gamma, N spans more than
    # a decade and gamma grows with A, so sets of different A/d differ by up to a factor 50 in
    # tau_r; a log tau_r axis keeps every set readable and shows the approach to the plateau.
    ax.set_xscale("log")
    ax.set_yscale("log")
    allx = np.concatenate([ds.col("n_particles") for ds in sets] + [np.array([])])
    allx = allx[np.isfinite(allx) & (allx > 0)]
    if allx.size:
        ax.set_xlim(allx.min() / 1.15, allx.max() * 1.15)
    lim = tdplot.log_limits(ally, pad=1.25)
    if lim:
        ax.set_ylim(*lim)
    log_axis_labels(ax)
    ax.set_xlabel(N_LABEL)
    ax.set_ylabel(r"rest time, $\tau_r$ (s)")
    ax.set_title(f"{tag}: rest time against column height" + (f"  ({fixed})" if fixed else ""))

    leg_sets = ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                         title="data set", title_fontsize=9)
    ax.add_artist(leg_sets)
    members = member_text(sets)
    proxies = [
        Line2D([], [], color="0.2", marker="o", mfc="white", ls="none",
               label=("DEM: one run per point" if members == "1" else
                      "DEM: mean $\\pm$ s.e.m." + (f"\n({members} members)" if members else ""))),
        Line2D([], [], color="0.2", ls="--", lw=1.3,
               label="theory, Eq. (5) with $\\beta = 1$,\nlaunch at $v_\\mathrm{peak}$"),
        Line2D([], [], color="0.2", ls=":", lw=1.6,
               label="theory with the measured\nlaunch speed"),
    ]
    ax.legend(handles=proxies, loc="lower left", bbox_to_anchor=(1.02, 0.0), borderaxespad=0.0,
              fontsize=8.5)
    notes = []
    if n_failed:
        notes.append(f"{n_failed} point(s) whose members all failed not shown")
    if n_missing:
        notes.append(f"{n_missing} point(s) with no member at rest not shown")
    if n_partial:
        notes.append(f"{n_partial} point(s): mean over the members at rest only")
    if notes:
        tdplot.note(ax, "\n".join(notes), loc="lower left")
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)


# ----------------------------------------------------------------------------- fig3 / fig4

def rescaled(ds, alpha_key, gamma_key, power=1.0):
    """N, y = [(tau_r - gamma)/alpha]^power, yerr, and counts of (not at rest, tau_r <= gamma)."""
    n, tau, sem, ok = measured(ds)
    alpha = ds.col(alpha_key)
    gamma = ds.col(gamma_key)
    x = (tau - gamma) / alpha
    valid = ok & np.isfinite(alpha) & (alpha > 0) & np.isfinite(gamma)
    pos = valid & (x > 0)
    n_dropped = int(np.sum(valid & ~pos))
    n_nan = int(np.sum(~valid))
    y = np.full_like(x, np.nan)
    yerr = np.full_like(x, np.nan)
    y[pos] = x[pos] ** power
    # error propagated from the s.e.m. of tau_r: d y = power * y / x * sem / alpha
    yerr[pos] = power * y[pos] / x[pos] * sem[pos] / alpha[pos]
    return n, y, yerr, pos, n_dropped, n_nan


def collapse_panel(ax, sets, alpha_key, gamma_key, power, ref_lines, multi):
    n_drop = n_nan = n_tot = 0
    ally = []
    allx = []
    for ds in sets:
        n, y, yerr, pos, d, nn = rescaled(ds, alpha_key, gamma_key, power)
        n_drop += d
        n_nan += nn + ds.n_failed
        n_tot += n.size + ds.n_failed
        allx.extend(n)
        if pos.any():
            ax.errorbar(n[pos], y[pos], yerr=clip_lower(y[pos], yerr[pos]), fmt=ds.marker,
                        color=ds.colour, mfc="white", mew=1.2, ms=5.5, capsize=2, lw=0.9,
                        ls="none", zorder=3, label=f"{ds.tag}: {ds.label}" if multi else ds.label)
            ally.extend(y[pos])
    ax.set_xscale("log")
    ax.set_yscale("log")
    allx = np.asarray(allx, dtype=float)
    allx = allx[np.isfinite(allx) & (allx > 0)]
    if allx.size:
        ax.set_xlim(allx.min() / 1.2, allx.max() * 1.2)
    nn = np.geomspace(*ax.get_xlim(), 100)
    for exponent, style, label in ref_lines:
        ax.plot(nn, nn ** -exponent, zorder=2, label=label, **style)
        ally.extend(nn ** -exponent)
    lim = tdplot.log_limits(ally, pad=1.4)
    if lim:
        ax.set_ylim(*lim)
    ax.set_xlabel(N_LABEL)
    notes = []
    if n_drop:
        notes.append(f"{n_drop} of {n_tot} points with $\\tau_r \\leq \\gamma$ omitted")
    if n_nan:
        notes.append(f"{n_nan} of {n_tot} points with no member at rest (or no theory) omitted")
    if notes:
        tdplot.note(ax, "\n".join(notes), loc="lower left")
    return lim


def collapse_figure(sets, out, power, ylabel, suptitle, ref_lines):
    tdplot.setup()
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.0), sharey=True,
                             gridspec_kw=dict(wspace=0.06))
    panels = [
        ("theory_alpha", "theory_gamma",
         r"(a) theory $\alpha$, $\gamma$: launch at $v_\mathrm{peak}$ (Eqs. 7, 15)"),
        ("theory_alpha_launch", "theory_gamma_launch",
         r"(b) $\alpha$, $\gamma$ with the measured launch speed"),
    ]
    multi = len({ds.file_index for ds in sets}) > 1  # then legend labels name the file
    lims = []
    for ax, (ak, gk, title) in zip(axes, panels):
        lims.append(collapse_panel(ax, sets, ak, gk, power, ref_lines, multi))
        ax.set_title(title)
    lims = [lim for lim in lims if lim]
    if lims:  # sharey: the union of both panels' ranges
        axes[0].set_ylim(min(lo for lo, _ in lims), max(hi for _, hi in lims))
    for ax in axes:
        log_axis_labels(ax)
    axes[0].set_ylabel(ylabel)
    handles, labels = axes[0].get_legend_handles_labels()
    h2, l2 = axes[1].get_legend_handles_labels()
    for h, l in zip(h2, l2):
        if l not in labels:
            handles.append(h)
            labels.append(l)
    axes[1].legend(handles, labels, loc="upper left", bbox_to_anchor=(1.03, 1.0),
                   borderaxespad=0.0, fontsize=8.5)
    fig.suptitle(suptitle, y=0.995, fontsize=11)
    fig.savefig(out, bbox_inches="tight")
    ylim = axes[0].get_ylim()
    plt.close(fig)
    return ylim


def fig3(sets, beta, out):
    ref = [(1.0, dict(color="black", lw=1.4, ls="-"), r"$1/N$ (theory, $\beta = 1$)")]
    if beta is not None and np.isfinite(beta["mean"]):
        ref.append((beta["mean"], dict(color="0.45", lw=1.2, ls="--"),
                    rf"$N^{{-\bar\beta}}$, fitted $\bar\beta$ = {beta['mean']:.3f}"))
    return collapse_figure(sets, out, 1.0, r"$\tau_r' = (\tau_r - \gamma)/\alpha$",
                    r"Collapse of the rest time: $\tau_r' = (\tau_r - \gamma)/\alpha$ "
                    r"against $N$ (paper's Fig. 3)", ref)


def fig4(sets, beta, out):
    b = beta["mean"]
    sem = beta["sem"]
    if beta.get("source") == "cli":
        src = r"$\beta$ = " + f"{b:.3f} (given)"
    else:
        src = (r"$\bar\beta$ = " + f"{b:.3f}" + (rf" $\pm$ {sem:.3f}" if np.isfinite(sem) else "")
               + f", mean of {beta['n']} fitted per-set $\\beta$")
    ref = [(1.0, dict(color="black", lw=1.4, ls="-"), r"$1/N$")]
    return collapse_figure(sets, out, 1.0 / b, r"$[(\tau_r - \gamma)/\alpha]^{1/\beta}$",
                    r"Rest time rescaled with the fitted exponent (paper's Fig. 4): " + src, ref)


# ----------------------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Draw the paper's Figs. 2-4 (rest time against N, and its collapses) from "
                    "one or more tapdecay sweep results files.",
        epilog="Example: postprocess/plot_sweep.py runs/fig2a/results.h5 runs/fig2b/results.h5 "
               "-o runs/figures --figures fig2,fig3,fig4")
    ap.add_argument("results", nargs="+", metavar="RESULTS.h5", help="sweep results files")
    ap.add_argument("-o", "--outdir", required=True, metavar="OUTDIR",
                    help="folder for the PNGs (created if missing)")
    ap.add_argument("--figures", default=",".join(FIGURES),
                    help="comma-separated subset of fig2,fig3,fig4 (default: all)")
    ap.add_argument("--beta", type=float,
                    help="exponent for fig4 instead of the mean of the fitted per-set betas")
    args = ap.parse_args(argv)

    figs = [f.strip() for f in args.figures.split(",") if f.strip()]
    bad = [f for f in figs if f not in FIGURES]
    if bad or not figs:
        ap.error(f"--figures: unknown figure(s) {', '.join(bad) or '(none)'}; "
                 f"choose from {', '.join(FIGURES)}")
    if args.beta is not None and not (np.isfinite(args.beta) and args.beta > 0):
        ap.error("--beta must be a positive number")

    needed = sorted({c for f in figs for c in NEEDS[f]})
    results = [tdio.read_results(p, points=needed, fits=None) for p in args.results]
    for res in results:
        if res["fits"] is not None:
            tdio.require_columns(res["fits"], FIT_COLS, "/fits", res["path"])
        if res["points"]["_n"] == 0:
            raise tdio.TdioError(f"{res['path']}: /points is empty")
    tags = tdio.unique_tags(args.results)
    sets = build_sets(results, tags)

    beta = None
    if args.beta is not None:
        beta = {"mean": args.beta, "sem": float("nan"), "n": 0, "source": "cli"}
    elif "fig3" in figs or "fig4" in figs:
        comb = tdio.combine_betas(results)
        if comb["n"]:
            beta = dict(comb, source="fits")
    if "fig4" in figs and beta is None:
        raise tdio.TdioError(
            "fig4 needs fitted betas: none of " + ", ".join(args.results) +
            " has a /fits group with a converged fit (was scene.n_particles swept?); "
            "give --beta to choose the exponent")

    os.makedirs(args.outdir, exist_ok=True)
    written = []
    if "fig2" in figs:
        for fi, (res, tag) in enumerate(zip(results, tags)):
            out = os.path.join(args.outdir, f"{tag}_fig2.png")
            fig2(res, tag, [ds for ds in sets if ds.file_index == fi], out)
            written.append(out)
    if "fig3" in figs:
        out = os.path.join(args.outdir, "fig3.png")
        fig3(sets, beta, out)
        written.append(out)
    if "fig4" in figs:
        out = os.path.join(args.outdir, "fig4.png")
        fig4(sets, beta, out)
        written.append(out)
    for out in written:
        print(out)
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
