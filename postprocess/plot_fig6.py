#!/usr/bin/python3
"""Fig. 6 (Windows-Yule et al. 2017) from box3d sweeps in N at several lateral sizes L/d: the
rescaled rest time (tau_r - gamma)/alpha against N_L = N d^2/(L1 L2), with Eq. 5 fitted in N_L per
L (tau_r = alpha/N_L^beta + gamma), and the collapse quality as a number.

    plot_fig6.py runs/fig6_L5/results.h5 runs/fig6_L10/results.h5 ... -o docs/figures/fig6.png
                 [--csv docs/figures/fig6] [--reference-min-l 10]

Per run (the /runs table of each results.h5): runs not at rest, and runs whose tau_r is shorter
than the tap itself (1/(2f): the bed cannot be at rest before the base stops; such a value is the
settle-timing artefact of docs/model.md, "Rest in a random packing"), are left out and listed.
A point's tau_r is the mean over its remaining members, its error the standard error (with one
member left, the pooled relative standard error of the other points).

The collapse: one Eq. 5 fitted jointly to every point with L/d >= --reference-min-l (the paper's
L/d >= 10) gives alpha*, beta*, gamma*; all data are rescaled with them, y = (tau_r - gamma*)/alpha*,
and shown with the master curve N_L^-beta* and each L's own fit, rescaled the same way. The
collapse spread is the rms of the deviation from the master curve in units of y (y = 1 at
N_L = 1), d = y - N_L^-beta* (0 for a perfect collapse), over the reference points; per L, the mean of d
and its standard error say whether that L departs (|mean d| > 2 standard errors, the standard
error including the reference spread). Writes PREFIX_points.csv and PREFIX_fits.csv with every
plotted number.
"""

import argparse
import csv
import math
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import tdio  # noqa: E402
import tdplot  # noqa: E402
import tdtheory  # noqa: E402


def eq5(n_l, alpha, beta, gamma):
    """Eq. 5 in N_L, from tapdecay's theory."""
    return tdtheory.rest_time_model(n_l, alpha, beta, gamma)


def fit_eq5(n_l, tau, sigma):
    """Weighted least squares of Eq. 5 in N_L by tapdecay fit (at least 4 points); returns
    (alpha, beta, gamma), their errors (from the covariance for absolute sigma, scaled by the
    reduced chi^2 where it exceeds 1) and the reduced chi^2."""
    f = tdtheory.fit_rest_time([(n_l, tau, sigma)], absolute_sigma=True)[0]
    p = np.array([f["alpha"], f["beta"], f["gamma"]])
    err = np.array([f["alpha_err"], f["beta_err"], f["gamma_err"]]) * math.sqrt(
        max(f["reduced_chi2"], 1.0))
    return p, err, f["reduced_chi2"]


def collapse_residuals(n_l, tau, alpha, beta, gamma):
    """Deviation of the rescaled data y = (tau - gamma)/alpha from the master curve N_L^-beta,
    in the units of y (y = 1 at N_L = 1): d = y - N_L^-beta (0 on the curve)."""
    n_l, tau = np.asarray(n_l, dtype=float), np.asarray(tau, dtype=float)
    return (tau - gamma) / alpha - np.power(n_l, -beta)


def collapse_spread(n_l, tau, alpha, beta, gamma):
    """The collapse quality: rms of collapse_residuals (0 for a perfect collapse)."""
    r = collapse_residuals(n_l, tau, alpha, beta, gamma)
    return float(np.sqrt(np.mean(r ** 2)))


def departs(mean_r, sem_r, z=2.0):
    """An L departs from the master curve when its mean residual is beyond z standard errors."""
    return bool(abs(mean_r) > z * sem_r)


def load_points(path):
    """Points of one sweep: L1/d, L2/d, f, and per N the valid members' tau_r (see the module
    docstring for what is left out)."""
    res = tdio.read_results(path, points=("n_particles",),
                            runs=("point", "status", "tau_r", "n_particles", "frequency"))
    _, lx, ly = tdio.box3d_case(res, path)
    runs = res["runs"]
    status = [tdio.to_str(s) for s in runs["status"]]
    tau = np.asarray(runs["tau_r"], dtype=float)
    n = np.asarray(runs["n_particles"], dtype=float)
    f = np.asarray(runs["frequency"], dtype=float)
    out, dropped = [], []
    for nv in sorted(set(n.tolist())):
        sel = np.where(n == nv)[0]
        good = [i for i in sel if status[i] == "at_rest" and tau[i] > 0.5 / f[i]]
        for i in sel:
            if i not in good:
                dropped.append(f"{path}: N = {int(nv)}, run {i}: status {status[i]}, "
                               f"tau_r = {tau[i]:.4g} s")
        if good:
            t = tau[good]
            out.append({"L": lx, "Ly": ly, "N": int(nv), "N_L": nv / (lx * ly), "n": len(good),
                        "tau": float(t.mean()),
                        "sem": float(t.std(ddof=1) / math.sqrt(len(t))) if len(t) > 1 else math.nan})
    return out, dropped


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="results.h5 of box3d sweeps in scene.n_particles")
    ap.add_argument("-o", "--output", default="fig6.png")
    ap.add_argument("--csv", default=None, help="prefix of the CSV files (default: beside -o)")
    ap.add_argument("--reference-min-l", type=float, default=10.0)
    ap.add_argument("--min-nl", type=float, default=0.0,
                    help="points with N_L below this are plotted (x) but not fitted")
    ap.add_argument("--note", default="", help="text added to the figure's title (the scale)")
    a = ap.parse_args(argv)
    def with_file(p):
        o, d = load_points(p)
        return [dict(q, file=p) for q in o], d

    pts = tdio.load_sweeps(a.results, with_file)
    rel = [q["sem"] / q["tau"] for q in pts if np.isfinite(q["sem"])]
    pooled = float(np.sqrt(np.mean(np.square(rel)))) if rel else 0.02
    for q in pts:
        q["sigma"] = q["sem"] if np.isfinite(q["sem"]) and q["sem"] > 0 else pooled * q["tau"]
        q["sigma"] = max(q["sigma"], 1e-3 * q["tau"])
    sizes = sorted(set(q["L"] for q in pts))
    allpts = pts
    pts = [q for q in allpts if q["N_L"] >= a.min_nl]
    if len(pts) < len(allpts):
        print(f"not fitted (N_L < {a.min_nl:g}): "
              + ", ".join(f"L/d = {q['L']:g} N_L = {q['N_L']:g}" for q in allpts
                          if q["N_L"] < a.min_nl))

    fits = {}
    for L in sizes:
        s = [q for q in pts if q["L"] == L]
        if len(s) < 4:
            print(f"L/d = {L:g}: {len(s)} points, fewer than 4: no Eq. 5 fit")
            continue
        p, e, red = fit_eq5([q["N_L"] for q in s], [q["tau"] for q in s], [q["sigma"] for q in s])
        fits[L] = {"alpha": p[0], "beta": p[1], "gamma": p[2], "alpha_err": e[0], "beta_err": e[1],
                   "gamma_err": e[2], "reduced_chi2": red, "n_points": len(s)}
        print(f"L/d = {L:g}: alpha = {p[0]:.4g} +- {e[0]:.2g} s, beta = {p[1]:.4g} +- {e[1]:.2g}, "
              f"gamma = {p[2]:.4g} +- {e[2]:.2g} s, reduced chi2 = {red:.3g} ({len(s)} points)")
    ref = [q for q in pts if q["L"] >= a.reference_min_l]
    p, e, red = fit_eq5([q["N_L"] for q in ref], [q["tau"] for q in ref],
                        [q["sigma"] for q in ref])
    A, B, C = p
    fits["reference"] = {"alpha": A, "beta": B, "gamma": C, "alpha_err": e[0], "beta_err": e[1],
                         "gamma_err": e[2], "reduced_chi2": red, "n_points": len(ref)}
    print(f"joint fit, L/d >= {a.reference_min_l:g}: alpha* = {A:.4g} +- {e[0]:.2g} s, beta* = "
          f"{B:.4g} +- {e[1]:.2g}, gamma* = {C:.4g} +- {e[2]:.2g} s, reduced chi2 = {red:.3g}")
    nl_ref = np.array([q["N_L"] for q in ref])
    tau_ref = np.array([q["tau"] for q in ref])
    spread = collapse_spread(nl_ref, tau_ref, A, B, C)
    print(f"collapse spread (rms of y - N_L^-beta* over the {len(ref)} reference points): "
          f"{spread:.4f}")
    verdicts = {}
    for L in sizes:
        s = [q for q in pts if q["L"] == L]
        r = collapse_residuals([q["N_L"] for q in s], [q["tau"] for q in s], A, B, C)
        # the residuals' own errors from the points' sigma, and the reference spread as a floor
        sig_r = np.array([q["sigma"] / A for q in s])
        sem = math.sqrt(float(np.mean(sig_r ** 2)) / len(s) + spread ** 2 / len(s))
        verdicts[L] = (float(np.mean(r)), sem, float(np.sqrt(np.mean(r ** 2))),
                       departs(float(np.mean(r)), sem))
        m, sm, rms, dep = verdicts[L]
        print(f"L/d = {L:g}: mean residual {m:+.4f} +- {sm:.4f}, rms {rms:.4f} -> "
              f"{'departs' if dep else 'on the master curve'}")
        for q, rr in zip(s, r):
            q["y"] = (q["tau"] - C) / A
            q["y_err"] = q["sigma"] / A
            q["residual"] = float(rr)
    for q in allpts:
        if q["N_L"] < a.min_nl:
            q["y"], q["y_err"] = (q["tau"] - C) / A, q["sigma"] / A
            q["residual"] = float(collapse_residuals(q["N_L"], q["tau"], A, B, C))

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    nl_all = np.array([q["N_L"] for q in allpts])
    x = np.geomspace(nl_all.min() * 0.8, nl_all.max() * 1.25, 200)
    for k, L in enumerate(sizes):
        c = colours[k % len(colours)]
        s = [q for q in pts if q["L"] == L]
        tag = "departs" if verdicts[L][3] else "on the curve"
        ax.errorbar([q["N_L"] for q in s], [q["y"] for q in s], yerr=[q["y_err"] for q in s],
                    fmt="os^Dv"[k % 5], color=c, mfc="none", capsize=2,
                    label=f"L/d = {L:g} ({tag})")
        out = [q for q in allpts if q["L"] == L and q["N_L"] < a.min_nl]
        if out:
            ax.errorbar([q["N_L"] for q in out], [q["y"] for q in out],
                        yerr=[q["y_err"] for q in out], fmt="x", color=c, capsize=2)
        if L in fits:
            fL = fits[L]
            ax.plot(x, (eq5(x, fL["alpha"], fL["beta"], fL["gamma"]) - C) / A, "--", color=c,
                    lw=0.9)
    ax.plot(x, x ** -B, "k-", lw=1.2, label=f"$N_L^{{-\\beta^*}}$, $\\beta^*$ = {B:.2f}")
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1e-2)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("$N_L = N d^2/(L_1 L_2)$")
    ax.set_ylabel(r"$(\tau_r - \gamma^*)/\alpha^*$")
    ax.set_title(f"box3d collapse; joint fit L/d >= {a.reference_min_l:g}"
                 + (f", N_L >= {a.min_nl:g} (x: not fitted)" if a.min_nl > 0 else "")
                 + f"; spread {spread:.3f}"
                 + (f"\n{a.note}" if a.note else ""), fontsize=8)
    ax.legend(fontsize=7)
    tdplot.save(fig, a.output)

    prefix = a.csv or os.path.splitext(a.output)[0]
    with open(prefix + "_points.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["L_over_d", "N", "N_L", "n_members", "tau_r_mean_s", "tau_r_sigma_s", "y",
                    "y_err", "residual", "fitted", "file"])
        for q in allpts:
            w.writerow([q["L"], q["N"], q["N_L"], q["n"], f"{q['tau']:.6g}", f"{q['sigma']:.4g}",
                        f"{q['y']:.6g}", f"{q['y_err']:.4g}", f"{q['residual']:.4g}", q["N_L"] >= a.min_nl, q["file"]])
    with open(prefix + "_fits.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["fit", "alpha_s", "alpha_err", "beta", "beta_err", "gamma_s", "gamma_err",
                    "reduced_chi2", "n_points", "mean_residual", "mean_residual_err",
                    "rms_residual", "departs"])
        for key, fL in fits.items():
            v = verdicts.get(key, (math.nan, math.nan, spread, ""))
            w.writerow([f"L/d={key:g}" if key != "reference" else
                        f"joint L/d>={a.reference_min_l:g}"]
                       + [f"{fL[k]:.6g}" for k in ("alpha", "alpha_err", "beta", "beta_err",
                                                    "gamma", "gamma_err", "reduced_chi2")]
                       + [fL["n_points"], f"{v[0]:.4g}", f"{v[1]:.4g}", f"{v[2]:.4g}", v[3]])
    print(f"wrote {prefix}_points.csv, {prefix}_fits.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
