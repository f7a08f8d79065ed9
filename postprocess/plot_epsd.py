#!/usr/bin/python3
"""The eps -> eps^D rule (Eq. 21; docs/bridge.md, "The verdict report") from slot2d/box3d sweeps in contact.restitution
at fixed N_L: tau_r against eps with the fitted D.

    plot_epsd.py runs/epsd_slot2d/results.h5 runs/epsd_box3d/results.h5 -o docs/figures/epsd.png

Two fits per sweep: report.fit_dimension (the report's: D alone, gamma = 2 v_peak/g, alpha of
Eq. 15 with the self-consistent n_r), and the same model with gamma free (D and gamma by weighted
least squares; errors from the Jacobian scaled by the reduced chi^2 when above 1). A point is the
sweep's ensemble mean tau_r_mean with tau_r_sem (floor 1e-3 tau_r, as the report). Writes
PREFIX_points.csv and PREFIX_fits.csv.
"""

import argparse
import csv
import math
import os
import sys
import tomllib

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import report  # noqa: E402
import tdio  # noqa: E402
import tdplot  # noqa: E402
import tdtheory  # noqa: E402


def fit_free_gamma(eps, v_peak, gravity, threshold, n_l, tau, sigma):
    from scipy.optimize import least_squares

    def resid(p):
        alpha = tdtheory.alpha_self_consistent(eps ** p[0], v_peak, gravity, threshold)
        return (tau - (alpha / n_l + p[1])) / sigma

    r = least_squares(resid, [2.0, float(tau.min()) * 0.5], bounds=([0.05, 0.0], [20.0, 100.0]))
    dof = max(tau.size - 2, 1)
    red = float(np.sum(r.fun ** 2)) / dof
    try:
        err = np.sqrt(np.diag(np.linalg.inv(r.jac.T @ r.jac)) * max(red, 1.0))
    except np.linalg.LinAlgError:
        err = np.full(2, np.nan)
    return {"D": float(r.x[0]), "D_err": float(err[0]), "gamma": float(r.x[1]),
            "gamma_err": float(err[1]), "reduced_chi2": red}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("-o", "--output", default="epsd.png")
    ap.add_argument("--csv", default=None)
    a = ap.parse_args(argv)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows, fits = [], []
    for k, p in enumerate(a.results):
        res = tdio.read_results(p, points=("n_particles", "tau_r_mean", "restitution", "v_peak",
                                           "threshold", "gravity"))
        case = tomllib.loads(tdio.to_str(res["attrs"].get("case", "")))
        kind = case["scene"]["type"]
        nc, why = report.lateral_columns(tdio.to_str(res["attrs"]["case"]), res["points"], kind)
        pts = res["points"]
        eps = np.asarray(pts["restitution"], dtype=float)
        tau = np.asarray(pts["tau_r_mean"], dtype=float)
        sem = np.asarray(pts.get("tau_r_sem", np.zeros_like(tau)), dtype=float)
        sig = np.hypot(np.nan_to_num(sem), 1e-3 * tau)
        v0 = np.asarray(pts["v_peak"], dtype=float)
        g = np.asarray(pts["gravity"], dtype=float)
        thr = float(np.asarray(pts["threshold"], dtype=float)[0])
        n_l = np.asarray(pts["n_particles"], dtype=float) / nc
        f1 = report.fit_dimension(eps, v0, g, thr, n_l, tau, sig)
        f2 = fit_free_gamma(eps, v0, g, thr, n_l, tau, sig)
        print(f"{kind} {p}: N_L = {n_l[0]:g}; gamma = 2 v_peak/g: D = {f1['D']:.3f} +- "
              f"{f1['D_err']:.3f} (reduced chi2 {f1['reduced_chi2']:.3g}); gamma free: D = "
              f"{f2['D']:.3f} +- {f2['D_err']:.3f}, gamma = {f2['gamma']:.3f} +- "
              f"{f2['gamma_err']:.3f} s (reduced chi2 {f2['reduced_chi2']:.3g})")
        c = f"C{k}"
        ax.errorbar(eps, tau, yerr=sig, fmt="o", color=c, capsize=2, mfc="none",
                    label=f"{kind}, N_L = {n_l[0]:g} (DEM)")
        x = np.linspace(eps.min() - 0.02, min(eps.max() + 0.02, 0.99), 100)
        def alpha_d(D):
            return tdtheory.alpha_self_consistent(x ** D, v0[0], g[0], thr)

        ax.plot(x, alpha_d(f1["D"]) / n_l[0] + tdtheory.gamma_launch(v0[0], g[0]),
                "--", color=c, lw=0.9, label=f"D = {f1['D']:.2f} (gamma = 2 v_peak/g)")
        ax.plot(x, alpha_d(f2["D"]) / n_l[0] + f2["gamma"], ":",
                color=c, lw=1.2, label=f"D = {f2['D']:.2f} (gamma = {f2['gamma']:.2f} s free)")
        for e, t, s in zip(eps, tau, sig):
            rows.append([kind, n_l[0], e, f"{t:.6g}", f"{s:.4g}", p])
        fits.append([kind, p, f"{f1['D']:.4g}", f"{f1['D_err']:.3g}", f"{f1['reduced_chi2']:.3g}",
                     f"{f2['D']:.4g}", f"{f2['D_err']:.3g}", f"{f2['gamma']:.4g}",
                     f"{f2['gamma_err']:.3g}", f"{f2['reduced_chi2']:.3g}"])
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_ylabel(r"$\tau_r$ (s)")
    ax.set_title("eps^D rule (Eq. 21): t_c = 1e-4 s, A/d = 2, 3 packings per point", fontsize=8)
    ax.legend(fontsize=6)
    tdplot.save(fig, a.output)
    prefix = a.csv or os.path.splitext(a.output)[0]
    with open(prefix + "_points.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scene", "N_L", "eps", "tau_r_mean_s", "tau_r_sigma_s", "file"])
        w.writerows(rows)
    with open(prefix + "_fits.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scene", "file", "D_gamma_fixed", "D_err", "reduced_chi2", "D_gamma_free",
                    "D_err", "gamma_s", "gamma_err", "reduced_chi2"])
        w.writerows(fits)
    print(f"wrote {prefix}_points.csv, {prefix}_fits.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
