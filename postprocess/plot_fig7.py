#!/usr/bin/python3
"""Figs. 7 and 8 (Windows-Yule et al. 2017) from a box3d sweep in contact.friction (mu) x N:
tau_r against N_L per mu beside Eq. 21 with eps replaced by eps~ = eps f(mu),
f(mu) = (1 - k2 mu^k1)/(1 + k2 mu^k1), k1 and k2 fitted (Fig. 7), and the data rescaled by the
fitted relation, (tau_r - gamma)/alpha(eps~^D) against N_L, before and after the f(mu) correction
(Fig. 8), with the collapse spread as a number.

    plot_fig7.py runs/fig7/results.h5 -o docs/figures/fig7_box3d.png
                 [--fig8 docs/figures/fig8_box3d.png] [--csv PREFIX] [--dimension 3]
                 [--primary "k1, k2, c, gamma per mu"] [--sigma sem|pooled] [--note TEXT]
                 [--tc-check RUN.h5 ...]

Per run (the /runs table): runs not at rest and runs with tau_r shorter than the tap (1/(2f), the
settle-timing artefact of docs/model.md) are left out and listed; a point (mu, N) is the mean over
its remaining members, its error the standard error (one member left: the pooled relative error of
the other points), floored at 1e-3 tau_r; with --sigma pooled every point's error is the pooled
relative standard error times its tau_r (with two members a point's own standard error is itself
uncertain by ~100 %, and weights from it are noisy).

The model, for every point: tau_r = c alpha((eps f(mu))^D) / N_L + gamma, alpha of Eq. 15 with the
self-consistent n_r (launch at v_peak), N_L = N d^2/(L1 L2); f(mu), alpha and gamma = 2 v_peak/g
come from tapdecay's theory (postprocess/tdtheory.py).
Four weighted nonlinear least-squares fits over all (mu, N_L) points (scipy least_squares, a few
starts; errors from the Jacobian's covariance scaled by max(1, reduced chi^2)):
  "k1, k2"                 c = 1, gamma = 2 v_peak/g: the paper's model as stated;
  "k1, k2, gamma free"     c = 1 (as plot_fig9.py: our random packings' rest time has a large
                           N-independent part, docs/model.md);
  "k1, k2, gamma, c free"  also the scale c of alpha (our beds leave at 1.6-1.9 v_peak, and alpha
                           at mu = 0 is not Eq. 15's: docs/performance.md, Fig. 6);
  "k1, k2, c, gamma per mu" c free and one gamma per mu (the N-independent settling part of tau_r
                           may depend on mu): the six alpha_mu are then described by k1, k2, c.
The primary fit (--primary, default the last, the least constrained) draws the theory lines and
rescales Fig. 8.

Collapse: y = (tau_r - gamma)/(c alpha(eps~^D)) with the primary fit's gamma and c; after the
correction eps~ = eps f(mu; k1, k2), before it eps~ = eps (f = 1, friction ignored). The collapse
spread is the rms of y - 1/N_L over all points (0 on the master curve; units of y, y = 1 at N_L = 1),
and the mu-spread the mean over N_L of the relative standard deviation of y across mu.
Besides, per mu, alpha_mu is fitted alone (tau - gamma = alpha_mu/N_L, gamma of the primary fit)
and the f(mu) that gives c alpha((eps f)^D) = alpha_mu is shown against the fitted f(mu) and the
paper's (k1 = 1/3, k2 = 1/20). --tc-check takes run files of the same points at another t_c
(the t_c = 1e-5 check): their mean tau_r per (mu, N) over the runs at rest is drawn filled in Fig. 7
and compared with the sweep's point (PREFIX_tc_check.csv); they enter no fit. Writes
PREFIX_points.csv and PREFIX_fits.csv with every plotted number.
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
import tdio  # noqa: E402
import tdplot  # noqa: E402
import tdtheory  # noqa: E402

PAPER_K1, PAPER_K2 = 1.0 / 3.0, 1.0 / 20.0
FITS = ("k1, k2", "k1, k2, gamma free", "k1, k2, gamma, c free", "k1, k2, c, gamma per mu")
# search bounds of the fits: k1, k2, gamma [s], c
LO = {"k1": 0.02, "k2": 0.0, "gamma": 0.0, "c": 1e-3}
HI = {"k1": 5.0, "k2": 0.999, "gamma": 100.0, "c": 100.0}


def friction_factor(mu, k1, k2):
    """f(mu) = (1 - k2 mu^k1)/(1 + k2 mu^k1) (Sec. IV C 1), f(0) = 1."""
    return tdtheory.friction_factor(mu, k1, k2)


def theory_alpha(eps, v_peak, gravity, threshold):
    """alpha of Eq. 15 with the self-consistent n_r (launch at v_peak)."""
    return tdtheory.alpha_self_consistent(eps, v_peak, gravity, threshold)


def model(mu, n_l, eps, v_peak, gravity, threshold, k1, k2, gamma, c=1.0, D=3.0):
    """tau_r = c alpha((eps f(mu))^D)/N_L + gamma (Eq. 21 with eps~ = eps f(mu))."""
    e = np.asarray(eps, dtype=float) * friction_factor(mu, k1, k2)
    return c * theory_alpha(e ** D, v_peak, gravity, threshold) / np.asarray(n_l, dtype=float) \
        + gamma


def fit_friction(pts, kind, D=3.0):
    """Weighted least squares of the model over all points (dicts with mu, N_L, eps, v_peak,
    gravity, threshold, tau, sigma). kind is one of FITS. Returns a dict of the parameters, their errors,
    the reduced chi^2, whether a parameter ended at a bound of the search, and the model's values
    at the points."""
    from scipy.optimize import least_squares
    col = {k: np.array([q[k] for q in pts], dtype=float)
           for k in ("mu", "N_L", "eps", "v_peak", "gravity", "threshold", "tau", "sigma")}
    mus = sorted(set(col["mu"].tolist()))
    imu = np.array([mus.index(m) for m in col["mu"]])
    if kind == FITS[3]:
        names = ["k1", "k2", "c"] + [f"gamma[mu={m:g}]" for m in mus]
    else:
        names = ["k1", "k2"] + (["gamma"] if kind != FITS[0] else []) + (["c"] if kind == FITS[2]
                                                                          else [])
    gamma0 = tdtheory.gamma_launch(col["v_peak"], col["gravity"])

    def unpack(p):
        v = dict(zip(names, p))
        if kind == FITS[3]:
            g = np.asarray(p[3:], dtype=float)[imu]
        else:
            g = v.get("gamma", gamma0)
        return v["k1"], v["k2"], g, v.get("c", 1.0)

    def pred(p):
        k1, k2, gamma, c = unpack(p)
        return model(col["mu"], col["N_L"], col["eps"], col["v_peak"], col["gravity"],
                     col["threshold"], k1, k2, gamma, c, D)

    def resid(p):
        return (col["tau"] - pred(p)) / col["sigma"]

    base = [n.split("[")[0] for n in names]
    lo = [LO[n] for n in base]
    hi = [HI[n] for n in base]
    start = {"k1": PAPER_K1, "k2": 0.1, "gamma": float(np.clip(col["tau"].min() * 0.8, 0.0, 99.0)),
             "c": 1.0}
    best = None
    # a few starts: k1 and k2 trade off where mu^k1 spans a short range
    for k1s in (PAPER_K1, 0.1, 1.0):
        for k2s in (PAPER_K2, 0.3):
            p0 = [start[n] for n in base]
            p0[0], p0[1] = k1s, k2s
            r = least_squares(resid, p0, bounds=(lo, hi), x_scale="jac", max_nfev=20000)
            if best is None or r.cost < best.cost:
                best = r
    r = best
    dof = max(len(pts) - len(names), 1)
    red = float(np.sum(r.fun ** 2)) / dof
    try:
        cov = np.linalg.inv(r.jac.T @ r.jac) * max(red, 1.0)
        err = np.sqrt(np.diag(cov))
    except np.linalg.LinAlgError:
        cov = np.full((len(names), len(names)), np.nan)
        err = np.full(len(names), np.nan)
    at_bound = [n for n, x, a, b in zip(names, r.x, lo, hi)
                if math.isclose(x, a, rel_tol=1e-6, abs_tol=1e-9) or
                math.isclose(x, b, rel_tol=1e-6, abs_tol=1e-9)]
    k1, k2, gamma, c = unpack(r.x)
    if kind == FITS[3]:
        gamma = {m: float(x) for m, x in zip(mus, r.x[3:])}
        gamma_err = {m: float(e) for m, e in zip(mus, err[3:])}
    else:
        gamma = float(np.mean(gamma))
    out = {"kind": kind, "k1": k1, "k2": k2, "gamma": gamma, "c": c, "reduced_chi2": red,
           "n_points": len(pts),
           "n_params": len(names), "at_bound": at_bound, "pred": pred(r.x),
           "corr_k1_k2": float(cov[0, 1] / (err[0] * err[1])) if np.all(np.isfinite(err[:2]))
           and err[0] > 0 and err[1] > 0 else float("nan")}
    for n in ("k1", "k2", "gamma", "c"):
        out[n + "_err"] = float(err[names.index(n)]) if n in names else float("nan")
    if kind == FITS[3]:
        out["gamma_err"] = gamma_err
    return out


def gamma_of(fit, mu):
    """The fit's gamma at mu (one value, or one per mu)."""
    g = fit["gamma"]
    return float(g[mu]) if isinstance(g, dict) else float(g)


def rescaled(pts, fit, D=3.0, corrected=True):
    """y = (tau_r - gamma)/(c alpha(eps~^D)) and its error; eps~ = eps f(mu) (corrected) or eps."""
    y, ye = [], []
    for q in pts:
        f = friction_factor(q["mu"], fit["k1"], fit["k2"]) if corrected else 1.0
        a = fit["c"] * float(theory_alpha((q["eps"] * f) ** D, q["v_peak"], q["gravity"],
                                          q["threshold"]))
        g = gamma_of(fit, q["mu"])
        y.append((q["tau"] - g) / a)
        ye.append(q["sigma"] / a)
    return np.array(y), np.array(ye)


def collapse_spread(n_l, y):
    """rms of y - 1/N_L (0 on the master curve 1/N_L)."""
    n_l, y = np.asarray(n_l, dtype=float), np.asarray(y, dtype=float)
    return float(np.sqrt(np.mean((y - 1.0 / n_l) ** 2)))


def mu_spread(n_l, y):
    """Mean over the N_L values of the relative standard deviation of y across mu (0: the mu
    curves coincide)."""
    n_l, y = np.asarray(n_l, dtype=float), np.asarray(y, dtype=float)
    rel = []
    for v in sorted(set(n_l.tolist())):
        s = y[n_l == v]
        if s.size > 1 and abs(np.mean(s)) > 0:
            rel.append(float(np.std(s, ddof=1) / abs(np.mean(s))))
    return float(np.mean(rel)) if rel else float("nan")


def per_mu_factor(pts, fit, D=3.0):
    """Per mu: alpha_mu from tau - gamma = alpha_mu/N_L (weighted linear least squares, gamma of
    the fit), and the f in (0, 1] with c alpha((eps f)^D) = alpha_mu (nan where none)."""
    from scipy.optimize import brentq
    out = []
    for mu in sorted(set(q["mu"] for q in pts)):
        g = gamma_of(fit, mu)
        s = [q for q in pts if q["mu"] == mu]
        x = np.array([1.0 / q["N_L"] for q in s])
        w = np.array([1.0 / q["sigma"] ** 2 for q in s])
        yv = np.array([q["tau"] - g for q in s])
        a = float(np.sum(w * x * yv) / np.sum(w * x * x))
        ae = float(1.0 / math.sqrt(np.sum(w * x * x)))
        if len(s) > 1:
            red = float(np.sum(w * (yv - a * x) ** 2)) / (len(s) - 1)
            ae *= math.sqrt(max(red, 1.0))
        q0 = s[0]

        def h(f, target):
            return fit["c"] * float(theory_alpha((q0["eps"] * f) ** D, q0["v_peak"],
                                                 q0["gravity"], q0["threshold"])) - target

        def inv(target):
            lo, hi = 1e-3, 1.0
            if target <= 0 or h(hi, target) < 0 or h(lo, target) > 0:
                return float("nan")
            return float(brentq(h, lo, hi, args=(target,), xtol=1e-10))

        f, fl, fh = inv(a), inv(a - ae), inv(a + ae)
        out.append({"mu": mu, "alpha": a, "alpha_err": ae, "f": f, "f_lo": fl, "f_hi": fh})
    return out


def load(path):
    res = tdio.read_results(path, points=(), runs=("status", "tau_r", "n_particles", "frequency",
                                                   "v_peak", "gravity", "threshold",
                                                   "restitution"))
    case, lx, ly = tdio.box3d_case(res, path)
    runs = res["runs"]
    nrun = runs["_n"]
    if "contact.friction" in runs:
        mu = np.asarray(runs["contact.friction"], dtype=float)
    else:
        mu = np.full(nrun, float(case.get("contact", {}).get("friction", 0.0)))
    status = [tdio.to_str(s) for s in runs["status"]]
    tau = np.asarray(runs["tau_r"], dtype=float)
    n = np.asarray(runs["n_particles"], dtype=float)
    f = np.asarray(runs["frequency"], dtype=float)
    wall = np.asarray(runs.get("wall_time_s", np.full(nrun, np.nan)), dtype=float)
    out, dropped = [], []
    for m in sorted(set(mu.tolist())):
        for nv in sorted(set(n[mu == m].tolist())):
            sel = np.where((mu == m) & (n == nv))[0]
            good = [i for i in sel if status[i] == "at_rest" and tau[i] > 0.5 / f[i]]
            dropped += [f"{path}: mu = {m:g}, N = {int(nv)}, run {i}: status {status[i]}, "
                        f"tau_r = {tau[i]:.4g} s" for i in sel if i not in good]
            if not good:
                continue
            t = tau[good]
            i0 = good[0]
            out.append({"L": lx, "Ly": ly, "mu": m, "N": int(nv), "N_L": nv / (lx * ly),
                        "eps": float(runs["restitution"][i0]),
                        "v_peak": float(runs["v_peak"][i0]),
                        "gravity": float(runs["gravity"][i0]),
                        "threshold": float(runs["threshold"][i0]), "n": len(good),
                        "tau": float(t.mean()),
                        "sem": float(t.std(ddof=1) / math.sqrt(len(t))) if len(t) > 1
                        else math.nan,
                        "wall_s": float(np.nansum(wall[sel])), "file": path})
    return out, dropped


def load_tc_check(paths):
    """Run files at another t_c: per (mu, N, t_c) the mean tau_r and standard error over the runs
    at rest (tau_r longer than the tap), and the runs left out."""
    groups, dropped = {}, []
    for path in paths:
        # the summary only (tdio.read_run wants 1D series; a box's packing profile is 2D)
        with tdio.open_h5(path) as f:
            attrs = tdio.read_attrs(f)
            if "summary" not in f:
                raise tdio.TdioError(f"{path}: missing group /summary")
            sm = tdio.read_attrs(f["summary"])
        tdio.require_attrs(sm, ("tau_r", "n_particles", "contact_time", "frequency"), "/summary",
                           path)
        case = tomllib.loads(tdio.to_str(attrs.get("case", "")))
        mu = float(case.get("contact", {}).get("friction", 0.0))
        status = tdio.to_str(sm.get("status", attrs.get("status", "")))
        key = (mu, int(sm["n_particles"]), float(sm["contact_time"]))
        tau = float(sm["tau_r"])
        if status != "at_rest" or not tau > 0.5 / float(sm["frequency"]):
            dropped.append(f"{path}: mu = {mu:g}, N = {key[1]}, t_c = {key[2]:g}: status {status}")
            continue
        groups.setdefault(key, []).append(tau)
    out = []
    for (mu, n, tc), t in sorted(groups.items()):
        t = np.array(t)
        out.append({"mu": mu, "N": n, "t_c": tc, "n": t.size, "tau": float(t.mean()),
                    "sem": float(t.std(ddof=1) / math.sqrt(t.size)) if t.size > 1 else math.nan,
                    "members": t.tolist()})
    return out, dropped


def assign_sigma(pts, mode="sem"):
    """Each point's sigma: its standard error ("sem"; the pooled relative one where it has one
    member), or the pooled relative standard error times tau for every point ("pooled": with two
    members a point's own standard error is itself uncertain by ~100 %); floored at 1e-3 tau."""
    rel = [q["sem"] / q["tau"] for q in pts if np.isfinite(q["sem"]) and q["sem"] > 0]
    pooled = float(np.sqrt(np.mean(np.square(rel)))) if rel else 0.02
    for q in pts:
        own = np.isfinite(q["sem"]) and q["sem"] > 0 and mode == "sem"
        s = q["sem"] if own else pooled * q["tau"]
        q["sigma"] = max(s, 1e-3 * q["tau"])
    return pooled


def nl_ticks(ax, nl):
    """The N_L values as plain tick labels on a log axis."""
    from matplotlib.ticker import NullFormatter, NullLocator
    v = sorted(set(float(x) for x in nl))
    ax.set_xticks(v)
    ax.set_xticklabels([f"{x:g}" for x in v])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())


def gamma_text(r):
    """gamma of a fit for a figure title."""
    if isinstance(r["gamma"], dict):
        return "$\\gamma$ per $\\mu$ " + ", ".join(f"{r['gamma'][m]:.3g}"
                                                 for m in sorted(r["gamma"])) + " s"
    return (f"$\\gamma$ = {r['gamma']:.3g} s"
            + ("" if np.isfinite(r["gamma_err"]) else " (2 v_peak/g)"))


def fmt_fit(r):
    s = (f"k1 = {r['k1']:.4g} +- {r['k1_err']:.2g}, k2 = {r['k2']:.4g} +- {r['k2_err']:.2g} "
         f"(corr {r['corr_k1_k2']:+.2f})")
    if isinstance(r["gamma"], dict):
        s += ", gamma per mu = " + ", ".join(f"{r['gamma'][m]:.4g} +- {r['gamma_err'][m]:.2g}"
                                             for m in sorted(r["gamma"])) + " s"
    elif np.isfinite(r["gamma_err"]):
        s += f", gamma = {r['gamma']:.4g} +- {r['gamma_err']:.2g} s"
    else:
        s += f", gamma = 2 v_peak/g = {r['gamma']:.4g} s"
    if np.isfinite(r["c_err"]):
        s += f", c = {r['c']:.4g} +- {r['c_err']:.2g}"
    s += f", reduced chi2 = {r['reduced_chi2']:.3g} ({r['n_points']} points)"
    if r["at_bound"]:
        s += " -- AT THE BOUND of the search: " + ", ".join(r["at_bound"])
    return s


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="results.h5 of box3d sweeps in contact.friction x "
                    "scene.n_particles (one lateral size)")
    ap.add_argument("-o", "--output", default="fig7.png")
    ap.add_argument("--fig8", default=None, help="Fig. 8 output (default: fig8 beside -o)")
    ap.add_argument("--csv", default=None, help="prefix of the CSV files (default: beside -o)")
    ap.add_argument("--dimension", type=float, default=3.0)
    ap.add_argument("--primary", default=FITS[3], choices=FITS)
    ap.add_argument("--sigma", default="sem", choices=("sem", "pooled"),
                    help="weights: each point's standard error (as plot_fig6/9), or the pooled "
                    "relative standard error for all points")
    ap.add_argument("--note", default="", help="text added to the titles (the scale)")
    ap.add_argument("--tc-check", nargs="*", default=[], metavar="RUN.h5",
                    help="run files of the same points at another t_c, drawn filled in Fig. 7")
    a = ap.parse_args(argv)
    D = a.dimension
    pts = tdio.load_sweeps(a.results, load)
    if len(set((q["L"], q["Ly"]) for q in pts)) > 1:
        raise SystemExit("plot_fig7.py: the sweeps differ in L1 x L2; give one lateral size")
    pooled = assign_sigma(pts, a.sigma)
    print(f"{len(pts)} points (mu, N_L); pooled relative standard error {pooled:.3g}; weights: "
          f"{a.sigma}")
    for q in pts:
        print(f"mu = {q['mu']:g}, N_L = {q['N_L']:g} (N = {q['N']}): tau_r = {q['tau']:.4f} +- "
              f"{q['sigma']:.4f} s ({q['n']} runs)")
    fits = {k: fit_friction(pts, k, D) for k in FITS}
    for k, r in fits.items():
        print(f"fit ({k}): {fmt_fit(r)}")
    P = fits[a.primary]
    print(f"paper: k1 = 1/3 = {PAPER_K1:.4g}, k2 = 1/20 = {PAPER_K2:.4g}; primary fit: "
          f"{a.primary}")
    nl = np.array([q["N_L"] for q in pts])
    y1, y1e = rescaled(pts, P, D, True)
    y0, y0e = rescaled(pts, P, D, False)
    # the paper's f(mu) with the primary fit's gamma and c, for comparison
    Pp = dict(P, k1=PAPER_K1, k2=PAPER_K2)
    yp, _ = rescaled(pts, Pp, D, True)
    spread = {"before (f = 1)": (collapse_spread(nl, y0), mu_spread(nl, y0)),
              "after (fitted f)": (collapse_spread(nl, y1), mu_spread(nl, y1)),
              "paper's f (k1 = 1/3, k2 = 1/20)": (collapse_spread(nl, yp), mu_spread(nl, yp))}
    for k, (s, m) in spread.items():
        print(f"collapse {k}: rms of y - 1/N_L = {s:.4f}, mean relative spread of y across mu = "
              f"{m:.4f}")
    fmu = per_mu_factor(pts, P, D)
    for r in fmu:
        print(f"mu = {r['mu']:g}: alpha_mu = {r['alpha']:.4g} +- {r['alpha_err']:.2g} s (gamma "
              f"= {gamma_of(P, r['mu']):.4g} s), f from alpha_mu = {r['f']:.4f} [{r['f_lo']:.4f}, "
              f"{r['f_hi']:.4f}], fitted f = {float(friction_factor(r['mu'], P['k1'], P['k2'])):.4f}"
              f", paper's f = {float(friction_factor(r['mu'], PAPER_K1, PAPER_K2)):.4f}")

    tcc, tc_dropped = load_tc_check(a.tc_check)
    for d in tc_dropped:
        print("t_c check, left out:", d)
    for c in tcc:
        ref = [q for q in pts if q["mu"] == c["mu"] and q["N"] == c["N"]]
        c["ref_tau"] = ref[0]["tau"] if ref else math.nan
        c["ref_sem"] = ref[0]["sem"] if ref else math.nan
        c["diff"] = c["tau"] / c["ref_tau"] - 1.0 if ref else math.nan
        e = math.hypot(c["sem"] if np.isfinite(c["sem"]) else 0.0,
                       c["ref_sem"] if np.isfinite(c["ref_sem"]) else 0.0)
        c["diff_err"] = e / c["ref_tau"] if ref else math.nan
        print(f"t_c check: mu = {c['mu']:g}, N = {c['N']}, t_c = {c['t_c']:g} s: tau_r = "
              f"{c['tau']:.4f} s ({c['n']} runs: {', '.join(f'{x:.4f}' for x in c['members'])}) "
              f"against {c['ref_tau']:.4f} +- {c['ref_sem']:.4f} s in the sweep: "
              f"{100 * c['diff']:+.1f} +- {100 * c['diff_err']:.1f} %")
    mus = sorted(set(q["mu"] for q in pts))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    marks = "os^Dvp<>"
    L, Ly = pts[0]["L"], pts[0]["Ly"]
    x = np.geomspace(nl.min() * 0.8, nl.max() * 1.25, 200)
    q0 = pts[0]
    # Fig. 7
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for k, mu in enumerate(mus):
        c = colours[k % len(colours)]
        s = [q for q in pts if q["mu"] == mu]
        ax.errorbar([q["N_L"] for q in s], [q["tau"] for q in s], yerr=[q["sigma"] for q in s],
                    fmt=marks[k % len(marks)], color=c, mfc="none", capsize=2,
                    label=f"$\\mu$ = {mu:g}")
        ax.plot(x, model(mu, x, q0["eps"], q0["v_peak"], q0["gravity"], q0["threshold"], P["k1"],
                         P["k2"], gamma_of(P, mu), P["c"], D), "--", color=c, lw=0.9)
        for t in (t for t in tcc if t["mu"] == mu):
            ax.errorbar([t["N"] / (L * Ly)], [t["tau"]],
                        yerr=[t["sem"] if np.isfinite(t["sem"]) else 0.0],
                        fmt=marks[k % len(marks)], color=c, capsize=2, ms=5,
                        label=f"$\\mu$ = {mu:g}, $t_c$ = {t['t_c']:g} s ({t['n']} run"
                        f"{'s' if t['n'] > 1 else ''})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    nl_ticks(ax, nl)
    ax.set_xlabel("$N_L = N d^2/(L_1 L_2)$")
    ax.set_ylabel(r"$\tau_r$ (s)")
    g_txt = gamma_text(P)
    ax.set_title(f"box3d {L:g} d x {Ly:g} d, $\\varepsilon$ = {q0['eps']:g}; dashed: Eq. 21 with "
                 f"$\\tilde\\varepsilon = \\varepsilon f(\\mu)$, D = {D:g} ({a.primary})\n"
                 f"$k_1$ = {P['k1']:.3g} $\\pm$ {P['k1_err']:.2g}, $k_2$ = {P['k2']:.3g} $\\pm$ "
                 f"{P['k2_err']:.2g} (paper 1/3, 1/20), {g_txt}"
                 + (f", c = {P['c']:.3g}" if np.isfinite(P["c_err"]) else "")
                 + (f"\n{a.note}" if a.note else ""), fontsize=7)
    ax.legend(fontsize=7)
    tdplot.save(fig, a.output)

    # Fig. 8: before / after the f(mu) rescaling, and f(mu)
    out8 = a.fig8 or os.path.join(os.path.dirname(os.path.abspath(a.output)),
                                  os.path.basename(a.output).replace("fig7", "fig8")
                                  if "fig7" in os.path.basename(a.output) else "fig8.png")
    fig, axs = plt.subplots(1, 3, figsize=(13, 4.3))
    for panel, (yy, ye, title) in enumerate(((y0, y0e, "before: f = 1 (friction ignored)"),
                                              (y1, y1e, "after: fitted f($\\mu$)"))):
        ax = axs[panel]
        for k, mu in enumerate(mus):
            c = colours[k % len(colours)]
            idx = [i for i, q in enumerate(pts) if q["mu"] == mu]
            ax.errorbar(nl[idx], yy[idx], yerr=ye[idx], fmt=marks[k % len(marks)], color=c,
                        mfc="none", capsize=2, label=f"$\\mu$ = {mu:g}")
        ax.plot(x, 1.0 / x, "k-", lw=1.0, label="$1/N_L$")
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylim(min(-0.02, float(np.min(yy - ye)) * 1.5), max(2.0, float(np.max(yy + ye)) * 1.5))
        nl_ticks(ax, nl)
        ax.set_xlabel("$N_L$")
        ax.set_ylabel(r"$(\tau_r - \gamma)/(c\,\alpha(\tilde\varepsilon^D))$")
        key = "before (f = 1)" if panel == 0 else "after (fitted f)"
        ax.set_title(f"{title}\nrms of y - 1/N_L = {spread[key][0]:.3f}, spread across $\\mu$ = "
                     f"{spread[key][1]:.3f}", fontsize=7)
        ax.legend(fontsize=6)
    ax = axs[2]
    mm = np.array([r["mu"] for r in fmu])
    ff = np.array([r["f"] for r in fmu])
    lo = np.array([r["f_lo"] for r in fmu])
    hi = np.array([r["f_hi"] for r in fmu])
    pos = mm > 0
    xm = np.geomspace(max(mm[pos].min() * 0.5, 1e-4) if pos.any() else 1e-3,
                      max(mm.max() * 2, 1e-2), 200)
    yerr = np.vstack([np.nan_to_num(ff - hi, nan=0.0), np.nan_to_num(lo - ff, nan=0.0)])
    yerr = np.abs(yerr)
    ax.errorbar(mm[pos], ff[pos], yerr=yerr[:, pos], fmt="o", color="k", mfc="none", capsize=2,
                label="from per-$\\mu$ $\\alpha_\\mu$")
    ax.plot(xm, friction_factor(xm, P["k1"], P["k2"]), "-", color=colours[0],
            label=f"fitted: $k_1$ = {P['k1']:.3g}, $k_2$ = {P['k2']:.3g}")
    ax.plot(xm, friction_factor(xm, PAPER_K1, PAPER_K2), "--", color="0.5",
            label="paper: $k_1$ = 1/3, $k_2$ = 1/20")
    if (~pos).any():
        ax.axhline(float(ff[~pos][0]), color="0.7", lw=0.6, ls=":",
                   label=f"$\\mu$ = 0: f = {float(ff[~pos][0]):.3f}")
    ax.set_xscale("log")
    ax.set_xlabel(r"$\mu$")
    ax.set_ylabel(r"$f(\mu)$")
    ax.set_title(f"f($\\mu$): fitted ({a.primary}), and from each $\\mu$'s own "
                 f"$\\alpha_\\mu$\n(per-$\\mu$ fit of $\\tau_r - \\gamma = \\alpha_\\mu/N_L$, "
                 f"$\\gamma$ and c of the fit)", fontsize=7)
    ax.legend(fontsize=6)
    if a.note:
        fig.suptitle(a.note, fontsize=8)
    tdplot.save(fig, out8)

    prefix = a.csv or os.path.splitext(a.output)[0]
    with open(prefix + "_points.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["L_over_d", "mu", "N", "N_L", "n_members", "tau_r_mean_s", "tau_r_sigma_s"]
                   + [f"theory_s [{k}]" for k in FITS]
                   + ["y_before", "y_after", "y_err_after", "run_wall_time_sum_s", "file"])
        for i, q in enumerate(pts):
            w.writerow([q["L"], q["mu"], q["N"], q["N_L"], q["n"], f"{q['tau']:.6g}",
                        f"{q['sigma']:.4g}"]
                       + [f"{fits[k]['pred'][i]:.6g}" for k in FITS]
                       + [f"{y0[i]:.6g}", f"{y1[i]:.6g}", f"{y1e[i]:.4g}", f"{q['wall_s']:.4g}",
                          q["file"]])
    with open(prefix + "_fits.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["fit", "k1", "k1_err", "k2", "k2_err", "corr_k1_k2", "gamma_s", "gamma_err",
                    "c", "c_err", "reduced_chi2", "n_points", "at_bound", "primary"])
        for k, r in fits.items():
            if isinstance(r["gamma"], dict):
                g = ";".join(f"{r['gamma'][m]:.6g}" for m in sorted(r["gamma"]))
                ge = ";".join(f"{r['gamma_err'][m]:.4g}" for m in sorted(r["gamma"]))
            else:
                g, ge = f"{r['gamma']:.6g}", f"{r['gamma_err']:.4g}"
            w.writerow([k] + [f"{r[n]:.6g}" for n in ("k1", "k1_err", "k2", "k2_err",
                                                       "corr_k1_k2")]
                       + [g, ge] + [f"{r[n]:.6g}" for n in ("c", "c_err", "reduced_chi2")]
                       + [r["n_points"], ";".join(r["at_bound"]), k == a.primary])
        w.writerow([])
        w.writerow(["collapse", "rms_y_minus_1_over_NL", "mean_rel_spread_across_mu"])
        for k, (s, m) in spread.items():
            w.writerow([k, f"{s:.6g}", f"{m:.6g}"])
        w.writerow([])
        w.writerow(["mu", "alpha_mu_s", "alpha_mu_err", "f_from_alpha_mu", "f_lo", "f_hi",
                    "f_fitted", "f_paper"])
        for r in fmu:
            w.writerow([r["mu"], f"{r['alpha']:.6g}", f"{r['alpha_err']:.4g}", f"{r['f']:.6g}",
                        f"{r['f_lo']:.6g}", f"{r['f_hi']:.6g}",
                        f"{float(friction_factor(r['mu'], P['k1'], P['k2'])):.6g}",
                        f"{float(friction_factor(r['mu'], PAPER_K1, PAPER_K2)):.6g}"])
    print(f"wrote {prefix}_points.csv, {prefix}_fits.csv")
    if tcc:
        with open(prefix + "_tc_check.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["mu", "N", "t_c_s", "n_members", "tau_r_mean_s", "tau_r_sem_s",
                        "members_s", "sweep_tau_r_mean_s", "sweep_tau_r_sem_s", "difference",
                        "difference_err"])
            for c in tcc:
                w.writerow([c["mu"], c["N"], c["t_c"], c["n"], f"{c['tau']:.6g}",
                            f"{c['sem']:.4g}", ";".join(f"{x:.6g}" for x in c["members"]),
                            f"{c['ref_tau']:.6g}", f"{c['ref_sem']:.4g}", f"{c['diff']:.4g}",
                            f"{c['diff_err']:.4g}"])
        print(f"wrote {prefix}_tc_check.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
