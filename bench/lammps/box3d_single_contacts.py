#!/usr/bin/python3
"""Single frictional contacts in tapdecay's box3d bench and in LAMMPS, and a two-sphere stepper
that tells where the two differ.

    /usr/bin/python3 bench/lammps/box3d_single_contacts.py [--mu 0.5] [--steps 200] [--lmp lmp]
        [--bench build/bench/tapdecay_box3d_throughput] [--out bench/results/box3d_lammps_single_contacts.md]

Four scenes, each a data file run by bench/box3d_throughput.cpp (--at-rest 0) and by
bench/lammps/box3d.in for --steps steps (base at rest, gravity, mu at particles and base), the
contacts forming in flight (1e-6 m gaps at the start): a sphere landing obliquely on the base,
sliding (v_t = 1 m/s, v_n = 0.5 m/s) and sticking (v_t = 0.05 m/s), and two spheres colliding
obliquely, sliding (v_n = 1 m/s, v_t = 1.6 m/s) and sticking (v_t = 0.1 m/s). Compared: the mean
v_z, the translational and the rotational kinetic energy after the steps. The pair scenes are
stepped once more here, the way the engine steps them (velocity-Verlet, Eq. 1-4 and Eq. 2 as
LinearHistoryCoulomb in include/tapdecay/dem/contact.hpp, torque -a n x f_t on both spheres),
with the torque arm a = r (this engine) and a = r - delta/2 (LAMMPS' pair_style granular: the
distance from a centre to the contact point), to show which arm each code uses.
"""
import argparse
import contextlib
import importlib.util
import io
import math
import os
import re
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
spec = importlib.util.spec_from_file_location("box3d_vs_lammps", os.path.join(ROOT, "bench/box3d_vs_lammps.py"))
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)

D, RHO, G = 0.005, 7850.0, 9.81
R = D / 2
SCENES = {
    "base, sliding": [((2.5 * D, 2.5 * D, R + 1e-6), (1.0, 0.0, -0.5))],
    "base, sticking": [((2.5 * D, 2.5 * D, R + 1e-6), (0.05, 0.0, -0.5))],
    "pair, sliding": [((1.5 * D, 2.5 * D, 20 * D), (0.5, 0.0, 0.8)),
                      ((2.5 * D + 1e-6, 2.5 * D, 20 * D), (-0.5, 0.0, -0.8))],
    "pair, sticking": [((1.5 * D, 2.5 * D, 20 * D), (0.5, 0.0, 0.05)),
                       ((2.5 * D + 1e-6, 2.5 * D, 20 * D), (-0.5, 0.0, -0.05))],
}


def write_data(path, atoms):
    with open(path, "w") as f:
        f.write(f"single contacts\n\n{len(atoms)} atoms\n1 atom types\n\n0 {5 * D!r} xlo xhi\n0 {5 * D!r} ylo yhi\n"
                f"{-2 * D!r} {200 * D!r} zlo zhi\n\nAtoms # sphere\n\n")
        for i, (x, _) in enumerate(atoms):
            f.write(f"{i + 1} 1 {D!r} {RHO!r} {x[0]!r} {x[1]!r} {x[2]!r}\n")
        f.write("\nVelocities\n\n")
        for i, (_, v) in enumerate(atoms):
            f.write(f"{i + 1} {v[0]!r} {v[1]!r} {v[2]!r} 0 0 0\n")


def step_pair(atoms, c, mu, steps, arm_to_contact):
    """Two spheres stepped as the engine steps them; the torque arm r or r - delta/2."""
    m = RHO * math.pi * D ** 3 / 6
    inertia = 0.1 * m * D * D
    kn, zn, kt, dt = c["kn"], c["zn"], c["kt"], c["dt"]
    x = np.array([a[0] for a in atoms], float)
    v = np.array([a[1] for a in atoms], float)
    w = np.zeros((2, 3))
    xi = np.zeros(3)
    touching = False

    def forces():
        nonlocal xi, touching
        f, t = np.zeros((2, 3)), np.zeros((2, 3))
        f[:, 2] -= m * G
        sep = x[0] - x[1]
        dist = np.linalg.norm(sep)
        if dist >= D:
            touching, xi = False, np.zeros(3)
            return f, t
        n, delta = sep / dist, D - dist
        vr = v[0] - v[1]
        fn = kn * delta - zn * (vr @ n)
        vc = vr - R * np.cross(w[0] + w[1], n)
        vt = vc - (vc @ n) * n
        if touching:
            old2 = xi @ xi
            xi = xi - (xi @ n) * n
            if xi @ xi > 0:
                xi *= math.sqrt(old2 / (xi @ xi))
        else:
            xi = np.zeros(3)
        xi = xi + vt * dt
        ft = -kt * xi - zn * vt
        cap = mu * abs(fn)
        if ft @ ft > cap * cap:
            ft *= cap / math.sqrt(ft @ ft)
            xi = -(ft + zn * vt) / kt
        touching = True
        arm = R - 0.5 * delta if arm_to_contact else R
        tq = -arm * np.cross(n, ft)
        f[0] += fn * n + ft
        f[1] -= fn * n + ft
        t[0] += tq
        t[1] += tq
        return f, t

    f, t = forces()
    for _ in range(steps):
        v += 0.5 * dt * f / m
        w += 0.5 * dt * t / inertia
        x += dt * v
        f, t = forces()
        v += 0.5 * dt * f / m
        w += 0.5 * dt * t / inertia
    return {"mean_vz": v[:, 2].mean(), "ke": 0.5 * m * (v * v).sum(), "erot": 0.5 * inertia * (w * w).sum()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--bench", default=os.path.join(ROOT, "build/bench/tapdecay_box3d_throughput"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench/results/box3d_lammps_single_contacts.md"))
    ap.add_argument("--tmp", default="/tmp/box3d_single_contacts")
    a = ap.parse_args()
    os.makedirs(a.tmp, exist_ok=True)

    class Run:  # the options run_ours / run_lammps read
        width, bench, lmp, settled_steps, tapped_steps = 5.0, a.bench, a.lmp, a.steps, 1
    lines = [f"# Single frictional contacts: tapdecay against LAMMPS\n",
             f"`bench/lammps/box3d_single_contacts.py --mu {a.mu:g} --steps {a.steps}`: mu = {a.mu:g} at the "
             "particles and the base, eps = 0.9, t_c = 1e-4 s, dt = t_c/50, steel d = 5 mm; the state after "
             f"{a.steps} steps (the collision and its aftermath). 'stepper, arm r' and 'stepper, arm r - delta/2': "
             "the two spheres stepped in Python as the engine steps them, with either torque arm.\n",
             "| scene | run | mean v_z (m/s) | translational KE (J) | rotational KE (J) |", "|---|---|---|---|---|"]
    consts = None
    for name, atoms in SCENES.items():
        data = os.path.join(a.tmp, name.replace(", ", "_") + ".data")
        write_data(data, atoms)
        Run.n = len(atoms)
        with contextlib.redirect_stdout(io.StringIO()):
            if consts is None:  # the constants as the bench prints them
                p = subprocess.run([a.bench, "--n", str(Run.n), "--width", "5", "--load", data,
                                    "--threads", "none", "--data", os.path.join(a.tmp, "c.data")],
                                   capture_output=True, text=True)
                mm = re.search(r"k_n (\S+), zeta_n (\S+), base k (\S+), zeta (\S+), dt (\S+); tangential k_t (\S+), "
                               r"zeta_t (\S+), base k_t ([^,]+),", p.stdout)
                kn, zn, kw, zw, dt, kt, _, ktw = (float(x) for x in mm.groups())
                consts = {"kn": kn, "zn": zn, "kw": kw, "zw": zw, "kt": kt, "ktw": ktw, "dt": dt, "d": D,
                          "freq": 30.0, "amp": D / 2}
            ours = bench.run_ours(Run, data, a.mu, "1", os.path.join(a.tmp, "o.json"),
                                  ["--at-rest", "0"])["runs"][0]["after_settled"]
            lmp = bench.run_lammps(Run, data, a.mu, consts)["after_settled"]
        rows = [("tapdecay", ours), ("LAMMPS", lmp)]
        if Run.n == 2:
            rows += [("stepper, arm r", step_pair(atoms, consts, a.mu, a.steps, False)),
                     ("stepper, arm r - delta/2", step_pair(atoms, consts, a.mu, a.steps, True))]
        for label, s in rows:
            lines.append(f"| {name} | {label} | {s['mean_vz']:.12e} | {s['ke']:.12e} | {s['erot']:.12e} |")
        rel = {q: (ours[q] - lmp[q]) / abs(lmp[q]) if lmp[q] else 0.0 for q in ("ke", "erot")}
        lines.append(f"| {name} | tapdecay/LAMMPS - 1 | | {rel['ke']:+.2e} | {rel['erot']:+.2e} |")
    text = "\n".join(lines) + "\n"
    print(text)
    with open(a.out, "w") as f:
        f.write(text)


if __name__ == "__main__":
    sys.exit(main())
