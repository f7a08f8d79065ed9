#!/usr/bin/python3
"""The collisional kernel through the protocol (docs/bsr.md, "collisional: measured", the table
"Through the protocol"): `tapdecay run cases/bsr_collisional.toml` (eps = 0.9, A/d = 2, f = 30 Hz,
bdf_band, rtol 1e-6) at N and nodes per particle, and the table of tau_r, tau_r against the DEM
(fig2b's ensembles), H/(N d), launch/v_peak, E_max/E0, the Eq. 17 residual and the wall time.

    /usr/bin/python3 bench/bsr_collisional_protocol.py --tapdecay build/src/cli/tapdecay \\
        --runs runs/collisional_protocol --dem runs/fig2b/results.csv -o bench/results \\
        [--points 1:1,2,4,8 5:1,2,4,8,16 10:1,2 20:1] [--reuse]

Writes OUT/bsr_collisional_protocol.md and .json.
"""
import argparse
import csv
import json
import os
import subprocess

import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT = ["1:1,2,4,8", "5:1,2,4,8,16", "10:1,2", "20:1"]


def dem_points(path):
    pts = {}
    if path and os.path.exists(path):
        with open(path) as f:
            for r in csv.DictReader(f):
                if abs(float(r["amplitude_over_d"]) - 2.0) < 1e-9 and \
                        abs(float(r["contact.restitution"]) - 0.9) < 1e-9:
                    pts[int(r["n_particles"])] = (float(r["tau_r_mean"]), float(r["tau_r_sem"]))
    return pts


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tapdecay", default=os.path.join(ROOT, "build", "src", "cli", "tapdecay"))
    ap.add_argument("--runs", default="runs/collisional_protocol")
    ap.add_argument("--dem", default="runs/fig2b/results.csv")
    ap.add_argument("-o", "--out", default="bench/results")
    ap.add_argument("--points", nargs="*", default=DEFAULT)
    ap.add_argument("--reuse", action="store_true")
    a = ap.parse_args()
    dem = dem_points(a.dem)
    os.makedirs(a.runs, exist_ok=True)
    rows = []
    for spec in a.points:
        n, nodes = spec.split(":")
        for k in nodes.split(","):
            name = f"n{n}_nodes{k}"
            path = os.path.join(a.runs, f"{name}.h5")
            if not (a.reuse and os.path.exists(path)):
                subprocess.run([a.tapdecay, "run", os.path.join(ROOT, "cases", "bsr_collisional.toml"),
                                "--set", f"scene.n_particles={n}",
                                "--set", f"bsr.nodes_per_particle={k}",
                                "--set", f"output.directory={a.runs}",
                                "--set", f"output.name={name}"], check=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            with h5py.File(path, "r") as h:
                s = h["summary"].attrs
                r = {x: float(s[x]) for x in ("tau_r", "relaxed_height", "launch_velocity",
                                              "v_peak", "e_max", "e0", "energy_budget_residual",
                                              "wall_time_s", "diameter")}
            r.update({"n": int(n), "nodes": int(k), "file": path})
            if int(n) in dem:
                r["tau_r_dem"], r["sem_dem"] = dem[int(n)]
            rows.append(r)
    md = ["# collisional kernel through the protocol (bench/bsr_collisional_protocol.py)", "",
          "eps = 0.9, A/d = 2, f = 30 Hz, t_c = 1e-5 s, bdf_band, rtol 1e-6 "
          "(cases/bsr_collisional.toml); DEM: fig2b's ensembles of 5.", "",
          "| N | nodes | tau_r (s) | DEM (s) | tau_r/DEM - 1 | H/(N d) | launch/v_peak | E_max/E0 | "
          "Eq. 17 residual (E0) | wall (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = (f"{r['tau_r_dem']:.4f} +- {r['sem_dem']:.4f}", f"{r['tau_r'] / r['tau_r_dem'] - 1:+.2%}") \
            if "tau_r_dem" in r else ("", "")
        md.append(f"| {r['n']} | {r['nodes']} | {r['tau_r']:.4f} | {d[0]} | {d[1]} | "
                  f"{r['relaxed_height'] / (r['n'] * r['diameter']):.6f} | "
                  f"{r['launch_velocity'] / r['v_peak']:.3f} | {r['e_max'] / r['e0']:.3f} | "
                  f"{r['energy_budget_residual']:.2e} | {r['wall_time_s']:.1f} |")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "bsr_collisional_protocol.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    with open(os.path.join(a.out, "bsr_collisional_protocol.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print("\n".join(md))


if __name__ == "__main__":
    main()
