#!/usr/bin/python3
"""The collisional kernel's 1/N law against the DEM (docs/bsr.md, "collisional: measured").

Reads the run files of `tapdecay sweep cases/bsr_collisional.toml` (one or more run directories;
a sweep cut short still has the runs it finished), the DEM's fig2b results.csv (ensembles of 5 on
the same eps, A/d, N), and prints a markdown table of tau_r against N with the DEM's and their
ratio, then the Eq. 5 fits (`tapdecay fit`) of both. With ensembles (cases/
bsr_collisional_ensemble.toml: several runs per point, the tap amplitude changed by k * 1e-9) the
continuum's tau_r is the members' mean and its sigma their standard error, its own scatter; with
single runs (cases/bsr_collisional.toml) it has none, and the DEM's standard errors stand in (the
DEM's ensembles say how chaotic tau_r is at each N). The DEM's fit uses its own. `--json FILE`
writes the points and fits.

    /usr/bin/python3 bench/bsr_collisional_sweep.py runs/bsr_collisional/runs \\
        --dem runs/fig2b/results.csv --tapdecay build/src/cli/tapdecay
"""

import argparse
import csv
import glob
import json
import math
import os
import statistics
import subprocess
import sys

import h5py

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "postprocess"))
import report  # noqa: E402  (the verdict rules: report.fit_gate, report.verdict)


def continuum_points(dirs):
    """(eps, N) -> (mean tau_r, standard error or NaN for a single run, members)."""
    runs = {}
    for d in dirs:
        for f in sorted(glob.glob(os.path.join(d, "*.h5"))):
            with h5py.File(f, "r") as h:
                s = h["summary"].attrs
                if "tau_r" not in s or not math.isfinite(float(s["tau_r"])):
                    continue
                eps = round(float(s["restitution"]), 6)
                runs.setdefault((eps, int(s["n_particles"])), []).append(float(s["tau_r"]))
    pts = {}
    for k, v in runs.items():
        sem = statistics.stdev(v) / math.sqrt(len(v)) if len(v) > 1 else math.nan
        pts[k] = (statistics.fmean(v), sem, len(v))
    return pts


def dem_points(path):
    pts = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if abs(float(r["amplitude_over_d"]) - 2.0) > 1e-9:
                continue
            key = (round(float(r["contact.restitution"]), 6), int(r["n_particles"]))
            pts[key] = (float(r["tau_r_mean"]), float(r["tau_r_sem"]))
    return pts


def fit(tapdecay, rows):
    table = "n,tau,sigma\n" + "".join(f"{n},{t!r},{s!r}\n" for n, t, s in rows)
    out = subprocess.run([tapdecay, "fit", "--absolute-sigma", "-"], input=table, text=True,
                         capture_output=True, check=True)
    return json.loads(out.stdout)[0]  # one data set


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--dem", required=True)
    ap.add_argument("--tapdecay", default="build/src/cli/tapdecay")
    ap.add_argument("--json", default=None, help="write the points and fits here")
    a = ap.parse_args()
    bsr, dem = continuum_points(a.runs), dem_points(a.dem)
    print("| eps | N | members | tau_r collisional (s) | tau_r DEM (s) | ratio - 1 | "
          "difference / combined sigma |")
    print("|---|---|---|---|---|---|---|")
    fits, points = {}, []
    for eps in sorted({k[0] for k in bsr}):
        rows_bsr, rows_dem, rows_same = [], [], []
        for n in sorted(k[1] for k in bsr if k[0] == eps):
            t, se, m = bsr[(eps, n)]
            if (eps, n) in dem:
                td, sd = dem[(eps, n)]
                own = math.isfinite(se)
                z = (t - td) / math.hypot(se, sd) if own else math.nan
                shown = f"{t:.4f} +- {se:.4f}" if own else f"{t:.4f}"
                print(f"| {eps} | {n} | {m} | {shown} | {td:.4f} +- {sd:.4f} | "
                      f"{t / td - 1:+.2%} | {z:+.1f} |")
                rows_bsr.append((n, t, se if own else sd))
                rows_same.append((n, t, sd))
                rows_dem.append((n, td, sd))
                points.append({"eps": eps, "n": n, "members": m, "tau_r": t, "sem": se,
                               "tau_r_dem": td, "sem_dem": sd, "z": z})
        if len(rows_bsr) >= 3:
            fits[eps] = {"collisional": fit(a.tapdecay, rows_bsr),
                         "dem": fit(a.tapdecay, rows_dem),
                         # like for like: the continuum's tau_r weighted as the DEM's
                         "collisional_dem_sigma": fit(a.tapdecay, rows_same),
                         "collisional_sigma": "own sem" if all(
                             math.isfinite(bsr[(eps, r[0])][1]) for r in rows_bsr)
                         else "DEM sem"}
    print()
    print("| eps | model | N values | alpha (s) | beta | gamma (s) | reduced chi^2 | sigma | "
          "counts (report.py's rules) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for eps, fs in fits.items():
        for model in ("collisional", "collisional_dem_sigma", "dem"):
            f = fs[model]
            pts = [p for p in points if p["eps"] == eps]
            tau = [p["tau_r_dem"] if model == "dem" else p["tau_r"] for p in pts]
            reasons, _ = report.fit_gate(f, [p["n"] for p in pts], tau)
            fs[f"{model}_gate"] = reasons
            sig = {"collisional": fs["collisional_sigma"], "collisional_dem_sigma": "DEM sem",
                   "dem": "own sem"}[model]
            print(f"| {eps} | {model} | {len(pts)} | {f['alpha']:.4g} +- {f['alpha_err']:.2g} | "
                  f"{f['beta']:.4f} +- {f['beta_err']:.4f} | {f['gamma']:.4g} +- "
                  f"{f['gamma_err']:.2g} | {f['reduced_chi2']:.3g} | {sig} | "
                  f"{'yes' if not reasons else 'no: ' + '; '.join(reasons)} |")
        d = fs["dem"]
        for model in ("collisional", "collisional_dem_sigma"):
            c = fs[model]
            v, z = report.verdict(c["beta"], c["beta_err"], d["beta"], d["beta_err"])
            fs[f"{model}_beta_vs_dem"] = {"verdict": v, "z": z}
            print(f"\neps = {eps}: beta {model} against the DEM's: {v} "
                  f"({report.evidence('beta', c['beta'], c['beta_err'], d['beta'], d['beta_err'], z)})")
    print()
    json.dump(fits, sys.stdout, indent=1)
    print()
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"points": points, "fits": fits}, f, indent=1, allow_nan=True)


if __name__ == "__main__":
    main()
