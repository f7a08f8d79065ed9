#!/usr/bin/python3
"""E(t) of the collisional continuum against the DEM (docs/bsr.md, "collisional: E(t) against the
DEM"): the relative L2 distance of ln E (postprocess/compare.py, rel_l2_ln_energy; the DEM the
reference) on three scenes, beside the distance between DEM ensemble members (tap amplitude
changed by k * 1e-9, as the sweeps do), which is how far two equally right E(t) of a chaotic
bed lie apart.

Scenes: cases/bridge_compare.toml (N = 4, eps = 0.98, A/d = 1) with bsr.kernel = collisional,
bdf_band; cases/bsr_collisional.toml at N = 10 and 20 (eps = 0.9, A/d = 2, f = 30 Hz); all with
output.sample_interval = 1e-3 s, the continuum at 2 nodes per particle, rtol 1e-6.

    /usr/bin/python3 bench/bsr_collisional_compare.py --tapdecay build/src/cli/tapdecay \\
        --runs runs --out bench/results [--members 3] [--scenes bridge,n10,n20] [--reuse]

Writes RUNS/compare_collisional_SCENE/{dem.h5, dem_member_K.h5, bsr.h5, compare_table.md/.csv,
compare_energy.png} (postprocess/report.py reads these folders: the verdict "E(t) within 0.3")
and OUT/bsr_collisional_compare.md/.json: per scene the distance, both tau_r, the DEM members'
distances to member 0 and the time at which the continuum's ln E first leaves the DEM members'
envelope by more than 1 (a factor e in E).
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "postprocess"))
import compare  # noqa: E402

SCENES = {
    "bridge": ("cases/bridge_compare.toml",
               ["bsr.kernel=collisional", "bsr.method=bdf_band"]),
    "n10": ("cases/bsr_collisional.toml", ["scene.n_particles=10"]),
    "n20": ("cases/bsr_collisional.toml", ["scene.n_particles=20"]),
}
COMMON = ["output.sample_interval=1e-3"]


def run(exe, case, directory, name, sets, reuse):
    path = os.path.join(directory, f"{name}.h5")
    if reuse and os.path.exists(path):
        return path
    cmd = [exe, "run", os.path.join(ROOT, case), "--set", f"output.directory={directory}",
           "--set", f"output.name={name}"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return path


def parting_time(runs_dem, bsr, t0, T, n=compare.N_GRID):
    """First time in [t0, T] at which the continuum's ln E is outside the DEM members' [min,
    max] by more than 1; NaN if never."""
    grid = np.linspace(t0, T, n)
    ls = [compare.sample_ln_energy(r["t"], r["E"], r["e0"], r["threshold"], grid, r["at_rest"])
          for r in runs_dem]
    lo, hi = np.nanmin(ls, axis=0), np.nanmax(ls, axis=0)
    lb = compare.sample_ln_energy(bsr["t"], bsr["E"], bsr["e0"], bsr["threshold"], grid,
                                  bsr["at_rest"])
    out = (lb < lo - 1.0) | (lb > hi + 1.0)
    return float(grid[np.argmax(out)]) if out.any() else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tapdecay", default=os.path.join(ROOT, "build", "src", "cli", "tapdecay"))
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--out", default="bench/results")
    ap.add_argument("--members", type=int, default=3)
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--reuse", action="store_true", help="keep run files that exist")
    a = ap.parse_args()
    results = []
    for name in a.scenes.split(","):
        case, extra = SCENES[name]
        d = os.path.join(a.runs, f"compare_collisional_{name}")
        os.makedirs(d, exist_ok=True)
        dem = []
        for k in range(a.members):
            sets = COMMON + extra + ["scene.engine=dem",
                                     f"tap.amplitude_relative_shift={k}e-9"]
            dem.append(run(a.tapdecay, case, d, "dem" if k == 0 else f"dem_member_{k}", sets,
                           a.reuse))
        bsr = run(a.tapdecay, case, d, "bsr", COMMON + extra + ["scene.engine=bsr"], a.reuse)
        rows = compare.cmd_runs(dem[0], bsr, d)
        ea = compare.load_energy(dem[0])
        eb = compare.load_energy(bsr)
        t0, T = compare.common_window(ea, eb)
        l2 = compare.rel_l2_ln_energy(ea, eb, (t0, T))
        members = [compare.load_energy(p) for p in dem]
        floor = [compare.rel_l2_ln_energy(ea, m) for m in members[1:]]
        results.append({
            "scene": name, "case": case, "sets": COMMON + extra, "window": [t0, T],
            "rel_l2": l2, "tau_r_dem": ea["tau_r"], "tau_r_bsr": eb["tau_r"],
            "dem_members_tau_r": [m["tau_r"] for m in members],
            "dem_member_rel_l2": floor,
            "parting_time": parting_time(members, eb, t0, T),
            "n_particles": int(ea["summary"]["n_particles"]),
            "verdict": "holds" if l2 <= 0.3 else "fails",
            "table": [list(r) for r in rows]})
    md = ["# Collisional continuum against the DEM: E(t) (bench/bsr_collisional_compare.py)", "",
          "rel. L2 = ||ln E_BSR - ln E_DEM|| / ||ln E_DEM|| over [1/(2f), max tau_r] "
          "(postprocess/compare.py; ln E = ln max(E/E0, 1e-5)); the DEM members differ in A by "
          "k * 1e-9. Parting: first time the continuum's ln E leaves the members' envelope by "
          "more than 1.", "",
          "| scene | N | window (s) | tau_r DEM (s) | tau_r BSR (s) | rel. L2 | DEM member vs member 0 | parting (s) | <= 0.3 |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        md.append(f"| {r['scene']} | {r['n_particles']} | {r['window'][0]:.4f}-{r['window'][1]:.4f} | "
                  f"{r['tau_r_dem']:.4f} | {r['tau_r_bsr']:.4f} | {r['rel_l2']:.4f} | "
                  + ", ".join(f"{x:.4f}" for x in r["dem_member_rel_l2"])
                  + f" | {r['parting_time']:.3f} | {r['verdict']} |")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "bsr_collisional_compare.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    with open(os.path.join(a.out, "bsr_collisional_compare.json"), "w") as f:
        json.dump(results, f, indent=1)
    print("\n".join(md))


if __name__ == "__main__":
    main()
