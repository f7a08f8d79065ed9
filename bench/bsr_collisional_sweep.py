#!/usr/bin/python3
"""The collisional kernel's 1/N law against the DEM (docs/bsr.md, "collisional: measured").

Reads the run files of `tapdecay sweep cases/bsr_collisional.toml` (one or more run directories;
a sweep cut short still has the runs it finished), the DEM's fig2b results.csv (ensembles of 5 on
the same eps, A/d, N), and prints a markdown table of tau_r against N with the DEM's and their
ratio, then the Eq. 5 fits (`tapdecay fit`) of both: the continuum's with the DEM's standard
errors as its scatter (single continuum runs have none of their own; the DEM's ensembles say how
chaotic tau_r is at each N), the DEM's with its own.

    /usr/bin/python3 bench/bsr_collisional_sweep.py runs/bsr_collisional/runs \\
        --dem runs/fig2b/results.csv --tapdecay build/src/cli/tapdecay
"""

import argparse
import csv
import glob
import json
import os
import subprocess
import sys

import h5py


def continuum_points(dirs):
    pts = {}
    for d in dirs:
        for f in sorted(glob.glob(os.path.join(d, "*.h5"))):
            with h5py.File(f, "r") as h:
                s = h["summary"].attrs
                if "tau_r" not in s:
                    continue
                eps = round(float(s["restitution"]), 6)
                pts[(eps, int(s["n_particles"]))] = float(s["tau_r"])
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
    return json.loads(out.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--dem", required=True)
    ap.add_argument("--tapdecay", default="build/src/cli/tapdecay")
    a = ap.parse_args()
    bsr, dem = continuum_points(a.runs), dem_points(a.dem)
    print("| eps | N | tau_r collisional (s) | tau_r DEM (s) | ratio - 1 |")
    print("|---|---|---|---|---|")
    fits = {}
    for eps in sorted({k[0] for k in bsr}):
        rows_bsr, rows_dem = [], []
        for n in sorted(k[1] for k in bsr if k[0] == eps):
            t = bsr[(eps, n)]
            if (eps, n) in dem:
                td, sd = dem[(eps, n)]
                print(f"| {eps} | {n} | {t:.4f} | {td:.4f} +- {sd:.4f} | {t / td - 1:+.2%} |")
                rows_bsr.append((n, t, sd))
                rows_dem.append((n, td, sd))
        if len(rows_bsr) >= 3:
            fits[eps] = {"collisional": fit(a.tapdecay, rows_bsr),
                         "dem": fit(a.tapdecay, rows_dem)}
    print()
    json.dump(fits, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
