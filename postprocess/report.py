#!/usr/bin/python3
"""The bridge's verdict report (docs/bridge.md, "The verdict report"): Markdown with PNG figures, from existing sweep
outputs, every number with the run file (or results table) it comes from.

    report.py --out OUTDIR [--runs-dir runs] [--dem A.h5 B.h5] [--bsr C.h5] [--eps-d X.h5 ...]
              [--calibration DIR] [--compare DIR] [--run missing|all] [--bootstrap 200]

Sections: the 1/N law (beta from the DEM sweeps of #2 and from the BSR sweep, uncertainties that
include the ensemble spread by a bootstrap over the members of each point, against beta = 1 and
the paper's 0.84 +- 0.01); the launch assumption (measured launch speed against v_peak, gamma and
beta with it); the eps^D rule (slot2d/box3d sweeps, when present); the engines' comparison and the
kernel calibration (when their outputs are present); a verdict per claim, by the rules of RULES
(printed at the top of the report; docs/bridge.md, "Reading the verdicts"): holds within 2 combined
sigma, marginal to 3, fails beyond; a beta only from an Eq. 5 fit that counts, else "no 1/N law".

Defaults: RUNS/fig2a/results.h5 and RUNS/fig2b/results.h5 (DEM), RUNS/bsr_beta/results.h5,
RUNS/bsr_calibrated/results.h5 and RUNS/bsr_collisional/results.h5 (BSR),
every RUNS/*/results.h5 whose case has scene.type slot2d or box3d (eps^D), RUNS/calibration and
RUNS/compare, RUNS/compare_calibrated, RUNS/compare_collisional* (each comparison also gets the verdict
"E(t) within rel. L2 of ln E 0.3 of the DEM's"). ``--run missing`` runs what is absent and has a case file (the sweeps in SWEEPS:
cases/fig2a, fig2b, bsr_beta, bsr_calibrated, epsd_slot2d, epsd_box3d, fig6_L5 ... fig6_L40; then
compare.py case and calibrate.py on cases/bridge_compare.toml); ``--run all`` reruns them (about
2 hours on 2 cores). Without --run nothing is run (seconds).
"""

import argparse
import csv
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tomllib

import numpy as np

import beta_table
import calibrate
import compare
import tdio
import tdtheory

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PAPER_BETA, PAPER_BETA_ERR = 0.84, 0.01
# The verdict rules (docs/bridge.md, "Reading the verdicts"; RULES below is printed in the report).
Z_HOLDS = 2.0           # |value - claim| <= 2 combined sigma: holds
Z_FAILS = 3.0           # > 3 combined sigma: fails, whatever the relative size; between: marginal
REL_INCONCLUSIVE = 0.10  # within 2 sigma, but the combined sigma > 10 % of the claim: inconclusive
# An Eq. 5 fit of one data set counts (its beta is judged) only if all of these hold; else the
# set shows "no 1/N law", with the reasons.
FIT_MIN_N = 8           # distinct N values with an ensemble-mean tau_r
FIT_ALPHA_Z = 3.0       # alpha > 0 by 3 sigma: alpha / alpha_err > 3
FIT_TREND_P = 0.05      # tau_r decreasing in N: Spearman rho(N, tau_r) < 0, one-sided p < 0.05
FIT_MAX_CHI2 = 5.0      # reduced chi^2 of the fit (the sweep's weights) < 5
NO_LAW = "no 1/N law"
RULES = [
    f"A claim (a value with its error sigma_v against a claimed value with its error sigma_c) is "
    f"judged by z = (value - claim)/sqrt(sigma_v^2 + sigma_c^2): **holds** if |z| <= {Z_HOLDS:g}; "
    f"**marginal (z sigma)** if {Z_HOLDS:g} < |z| <= {Z_FAILS:g}; **fails** if |z| > {Z_FAILS:g}, "
    "however small the relative difference; **inconclusive** if |z| <= "
    f"{Z_HOLDS:g} but the combined sigma exceeds {REL_INCONCLUSIVE:.0%} of the claim (the data "
    "cannot tell); **not available** without a value or without an error bar.",
    f"A beta counts only from an Eq. 5 fit (tau_r = alpha/N^beta + gamma, the sweep's /fits, i.e. "
    f"`tapdecay fit`) of a data set with >= {FIT_MIN_N} N values, alpha > 0 by {FIT_ALPHA_Z:g} "
    f"sigma, tau_r decreasing in N (Spearman rank correlation of the ensemble means with N "
    f"negative, one-sided p < {FIT_TREND_P:g}) and reduced chi^2 < {FIT_MAX_CHI2:g}. A sweep with "
    f"no such set gets **{NO_LAW}**, with the reason(s) of each set; its betas are shown, not "
    "judged.",
    "Every verdict line prints the numbers it rests on: the values, their sigmas and z.",
]


# --------------------------------------------------------------------------- verdicts

def verdict(value, err, claim, claim_err=0.0, rel_inconclusive=REL_INCONCLUSIVE, z_holds=Z_HOLDS,
            z_fails=Z_FAILS):
    """The verdict of RULES and z = (value - claim)/sqrt(err^2 + claim_err^2): 'holds',
    'inconclusive', 'marginal (2.4 sigma)', 'fails' or 'not available' (no value, no claim, or no
    finite error bar)."""
    if not (math.isfinite(value) and math.isfinite(claim) and math.isfinite(err)
            and math.isfinite(claim_err or 0.0)):
        return "not available", float("nan")
    comb = math.hypot(err, claim_err or 0.0)
    z = (value - claim) / comb if comb > 0 else (0.0 if value == claim else math.copysign(
        math.inf, value - claim))
    if abs(z) <= z_holds:
        if claim != 0 and comb > rel_inconclusive * abs(claim):
            return "inconclusive", z
        return "holds", z
    if abs(z) <= z_fails:
        return f"marginal ({abs(z):.1f} sigma)", z
    return "fails", z


def evidence(name, value, err, claim, claim_err, z, digits=4):
    """'NAME = v +- e against c +- ce: +x.x sigma (combined sigma s)', the numbers a verdict
    rests on."""
    comb = math.hypot(err, claim_err or 0.0) if math.isfinite(err) else float("nan")
    c = f"{claim:.{digits}g}" + (f" +- {claim_err:.{digits}g}" if claim_err else "")
    return (f"{name} = {value:.{digits}g} +- {err:.{digits}g} against {c}: {z:+.1f} sigma "
            f"(combined sigma {comb:.{digits}g})")


def decreasing_in_n(n, tau):
    """Spearman's rank correlation rho of tau with N and its one-sided p value for rho < 0."""
    from scipy.stats import spearmanr
    n, tau = np.asarray(n, dtype=float), np.asarray(tau, dtype=float)
    if n.size < 3 or np.unique(n).size < 3:
        return float("nan"), float("nan")
    r = spearmanr(n, tau, alternative="less")
    return float(r.statistic if hasattr(r, "statistic") else r.correlation), float(r.pvalue)


def fit_gate(row, n, tau):
    """Why an Eq. 5 fit (a /fits row) of a data set (its points n, ensemble-mean tau with a finite
    tau) does not count, by RULES: a list of reasons ([] if it counts) and the numbers checked."""
    reasons = []
    ok = np.isfinite(np.asarray(tau, dtype=float))
    n, tau = np.asarray(n, dtype=float)[ok], np.asarray(tau, dtype=float)[ok]
    n_values = int(np.unique(n).size)
    if n_values < FIT_MIN_N:
        reasons.append(f"{n_values} N values (< {FIT_MIN_N})")
    a, ae = float(row.get("alpha", math.nan)), float(row.get("alpha_err", math.nan))
    chi2 = float(row.get("reduced_chi2", math.nan))
    za = a / ae if (math.isfinite(ae) and ae > 0) else (math.copysign(math.inf, a) if
                                                         math.isfinite(a) else math.nan)
    if not tdio.usable_beta(row):
        reasons.append("the Eq. 5 fit did not converge")
    else:
        if not za > FIT_ALPHA_Z:
            reasons.append(f"alpha = {a:.3g} +- {ae:.2g} s is not > 0 by {FIT_ALPHA_Z:g} sigma "
                           f"({za:+.1f} sigma)")
        if not chi2 < FIT_MAX_CHI2:
            reasons.append(f"reduced chi^2 = {chi2:.3g} (>= {FIT_MAX_CHI2:g})")
    rho, p = decreasing_in_n(n, tau)
    if not (rho < 0 and p < FIT_TREND_P):
        trend = "rises" if rho > 0 else "does not decrease"
        reasons.append(f"tau_r {trend} with N (Spearman rho = {rho:+.2f}, one-sided p = {p:.2g})")
    return reasons, {"n_values": n_values, "alpha_z": za, "rho": rho, "p": p, "chi2": chi2}


# --------------------------------------------------------------------------- fits

def set_members(res):
    """{set: [(N, array of member tau_r at rest), ...]} from /runs and /points."""
    pts, runs = res["points"], res["runs"]
    set_of = {int(p): int(s) for p, s in zip(pts["point"], pts["set"])}
    n_of = {int(p): float(n) for p, n in zip(pts["point"], pts["n_particles"])}
    by_point = {}
    for p, st, tau in zip(runs["point"], runs["status"], runs["tau_r"]):
        if tdio.to_str(st) == "at_rest" and math.isfinite(float(tau)):
            by_point.setdefault(int(p), []).append(float(tau))
    out = {}
    for p, taus in by_point.items():
        out.setdefault(set_of[p], []).append((n_of[p], np.asarray(taus)))
    for s in out:
        out[s].sort(key=lambda x: x[0])
    return out


def bootstrap_betas(res, n_boot=200, seed=1):
    """Per set: the std of beta over bootstrap resamples of the ensemble members of every point
    (mean tau_r and its sem recomputed, Eq. 5 refitted by tapdecay fit with the sweep's weights
    sqrt(sem^2 + (1e-3 tau)^2); nan where a fit does not converge). Returns ({set: std}, sets,
    [per-replicate arrays of betas by set])."""
    rng = np.random.default_rng(seed)
    members = set_members(res)
    fits = {int(r["set"]): r for r in tdio.fit_rows(res)}
    sets = sorted(s for s in members if s in fits and tdio.usable_beta(fits[s]))
    samples = []  # (b, j, (n, tau, sigma)), drawn in the order the seed fixes
    for j, s in enumerate(sets):
        n = np.array([m[0] for m in members[s]])
        for b in range(n_boot):
            tau, sig = [], []
            for _, taus in members[s]:
                x = rng.choice(taus, size=taus.size, replace=True)
                tau.append(x.mean())
                sem = x.std(ddof=1) / math.sqrt(x.size) if x.size > 1 else 0.0
                sig.append(math.hypot(sem, 1e-3 * x.mean()))
            samples.append((b, j, (n, np.array(tau), np.array(sig))))
    reps = np.full((n_boot, len(sets)), np.nan)
    fitted = tdtheory.fit_rest_time([x[2] for x in samples]) if samples else []
    for (b, j, _), f in zip(samples, fitted):
        if f["converged"]:
            reps[b, j] = f["beta"]
    std = {s: float(np.nanstd(reps[:, j], ddof=1)) for j, s in enumerate(sets)}
    return std, sets, reps


def beta_estimate(results_list, labels, n_boot):
    """Mean beta over the distinct data sets (a set (eps, A/d) in several files counts once, from
    the first), with sem over the sets, the bootstrap std of that mean (ensemble spread), and the
    total sqrt(sem^2 + boot^2). Also the per-set rows."""
    seen, rows, rep_cols = set(), [], []
    for res, lab in zip(results_list, labels):
        std, sets, reps = bootstrap_betas(res, n_boot) if n_boot > 0 else ({}, [], None)
        pts = res["points"]
        for r in tdio.fit_rows(res):
            sel = np.asarray(pts["set"]) == int(r["set"])
            reasons, checked = fit_gate(r, np.asarray(pts["n_particles"], dtype=float)[sel],
                                        np.asarray(pts["tau_r_mean"], dtype=float)[sel])
            key = (round(float(r["restitution"]), 9), round(float(r["amplitude_over_d"]), 9))
            dup = key in seen
            seen.add(key)
            s = int(r["set"])
            rows.append({"file": res["path"], "sweep": lab, "set": s, "label": tdio.to_str(r["label"]),
                         "beta": float(r["beta"]), "beta_err": float(r["beta_err"]),
                         "beta_boot": std.get(s, float("nan")), "alpha": float(r["alpha"]),
                         "gamma": float(r["gamma"]), "gamma_err": float(r["gamma_err"]),
                         "gamma_theory": float(r.get("gamma_theory", float("nan"))),
                         "gamma_launch": float(r.get("gamma_launch", float("nan"))),
                         "beta_gamma_theory": float(r.get("beta_gamma_theory", float("nan"))),
                         "beta_gamma_launch": float(r.get("beta_gamma_launch", float("nan"))),
                         "chi2": float(r["reduced_chi2"]), "duplicate": dup,
                         "usable": tdio.usable_beta(r), "counts": not reasons,
                         "reasons": reasons, "alpha_err": float(r.get("alpha_err", math.nan)),
                         **{f"gate_{k}": v for k, v in checked.items()}})
            if not dup and not reasons and reps is not None and s in sets:
                rep_cols.append(reps[:, sets.index(s)])
    # Only the sets whose Eq. 5 fit counts (RULES) enter the estimate.
    use = [r for r in rows if r["counts"] and not r["duplicate"]]
    betas = np.array([r["beta"] for r in use])
    n = betas.size
    out = {"rows": rows, "n_sets": n, "mean": float(betas.mean()) if n else float("nan")}
    out["sem"] = float(betas.std(ddof=1) / math.sqrt(n)) if n > 1 else (
        use[0]["beta_err"] if n == 1 else float("nan"))
    if rep_cols:
        cols = np.column_stack(rep_cols)
        means = cols[np.all(np.isfinite(cols), axis=1)].mean(axis=1)  # replicates fitted in full
        out["boot"] = float(np.std(means, ddof=1)) if means.size > 1 else float("nan")
    else:
        out["boot"] = float("nan")
    out["total"] = math.hypot(out["sem"], out["boot"] if math.isfinite(out["boot"]) else 0.0)
    out["method"] = "mean over the data sets whose Eq. 5 fit counts"
    # With no set that counts: the sweep shows no 1/N law; the betas it has are shown, not judged.
    shown = [r for r in rows if r["usable"] and not r["duplicate"]]
    b = np.array([r["beta"] for r in shown])
    out["unjudged"] = (float(b.mean()) if b.size else float("nan"),
                       float(b.std(ddof=1) / math.sqrt(b.size)) if b.size > 1 else (
                           shown[0]["beta_err"] if b.size == 1 else float("nan")), int(b.size))
    fa = (results_list[0].get("fits") or {}).get("_attrs", {}) if len(results_list) == 1 else {}
    out["joint"] = (float(fa.get("beta_joint", float("nan"))),
                    float(fa.get("beta_joint_err", float("nan"))))
    out["no_law"] = [] if n else [f"{r['label']}: " + "; ".join(r["reasons"])
                                  for r in rows if not r["duplicate"]] or ["no Eq. 5 fit"]
    for key in ("beta_gamma_theory", "beta_gamma_launch"):
        v = np.array([r[key] for r in use if math.isfinite(r[key])])
        out[key] = (float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))) if v.size > 1 \
            else (float("nan"), float("nan"))
    return out


# --------------------------------------------------------------------------- eps^D

# The lateral sizes over d of each scene (docs/model.md, "Slots and boxes": box3d is L1 x L2, slot2d
# L1 x d, so its scene.width_y_over_d, present in every resolved case, is not used).
MIN_POINTS_D = 3  # a D from fewer points is not reported
LATERAL_KEYS = {"box3d": ("width_x_over_d", "width_y_over_d"), "slot2d": ("width_x_over_d",)}
# The swept keys Eq. 21 describes (N_L, eps, and the tap through v_peak); a sweep of any other key
# (e.g. walls.restitution, Fig. 9) is not an eps^D data set and is not evaluated.
EQ21_KEYS = ("scene.n_particles", "contact.restitution", "tap.amplitude_over_d", "tap.frequency")


def unmodelled_keys(swept):
    """The swept keys that Eq. 21 does not contain (see EQ21_KEYS)."""
    return [k for k in swept if k not in EQ21_KEYS]


def lateral_columns(case_text, points, kind="box3d"):
    """N_c = product of the lateral sizes over d (from the swept columns of /points or the case's
    [scene] keys named in LATERAL_KEYS[kind]); None with the reason if none is found."""
    try:
        case = tomllib.loads(case_text)
    except tomllib.TOMLDecodeError as exc:
        return None, f"case not readable ({exc})"
    scene = case.get("scene", {})
    n = points["_n"]
    nc = np.ones(n)
    found = []
    keys = LATERAL_KEYS.get(kind, ())
    for key in keys:
        col = f"scene.{key}"
        if col in points:
            nc *= np.asarray(points[col], dtype=float)
            found.append(col)
        elif key in scene:
            nc *= float(scene[key])
            found.append(key)
    if not found:
        return None, ("no lateral size among scene." + ", scene.".join(keys)
                      + f" (scene keys: {', '.join(sorted(scene))})")
    return nc, ", ".join(found)


def fit_dimension(eps, v_peak, gravity, threshold, n_l, tau, sigma):
    """D of Eq. 21: tau = alpha(eps^D)/N_L + gamma (gamma = 2 v_peak/g, alpha of Eq. 15 with the
    self-consistent n_r, both from tapdecay's theory), by weighted least squares in D on [0.3, 6];
    its error from the curvature of chi^2, scaled by the reduced chi^2; and the collapse spread:
    the std of ln((tau - gamma) N_L / alpha(eps^D)) (0 for a perfect collapse on the master curve
    1/N_L)."""
    from scipy.optimize import minimize_scalar
    gamma = tdtheory.gamma_launch(v_peak, gravity)

    def alpha_d(D):
        return tdtheory.alpha_self_consistent(eps ** D, v_peak, gravity, threshold)

    def chi2(D):
        model = alpha_d(D) / n_l + gamma
        return float(np.sum(((tau - model) / sigma) ** 2))

    res = minimize_scalar(chi2, bounds=(0.3, 6.0), method="bounded", options={"xatol": 1e-6})
    D = float(res.x)
    h = 1e-3 * max(D, 1.0)
    curv = (chi2(D + h) - 2 * chi2(D) + chi2(D - h)) / h ** 2
    dof = max(tau.size - 1, 1)
    red = chi2(D) / dof
    err = math.sqrt(2.0 / curv * max(red, 1.0)) if curv > 0 else float("nan")
    y = (tau - gamma) * n_l / alpha_d(D)
    ok = y > 0
    spread = float(np.std(np.log(y[ok]), ddof=1)) if ok.sum() > 1 else float("nan")
    return {"D": D, "D_err": err, "reduced_chi2": red, "spread": spread, "n": int(tau.size)}


def eps_d_section(paths):
    """Markdown lines and verdict rows of the eps^D rule from slot2d/box3d sweeps."""
    lines, verdicts = ["## 3. The eps^D rule (slot2d, box3d)", ""], []
    expected = {"slot2d": 2.0, "box3d": 3.0}
    found = {}
    for p in paths:
        try:
            res = tdio.read_results(p, points=("n_particles", "tau_r_mean", "gravity"))
        except tdio.TdioError:
            continue
        case = tdio.to_str(res["attrs"].get("case", ""))
        try:
            kind = tomllib.loads(case).get("scene", {}).get("type", "")
        except tomllib.TOMLDecodeError:
            kind = ""
        if kind in expected:
            found.setdefault(kind, []).append((p, res, case))
    for kind, D0 in expected.items():
        if kind not in found:
            lines.append(f"- **{kind}: not available** (no sweep with scene.type = \"{kind}\" "
                         "among the inputs). "
                         "Nothing is claimed.")
            verdicts.append((f"eps -> eps^D, D = {D0:g} ({kind})", "not available", "no data"))
            continue
        for p, res, case in found[kind]:
            pts = res["points"]
            other = unmodelled_keys(tdio.swept_keys(res))
            if other:
                lines.append(f"- {kind} `{p}`: sweeps {', '.join(other)}, which Eq. 21 does not "
                             "contain. Not evaluated.")
                continue
            nc, why = lateral_columns(case, pts, kind)
            if nc is None:
                lines.append(f"- {kind} `{p}`: found, but N_c is not derivable: {why}. "
                             "Not evaluated.")
                verdicts.append((f"eps^D, D = {D0:g} ({kind})", "not available", why))
                continue
            tau = np.asarray(pts["tau_r_mean"], dtype=float)
            sem = np.asarray(pts.get("tau_r_sem", np.zeros_like(tau)), dtype=float)
            ok = np.isfinite(tau) & (tau > 0)
            if ok.sum() < MIN_POINTS_D:
                why = f"{int(ok.sum())} point(s) at rest, fewer than {MIN_POINTS_D} to fit D"
                lines.append(f"- {kind} `{p}`: found, {why}. Not evaluated.")
                verdicts.append((f"eps -> eps^D, D = {D0:g} ({kind})", "not available",
                                 f"{why}, `{p}`"))
                continue
            g = np.asarray(pts["gravity"], dtype=float)[ok]
            fit = fit_dimension(np.asarray(pts["restitution"], dtype=float)[ok],
                                np.asarray(pts["v_peak"], dtype=float)[ok], g,
                                float(np.asarray(pts["threshold"], dtype=float)[0]),
                                np.asarray(pts["n_particles"], dtype=float)[ok] / nc[ok], tau[ok],
                                np.hypot(np.nan_to_num(sem[ok]), 1e-3 * tau[ok]))
            v, z = verdict(fit["D"], fit["D_err"], D0)
            lines.append(f"- {kind} `{p}` (N_c from {why}): D = {fit['D']:.3f} +- "
                         f"{fit['D_err']:.3f} over {fit['n']} points (reduced chi^2 "
                         f"{fit['reduced_chi2']:.3g}); collapse spread of ln((tau_r - gamma) N_L/"
                         f"alpha(eps^D)) = {fit['spread']:.3f}; expected D = {D0:g}: **{v}** "
                         f"({z:+.1f} sigma)")
            verdicts.append((f"eps -> eps^D, D = {D0:g} ({kind})", v,
                             evidence("D", fit["D"], fit["D_err"], D0, 0.0, z, 3)
                             + f", reduced chi^2 {fit['reduced_chi2']:.3g}, `{p}`"))
            # The same with the bed's measured launch speed v0 in gamma and in alpha's prefactor
            # (Eq. 15 with v0, as section 2's "gamma at launch"): the beds leave at ~1.9 v_peak,
            # which the v_peak fit above can only absorb into eps^D.
            v0 = np.asarray(pts.get("launch_velocity_mean", np.full_like(tau, np.nan)),
                            dtype=float)[ok]
            if np.all(np.isfinite(v0) & (v0 > 0)):
                fl = fit_dimension(np.asarray(pts["restitution"], dtype=float)[ok], v0, g,
                                   float(np.asarray(pts["threshold"], dtype=float)[0]),
                                   np.asarray(pts["n_particles"], dtype=float)[ok] / nc[ok],
                                   tau[ok], np.hypot(np.nan_to_num(sem[ok]), 1e-3 * tau[ok]))
                vl, zl = verdict(fl["D"], fl["D_err"], D0)
                vpk = np.asarray(pts["v_peak"], dtype=float)[ok]
                lines.append(f"  - with the measured launch speed (v0/v_peak = "
                             f"{np.min(v0 / vpk):.2f}-{np.max(v0 / vpk):.2f}): D = {fl['D']:.3f} "
                             f"+- {fl['D_err']:.3f} (reduced chi^2 {fl['reduced_chi2']:.3g}); "
                             f"collapse spread {fl['spread']:.3f}: **{vl}** ({zl:+.1f} sigma)")
                verdicts.append((f"eps -> eps^D, D = {D0:g} ({kind}, launch-speed theory)", vl,
                                 evidence("D", fl["D"], fl["D_err"], D0, 0.0, zl, 3)
                                 + f", reduced chi^2 {fl['reduced_chi2']:.3g}, `{p}`"))
    lines.append("")
    return lines, verdicts


# --------------------------------------------------------------------------- sections

def fmt_pm(v, e):
    return beta_table.fmt_pm(v, e)


def beta_section(title, results, labels, n_boot, out, fig_name, engine):
    lines = [title, ""]
    if not results:
        return lines + ["Not available: no results file (see --run).", ""], None
    est = beta_estimate(results, labels, n_boot)
    lines += ["Inputs: " + ", ".join(f"`{r['path']}`" for r in results), "",
              "| sweep | data set | beta (fit) | beta, ensemble bootstrap std | alpha (s) | "
              "gamma (s) | gamma Eq. 7 (s) | gamma 2 v_launch/g (s) | beta, gamma at Eq. 7 | "
              "beta, gamma at launch | chi2_red | N values | Spearman rho (p) | Eq. 5 fit counts |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in est["rows"]:
        note = " (duplicate, not counted)" if r["duplicate"] else ""
        note += "" if r["usable"] else " (no fit)"
        gate = "yes" if r["counts"] else "no: " + "; ".join(r["reasons"])
        lines.append(f"| {r['sweep']} | {r['label']}{note} | {fmt_pm(r['beta'], r['beta_err'])} | "
                     f"{r['beta_boot']:.3g} | {fmt_pm(r['alpha'], r['alpha_err'])} | "
                     f"{fmt_pm(r['gamma'], r['gamma_err'])} | "
                     f"{r['gamma_theory']:.4g} | {r['gamma_launch']:.4g} | "
                     f"{r['beta_gamma_theory']:.4g} | {r['beta_gamma_launch']:.4g} | {r['chi2']:.3g} | "
                     f"{r['gate_n_values']} | {r['gate_rho']:+.2f} ({r['gate_p']:.2g}) | {gate} |")
    if est["n_sets"] > 0:
        lines += ["", f"{engine}: beta = **{est['mean']:.4f} +- {est['total']:.4f}** (mean over "
                  f"{est['n_sets']} distinct data sets whose Eq. 5 fit counts; sem over the sets "
                  f"{est['sem']:.4f}, ensemble bootstrap std of the mean {est['boot']:.4f} from "
                  f"{n_boot} resamples of the members of every point, combined in quadrature).", ""]
    else:
        ub, ube, un = est["unjudged"]
        jb, jbe = est["joint"]
        lines += ["", f"{engine}: **{NO_LAW}**: no data set's Eq. 5 fit counts. Shown, not judged: "
                  f"beta = {ub:.4f} +- {ube:.4f} (mean over {un} converged fits, sem)"
                  + (f", joint fit beta = {jb:.4f} +- {jbe:.4f}" if math.isfinite(jb) else "")
                  + ".", ""]
    for res, lab in zip(results, labels):
        tau = np.asarray(res["points"]["tau_r_mean"], dtype=float)
        n = np.asarray(res["points"]["n_particles"], dtype=float)
        lines.append(f"- {lab}: tau_r (ensemble means) from {np.nanmin(tau):.4g} s to "
                     f"{np.nanmax(tau):.4g} s over N = {n.min():g}..{n.max():g} "
                     f"({res['points']['_n']} points)")
    lines.append("")
    png = os.path.join(out, fig_name)
    compare.plot_sweeps(results, labels, png)
    lines += [f"![tau_r(N), {engine}]({fig_name})", ""]
    return lines, est


def launch_section(results, labels):
    lines = ["## 2. The launch assumption", "",
             "The theory launches the bed at v_peak (gamma = 2 v_peak/g, Eq. 7). Measured: the "
             "centre-of-mass speed when the bed last leaves the base (`launch_velocity_mean` of "
             "/points).", "",
             "| sweep | points | launch/v_peak mean | min | max | file |", "|---|---|---|---|---|---|"]
    ratios_all = []
    for res, lab in zip(results, labels):
        p = res["points"]
        r = np.asarray(p["launch_velocity_mean"], dtype=float) / np.asarray(p["v_peak"], dtype=float)
        r = r[np.isfinite(r)]
        ratios_all.append(r)
        lines.append(f"| {lab} | {r.size} | {r.mean():.4f} | {r.min():.4f} | {r.max():.4f} | "
                     f"`{res['path']}` |")
    allr = np.concatenate(ratios_all) if ratios_all else np.array([])
    return lines + [""], allr


E_DISTANCE_BOUND = 0.3


def energy_distance_verdict(cmp_dir):
    """The verdict on one engines' comparison (compare.py runs/case output): the continuum's E(t)
    within a relative L2 distance of ln E of 0.3 of the DEM's (compare.rel_l2_ln_energy, the
    DEM the reference). No sigma: a bound, held or not."""
    path = os.path.join(cmp_dir, "compare_table.csv")
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        rows = [r for r in csv.DictReader(fh) if r["quantity"].startswith("rel. L2 of ln E")]
    if not rows:
        return []
    l2 = float(rows[0]["b_minus_a"])
    v = "holds" if l2 <= E_DISTANCE_BOUND else "fails"
    return [(f"E(t) within rel. L2 of ln E {E_DISTANCE_BOUND} of the DEM's (`{cmp_dir}`)", v,
             f"rel. L2 = {l2:.4f} ({rows[0]['quantity']}; bound {E_DISTANCE_BOUND}), "
             f"`{path}`")]


def read_calibration(path):
    f = os.path.join(path, "calibration.json")
    if not os.path.exists(f):
        return None
    with open(f) as fh:
        return json.load(fh)


def beta_verdicts(name, est, src):
    """The verdict rows of the 1/N law of one engine (RULES): beta against 1 and against the
    paper's 0.84 +- 0.01 (free fits), and the paper's beta with gamma held at Eq. 7; or, with no
    data set whose Eq. 5 fit counts, "no 1/N law" with the reasons."""
    where = ", ".join(f"`{p}`" for p in src) or "no data"
    claims = (f"1/N law, beta = 1 ({name})", f"paper's beta = 0.84 +- 0.01 ({name})")
    if est is None:
        return [(c, "not available", "no sweep") for c in claims]
    if est["n_sets"] == 0:
        ub, ube, un = est["unjudged"]
        jb, jbe = est["joint"]
        shown = ([f"{ub:.4f} +- {ube:.4f} over {un} converged fits"] if un else []) + (
            [f"joint fit {jb:.4f} +- {jbe:.4f}"] if math.isfinite(jb) else [])
        why = (" / ".join(est["no_law"]) + (f" (beta shown, not judged: {'; '.join(shown)})"
                                             if shown else "") + f", {where}")
        rows = [(c, NO_LAW, why) for c in claims]
        bt = [r["beta_gamma_theory"] for r in est["rows"]
              if not r["duplicate"] and math.isfinite(r["beta_gamma_theory"])]
        if bt:
            rows.append((f"paper's beta, gamma held at Eq. 7 ({name})", NO_LAW,
                         f"judged only over the sets whose free Eq. 5 fit counts: none (section 1); "
                         f"shown, not judged: beta = {np.mean(bt):.4f} "
                         f"(mean over {len(bt)} sets), {where}"))
        return rows
    n_out = sum(1 for r in est["rows"] if not r["duplicate"] and not r["counts"])
    left = (f"; {n_out} set(s) left out: " + " / ".join(
        f"{r['label']}: " + "; ".join(r["reasons"]) for r in est["rows"]
        if not r["duplicate"] and not r["counts"])) if n_out else ""
    base = f" (mean over {est['n_sets']} set(s) whose Eq. 5 fit counts{left}), {where}"
    rows = []
    for c, claim, claim_err in ((claims[0], 1.0, 0.0), (claims[1], PAPER_BETA, PAPER_BETA_ERR)):
        v, z = verdict(est["mean"], est["total"], claim, claim_err)
        rows.append((c, v, evidence("beta", est["mean"], est["total"], claim, claim_err, z) + base))
    bt, bte = est["beta_gamma_theory"]
    if math.isfinite(bt):
        v, z = verdict(bt, bte, PAPER_BETA, PAPER_BETA_ERR)
        rows.append((f"paper's beta, gamma held at Eq. 7 ({name})", v,
                     evidence("beta", bt, bte, PAPER_BETA, PAPER_BETA_ERR, z)
                     + " (sem over the same sets; the fixed-gamma fits' own alpha and chi^2 are "
                       "not in /fits and not checked)" + base))
    return rows


# --------------------------------------------------------------------------- running

def tapdecay_sweep(exe, case, runs_dir, force):
    cmd = [exe, "sweep", case, "--set", f"output.directory={runs_dir}"] + (["--force"] if force else [])
    sys.stdout.write("running: " + " ".join(cmd) + "\n")
    sys.stdout.flush()
    subprocess.run(cmd, check=True)


SWEEPS = ("fig2a", "fig2b", "bsr_beta", "bsr_calibrated", "epsd_slot2d", "epsd_box3d",
          "fig6_L5", "fig6_L10", "fig6_L20", "fig6_L40")


def run_missing(args):
    exe = compare.find_tapdecay(args.tapdecay)
    force = args.run == "all"
    # Every sweep the report reads: the 1D DEM sets, the continuum's, and the slot2d and
    # box3d beds of the eps^D fit and the Fig. 6 collapse (fig6_L20 and fig6_L40 take ~40 and
    # ~20 CPU-minutes).
    for name in SWEEPS:
        case = os.path.join(ROOT, "cases", f"{name}.toml")
        res = os.path.join(args.runs_dir, name, "results.h5")
        if os.path.exists(res) and not force:
            continue
        if not os.path.exists(case):
            sys.stdout.write(f"skipped {name}: no {case}\n")
            continue
        tapdecay_sweep(exe, case, args.runs_dir, force)
    case = os.path.join(ROOT, "cases", "bridge_compare.toml")
    cmp_dir = os.path.join(args.runs_dir, "compare")
    if force or not os.path.exists(os.path.join(cmp_dir, "compare_table.md")):
        compare.cmd_case(case, cmp_dir, [], exe)
    cal_dir = os.path.join(args.runs_dir, "calibration")
    if force or not os.path.exists(os.path.join(cal_dir, "calibration.json")):
        subprocess.run([sys.executable, os.path.join(HERE, "calibrate.py"), case, "--out",
                        cal_dir, "--tapdecay", exe], check=True)


# --------------------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(prog="report.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--runs-dir", default="runs")
    ap.add_argument("--dem", nargs="*", default=None)
    ap.add_argument("--bsr", nargs="*", default=None)
    ap.add_argument("--eps-d", nargs="*", default=None)
    ap.add_argument("--calibration", nargs="*", default=None,
                    help="calibrate.py output folders (default: RUNS/calibration, "
                         "RUNS/calibration_tau)")
    ap.add_argument("--compare", nargs="*", default=None,
                    help="compare.py output folders (default: RUNS/compare, RUNS/compare_calibrated)")
    ap.add_argument("--run", choices=("missing", "all"), default=None)
    ap.add_argument("--bootstrap", type=int, default=200)
    ap.add_argument("--tapdecay", default=None)
    args = ap.parse_args(argv)
    rd = args.runs_dir
    if args.run:
        run_missing(args)
    dem = args.dem if args.dem is not None else [
        p for p in (os.path.join(rd, "fig2a", "results.h5"), os.path.join(rd, "fig2b", "results.h5"))
        if os.path.exists(p)]
    bsr = args.bsr if args.bsr is not None else [
        p for p in (os.path.join(rd, "bsr_beta", "results.h5"),
                    os.path.join(rd, "bsr_calibrated", "results.h5"),
                    os.path.join(rd, "bsr_collisional", "results.h5")) if os.path.exists(p)]
    eps_d = args.eps_d if args.eps_d is not None else sorted(glob.glob(os.path.join(rd, "*",
                                                                               "results.h5")))
    cal_dirs = args.calibration if args.calibration else [
        d for d in (os.path.join(rd, "calibration"), os.path.join(rd, "calibration_tau"))
        if os.path.isdir(d)] or [os.path.join(rd, "calibration")]
    cmp_dirs = args.compare if args.compare else [
        d for d in (os.path.join(rd, "compare"), os.path.join(rd, "compare_calibrated"))
        if os.path.isdir(d)] + sorted(glob.glob(os.path.join(rd, "compare_collisional*"))) or [
        os.path.join(rd, "compare")]
    os.makedirs(args.out, exist_ok=True)

    need = ("point", "set", "n_particles", "tau_r_mean", "tau_r_std", "launch_velocity_mean",
            "v_peak")
    read = lambda ps: [tdio.read_results(p, points=need, runs=("point", "status", "tau_r"),
                                         fits=("set", "beta", "beta_err")) for p in ps]
    dem_res, bsr_res = read(dem), read(bsr)
    dem_lab, bsr_lab = tdio.unique_tags(dem), tdio.unique_tags(bsr)

    md = ["# tapdecay bridge report: the 1/N law, the launch assumption, the eps^D rule", "",
          f"Generated by `postprocess/report.py` (tapdecay "
          f"{tdio.to_str(dem_res[0]['attrs'].get('tapdecay_version', '?')) if dem_res else '?'}). "
          "Every number below is read from the file named next to it.", "",
          "## The verdict rules", ""] + [f"- {r}" for r in RULES] + [
          "- The kernel calibration (section 5) has no sigma: its claim holds for a mean relative "
          "L2 distance of ln E <= 0.1, is marginal up to 0.3 and fails beyond.", ""]
    verdicts = []

    lines, dem_est = beta_section("## 1. The 1/N law: tau_r = alpha/N^beta + gamma (Eq. 5)\n\n"
                                  "### 1a. DEM (1D sets)", dem_res, dem_lab,
                                  args.bootstrap, args.out, "beta_dem.png", "DEM")
    md += lines
    blocks = [("DEM", dem_est, dem)]
    if not bsr_res:
        md += ["### 1b. Continuum (BSR)", "", "Not available: no results file (see --run).", ""]
        blocks.append(("BSR", None, []))
    for k, (res, lab) in enumerate(zip(bsr_res, bsr_lab)):
        case = tomllib.loads(tdio.to_str(res["attrs"].get("case", "")))
        b = case.get("bsr", {})
        desc = (f"kernel {b.get('kernel', '?')}, {b.get('discretisation', '?')}, parameters "
                f"\"{b.get('kernel_parameters', '') or 'defaults'}\"")
        lines, est = beta_section(f"### 1b.{k + 1} Continuum: {lab} ({desc})", [res], [lab],
                                  args.bootstrap, args.out, f"beta_bsr_{k + 1}.png", "BSR")
        md += lines
        blocks.append((f"BSR {lab}", est, [res["path"]]))
    for name, est, src in blocks:
        verdicts += beta_verdicts(name, est, src)

    lines, ratios = launch_section(dem_res + bsr_res, dem_lab + bsr_lab)
    md += lines
    if dem_res:
        r = np.concatenate([np.asarray(x["points"]["launch_velocity_mean"], float) /
                            np.asarray(x["points"]["v_peak"], float) for x in dem_res])
        r = r[np.isfinite(r)]
        v, z = verdict(float(r.mean()), float(r.std(ddof=1)), 1.0)
        verdicts.append(("launch at v_peak (DEM)", v,
                         evidence("launch/v_peak", float(r.mean()), float(r.std(ddof=1)), 1.0,
                                  0.0, z, 3)
                         + f" (sigma: the std over the {r.size} points; range "
                         f"{r.min():.3f}-{r.max():.3f}), {', '.join(f'`{p}`' for p in dem)}"))
        rows = [x for x in dem_est["rows"] if x["usable"] and not x["duplicate"]]
        g_fit = np.array([x["gamma"] for x in rows])
        g_th = np.array([x["gamma_theory"] for x in rows])
        g_l = np.array([x["gamma_launch"] for x in rows])
        md += [f"Fitted gamma (free) against Eq. 7 over the {len(rows)} DEM sets: "
               f"gamma_fit/gamma_Eq7 from {np.min(g_fit / g_th):.3g} to {np.max(g_fit / g_th):.3g}; "
               f"gamma with the measured launch speed, 2 v_launch/g, is "
               f"{np.mean(g_l / g_th):.3f} x Eq. 7 on average. Holding gamma at Eq. 7 gives "
               f"beta = {fmt_pm(*dem_est['beta_gamma_theory'])}, at 2 v_launch/g "
               f"beta = {fmt_pm(*dem_est['beta_gamma_launch'])} (mean +- sem over the sets).", ""]
        # The claim rests on the free fits' gamma: only the sets whose Eq. 5 fit counts.
        counted = [x for x in rows if x["counts"]]
        where = ", ".join(f"`{p}`" for p in dem)
        if not counted:
            verdicts.append(("free-fit gamma = 2 v_peak/g (Eq. 7) (DEM)", NO_LAW,
                             f"no DEM set's Eq. 5 fit counts (section 1); shown, not judged: "
                             f"gamma_fit/gamma_Eq7 = {np.min(g_fit / g_th):.3g}.."
                             f"{np.max(g_fit / g_th):.3g} over {len(rows)} converged fits, "
                             f"{int(np.sum(g_fit < 0))} with gamma < 0, {where}"))
        else:
            ratio = np.array([x["gamma"] / x["gamma_theory"] for x in counted])
            n_neg = int(np.sum(ratio < 0))
            if n_neg > 0:  # a negative flight time is no flight time: fails whatever the sigma
                v, ev = "fails", f"{n_neg} of {len(counted)} counted sets fit gamma < 0"
            else:
                sd = float(np.std(ratio, ddof=1)) if ratio.size > 1 else math.nan
                v, z = verdict(float(ratio.mean()), sd, 1.0)
                ev = evidence("gamma_fit/gamma_Eq7", float(ratio.mean()), sd, 1.0, 0.0, z, 3) \
                    + " (sigma: the std over the sets)"
            verdicts.append(("free-fit gamma = 2 v_peak/g (Eq. 7) (DEM)", v,
                             f"{ev}; ratio {ratio.min():.3g}..{ratio.max():.3g} over "
                             f"{len(counted)} set(s), {where}"))

    lines, vd = eps_d_section(eps_d)
    md += lines
    verdicts += vd

    md += ["## 4. DEM against the continuum on one scene", ""]
    for k, cmp_dir in enumerate(cmp_dirs):
        table = os.path.join(cmp_dir, "compare_table.md")
        if not os.path.exists(table):
            md += [f"Not available: no `{table}` (`compare.py case cases/bridge_compare.toml -o "
                   f"{cmp_dir}`, or --run).", ""]
            continue
        bsr_file = os.path.join(cmp_dir, "bsr.h5")
        if os.path.exists(bsr_file):
            case = tomllib.loads(tdio.to_str(tdio.read_run(bsr_file, summary=(), series=())
                                             ["attrs"].get("case", "")))
            b = case.get("bsr", {})
            md += [f"### 4.{k + 1} `{cmp_dir}`: BSR kernel {b.get('kernel', '?')}, parameters "
                   f"\"{b.get('kernel_parameters', '') or 'defaults'}\"", ""]
        with open(table) as fh:
            md += [fh.read(), ""]
        verdicts += energy_distance_verdict(cmp_dir)
        for png in ("compare_energy.png", "compare_spacetime.png"):
            src = os.path.join(cmp_dir, png)
            if os.path.exists(src):
                name = f"{os.path.splitext(png)[0]}_{k + 1}.png"
                shutil.copy(src, os.path.join(args.out, name))
                md += [f"![{name}]({name})", ""]
    if dem_res and bsr_res:
        png = os.path.join(args.out, "beta_both.png")
        compare.plot_sweeps(dem_res[:1] + bsr_res, dem_lab[:1] + bsr_lab, png)
        md += ["tau_r(N) of both engines side by side:", "", "![beta_both](beta_both.png)", ""]

    md += ["## 5. Kernel calibration", ""]
    cal_found = False
    for cal_dir in cal_dirs:
        cal = read_calibration(cal_dir)
        if cal is None:
            md += [f"Not available: no `{cal_dir}/calibration.json` (`calibrate.py`, or --run).",
                   ""]
            continue
        cal_found = True
        md += [f"### `{cal_dir}` (objective: {cal.get('objective', 'lnE')})", ""]
        with open(os.path.join(cal_dir, "calibration.md")) as fh:
            md += [fh.read(), ""]
        src = os.path.join(cal_dir, "calibration.png")
        if os.path.exists(src):
            name = f"calibration_{len([l for l in md if l.startswith('![calibration')]) + 1}.png"
            shutil.copy(src, os.path.join(args.out, name))
            md += [f"![calibration]({name})", ""]
        st = calibrate.summary_errors(cal)
        tv = max(st["train_l2"], st["validate_l2"])
        taus = [abs(e["tau_r_rel_err"]) for e in cal["validate"]]
        v = "holds" if tv <= 0.1 else (f"marginal (rel. L2 {tv:.2f})" if tv <= 0.3 else "fails")
        verdicts.append((f"one kernel parameter ({cal['param_name']}) reproduces the DEM's E(t) "
                         f"over N (BSR; fitted on {cal.get('objective', 'lnE')})", v,
                         f"{cal['param_name']} = {cal['best']:.4g}; mean rel. L2 of ln E "
                         f"training {st['train_l2']:.3f}, validation {st['validate_l2']:.3f} "
                         f"(rule: <= 0.1 holds, <= 0.3 marginal); mean |tau_r error| training "
                         f"{st['train_tau']:.2f}, validation {st['validate_tau']:.2f} (largest "
                         f"{max(taus) if taus else math.nan:.2f}), `{cal_dir}/calibration.json`"))
    if not cal_found:
        verdicts.append(("one kernel parameter reproduces the DEM's E(t) (BSR)", "not available",
                         "no calibration"))

    md += ["## 6. Verdicts", "", "| claim | verdict | evidence |", "|---|---|---|"]
    md += [f"| {c} | **{v}** | {e} |" for c, v, e in verdicts]
    md += ["", "Not verified here: anything the inputs above do not contain (the sections say "
           "\"not available\" where a sweep is missing). Wall time of the runs behind the inputs: "
           + ", ".join(f"`{r['path']}` {np.nansum(np.asarray(tdio.read_results(r['path'], runs=('wall_time_s',))['runs']['wall_time_s'], float)):.0f} s"
                       for r in dem_res + bsr_res) + " (sum over the runs, one core).", ""]
    path = os.path.join(args.out, "report.md")
    with open(path, "w") as fh:
        fh.write("\n".join(md))
    sys.stdout.write(f"wrote {path}\n")
    for c, v, e in verdicts:
        sys.stdout.write(f"  {v:20s} {c}\n")
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
