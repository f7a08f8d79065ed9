#!/usr/bin/python3
"""Fig. 9 (Windows-Yule et al. 2017) from box3d sweeps in walls.restitution at several lateral
sizes L/d: tau_r over (eps_w, L), the simulation beside the theory (Eq. 21 with eps replaced by the
effective eps~ of Eq. 22 and Z_pw/Z_pp = d/(3 sqrt(2) L <eta>) of Eq. 26), <eta> fitted.

    plot_fig9.py runs/fig9_L5/results.h5 runs/fig9_L10/results.h5 -o docs/figures/fig9.png
                 [--csv PREFIX] [--dimension 3]

Per run: runs not at rest and runs with tau_r shorter than the tap (1/(2f), the settle-timing
artefact of docs/model.md) are left out and listed; a point is the mean over the rest, its error the
standard error (one member left: the pooled relative error). The theory:
tau_r = alpha(eps~^D)/N_L + gamma, alpha of Eq. 15 with the self-consistent n_r (as
postprocess/report.py), N_L = N d^2/L^2. Two fits are made, both by weighted least squares: <eta>
alone with gamma = 2 v_peak/g (the paper's model as stated), and <eta> with gamma free (the rest
time of our random packings has a large N-independent part, see docs/model.md). The measured
ratio Z_pw/Z_pp (collision counts of the runs; Z_pw includes the base) is written beside them.
Writes PREFIX_points.csv and PREFIX_fits.csv with every plotted number.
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


def eps_effective(eps_pp, eps_w, L, eta):
    """Eq. 22 with Eq. 26 (L in units of d): eps~ = (eps_pp + q eps_w)/(1 + q),
    q = Z_pw/Z_pp = 1/(3 sqrt(2) L <eta>), from tapdecay's theory."""
    return tdtheory.restitution_with_walls(eps_pp, eps_w, tdtheory.wall_collision_ratio(1.0, L, eta))


def model(eps_pp, eps_w, L, n_l, eta, gamma, v_peak, gravity, threshold, D):
    """Eq. 21 with eps~ of Eq. 22/26: alpha(eps~^D)/N_L + gamma (alpha of Eq. 15, self-consistent
    n_r)."""
    e = eps_effective(eps_pp, eps_w, L, eta)
    return tdtheory.alpha_self_consistent(e ** D, v_peak, gravity, threshold) / n_l + gamma


def load(path):
    res = tdio.read_results(path, points=(), runs=("status", "tau_r", "n_particles", "frequency",
                                                   "v_peak", "gravity", "threshold",
                                                   "restitution"))
    case, lx, ly = tdio.box3d_case(res, path)
    runs = res["runs"]
    if "walls.restitution" in runs:
        ew = np.asarray(runs["walls.restitution"], dtype=float)
    else:
        ew = np.full(runs["_n"], float(case.get("walls", {}).get("restitution", 1.0)))
    status = [tdio.to_str(s) for s in runs["status"]]
    tau = np.asarray(runs["tau_r"], dtype=float)
    f = np.asarray(runs["frequency"], dtype=float)
    zpp = np.asarray(runs.get("collisions_pp", np.full(tau.size, np.nan)), dtype=float)
    zpw = np.asarray(runs.get("collisions_pw", np.full(tau.size, np.nan)), dtype=float)
    out, dropped = [], []
    for e in sorted(set(ew.tolist())):
        sel = np.where(ew == e)[0]
        good = [i for i in sel if status[i] == "at_rest" and tau[i] > 0.5 / f[i]]
        dropped += [f"{path}: eps_w = {e:g}, run {i}: status {status[i]}, tau_r = {tau[i]:.4g} s"
                    for i in sel if i not in good]
        if not good:
            continue
        t = tau[good]
        i0 = good[0]
        out.append({"L": lx, "N": float(runs["n_particles"][i0]),
                    "N_L": float(runs["n_particles"][i0]) / (lx * ly), "eps_w": e,
                    "eps_pp": float(runs["restitution"][i0]), "v_peak": float(runs["v_peak"][i0]),
                    "gravity": float(runs["gravity"][i0]),
                    "threshold": float(runs["threshold"][i0]), "n": len(good),
                    "tau": float(t.mean()),
                    "sem": float(t.std(ddof=1) / math.sqrt(len(t))) if len(t) > 1 else math.nan,
                    "zpw_zpp": float(np.mean(zpw[good] / zpp[good])), "file": path})
    return out, dropped


def fit(pts, D, free_gamma):
    from scipy.optimize import least_squares
    c = {k: np.array([q[k] for q in pts]) for k in ("eps_pp", "eps_w", "L", "N_L", "v_peak",
                                                     "gravity", "tau", "sigma")}
    thr = pts[0]["threshold"]
    gamma0 = tdtheory.gamma_launch(c["v_peak"], c["gravity"])

    def resid(p):
        eta = p[0]
        gamma = p[1] if free_gamma else gamma0
        m = model(c["eps_pp"], c["eps_w"], c["L"], c["N_L"], eta, gamma, c["v_peak"],
                  c["gravity"], thr, D)
        return (c["tau"] - m) / c["sigma"]

    p0 = [0.3, float(np.min(c["tau"]))] if free_gamma else [0.3]
    lo = [1e-3, 0.0] if free_gamma else [1e-3]
    hi = [10.0, 100.0] if free_gamma else [10.0]
    r = least_squares(resid, p0, bounds=(lo, hi))
    dof = max(len(pts) - len(p0), 1)
    red = float(np.sum(r.fun ** 2)) / dof
    try:
        cov = np.linalg.inv(r.jac.T @ r.jac) * max(red, 1.0)
        err = np.sqrt(np.diag(cov))
    except np.linalg.LinAlgError:
        err = np.full(len(p0), np.nan)
    eta = float(r.x[0])
    at_bound = bool(np.any(np.isclose(r.x, lo, rtol=1e-6)) or np.any(np.isclose(r.x, hi, rtol=1e-6)))
    gamma = float(r.x[1]) if free_gamma else None
    pred = c["tau"] - r.fun * c["sigma"]
    return {"eta": eta, "eta_err": float(err[0]), "gamma": gamma,
            "gamma_err": float(err[1]) if free_gamma else None, "reduced_chi2": red,
            "pred": pred, "at_bound": at_bound}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("-o", "--output", default="fig9.png")
    ap.add_argument("--csv", default=None)
    ap.add_argument("--dimension", type=float, default=3.0)
    ap.add_argument("--note", default="")
    a = ap.parse_args(argv)
    pts = tdio.load_sweeps(a.results, load)
    rel = [q["sem"] / q["tau"] for q in pts if np.isfinite(q["sem"]) and q["sem"] > 0]
    pooled = float(np.sqrt(np.mean(np.square(rel)))) if rel else 0.02
    for q in pts:
        q["sigma"] = max(q["sem"] if np.isfinite(q["sem"]) and q["sem"] > 0 else pooled * q["tau"],
                         1e-3 * q["tau"])
    fits = {"eta, gamma = 2 v_peak/g": fit(pts, a.dimension, False),
            "eta, gamma free": fit(pts, a.dimension, True)}
    for name, r in fits.items():
        g = "" if r["gamma"] is None else f", gamma = {r['gamma']:.4g} +- {r['gamma_err']:.2g} s"
        print(f"fit ({name}): <eta> = {r['eta']:.4g} +- {r['eta_err']:.2g}{g}, reduced chi2 = "
              f"{r['reduced_chi2']:.3g}"
              + (" -- AT THE BOUND of the search: no fit" if r["at_bound"] else ""))
    for q in pts:
        print(f"L/d = {q['L']:g}, eps_w = {q['eps_w']:g}: tau_r = {q['tau']:.4f} +- "
              f"{q['sigma']:.4f} s ({q['n']} runs), measured Z_pw/Z_pp = {q['zpw_zpp']:.3f}")

    sizes = sorted(set(q["L"] for q in pts))
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2), sharey=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, L in enumerate(sizes):
        c = colours[k % len(colours)]
        s = [(i, q) for i, q in enumerate(pts) if q["L"] == L]
        axs[0].errorbar([q["eps_w"] for _, q in s], [q["tau"] for _, q in s],
                        yerr=[q["sigma"] for _, q in s], fmt="o-", color=c, capsize=2,
                        label=f"L/d = {L:g} (N_L = {s[0][1]['N_L']:g})")
        for name, ls in zip(fits, ("--", ":")):
            axs[1].plot([q["eps_w"] for _, q in s], [fits[name]["pred"][i] for i, _ in s], ls,
                        marker="s", mfc="none", color=c, label=f"L/d = {L:g}, {name}")
    axs[0].set_title("DEM (box3d)" + (f", {a.note}" if a.note else ""), fontsize=8)
    f0, f1 = fits["eta, gamma = 2 v_peak/g"], fits["eta, gamma free"]
    bound = " (at the bound: no fit)" if f0["at_bound"] else ""
    axs[1].set_title(f"theory Eq. 21/22/26 (D = {a.dimension:g}):\n<eta> = {f0['eta']:.3g}{bound} "
                     f"(gamma = 2 v_peak/g) or {f1['eta']:.3g} (gamma free)", fontsize=8)
    for ax in axs:
        ax.set_xlabel(r"$\varepsilon_w$")
        ax.set_ylabel(r"$\tau_r$ (s)")
        ax.legend(fontsize=6)
    tdplot.save(fig, a.output)
    prefix = a.csv or os.path.splitext(a.output)[0]
    with open(prefix + "_points.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["L_over_d", "N", "N_L", "eps_pp", "eps_w", "n_members", "tau_r_mean_s",
                    "tau_r_sigma_s", "zpw_over_zpp_measured", "theory_gamma_fixed_s",
                    "theory_gamma_free_s", "file"])
        for i, q in enumerate(pts):
            w.writerow([q["L"], q["N"], q["N_L"], q["eps_pp"], q["eps_w"], q["n"],
                        f"{q['tau']:.6g}", f"{q['sigma']:.4g}", f"{q['zpw_zpp']:.4g}",
                        f"{f0['pred'][i]:.6g}", f"{f1['pred'][i]:.6g}", q["file"]])
    with open(prefix + "_fits.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["fit", "eta", "eta_err", "gamma_s", "gamma_err", "reduced_chi2", "at_bound"])
        for name, r in fits.items():
            w.writerow([name, f"{r['eta']:.6g}", f"{r['eta_err']:.4g}",
                        "" if r["gamma"] is None else f"{r['gamma']:.6g}",
                        "" if r["gamma"] is None else f"{r['gamma_err']:.4g}",
                        f"{r['reduced_chi2']:.4g}", r["at_bound"]])
    print(f"wrote {prefix}_points.csv, {prefix}_fits.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
