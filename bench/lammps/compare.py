#!/usr/bin/python3
"""One binary collision in LAMMPS and in tapdecay's DEM, same parameters, same step, same start.

    /usr/bin/python3 bench/lammps/compare.py [--lmp lmp] [--dt-study build/bench/tapdecay_dt_study]
                                             [--results bench/results] [--kind pair|wall]

--kind wall: one sphere onto the base instead (bench/lammps/wall_collision.in, m_ij = m), the base
as `tapdecay export lammps` writes it (fix wall/gran/region on a plane region) and as a fix
wall/gran zplane, against `tapdecay_dt_study collide --kind wall`; writes RESULTS/lammps_wall.json
and .md.

For eps in --eps, dt = t_c/S for S in --steps-per-tc and phases of the first overlap in --phases,
runs bench/lammps/collision.in with four LAMMPS models (pair_style gran/hooke with and without
limit_damping, pair_style granular hooke with damping velocity and with damping mass_velocity) and
`tapdecay_dt_study collide --kind pair` (dem::Column1D), and prints both restitutions
e = -(outgoing normal relative velocity)/(incoming). Writes RESULTS/lammps.json and RESULTS/lammps.md.
Parameter mapping (two spheres d = 5 mm, rho = 7850 kg/m^3, m_ij = m/2, t_c = 1e-5 s):
  k_n (both codes)           = m_ij [(pi/t_c)^2 + (ln eps/t_c)^2]        (Eq. 3)
  zeta_n (tapdecay)          = -2 m_ij ln(eps)/t_c                       (Eq. 4), kg/s
  gran/hooke gamma_n         = zeta_n/m_eff = -2 ln(eps)/t_c             1/s (force = k delta - m_eff gamma_n v_n)
  granular ... damping velocity       eta_n0 = zeta_n                    kg/s
  granular ... damping mass_velocity  eta_n0 = -2 ln(eps)/t_c            1/s
"""
import argparse
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = ("gran_hooke", "granular_velocity", "granular_mass", "gran_hooke_limit")
WALL_MODELS = ("region", "plane")


def lammps(lmp, model, eps, spt, phase, deck="collision.in"):
    cmd = [lmp, "-in", os.path.join(ROOT, "bench/lammps", deck), "-log", "none", "-echo", "none",
           "-var", "model", model, "-var", "eps", repr(eps), "-var", "steps_per_tc", str(spt),
           "-var", "phase", repr(phase)]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    m = re.search(r"^RESULT .* restitution (\S+)", p.stdout, re.M)
    if p.returncode != 0 or not m:
        raise RuntimeError(f"LAMMPS failed (rc {p.returncode}): {' '.join(cmd)}\n{p.stdout[-2000:]}{p.stderr[-2000:]}")
    head = re.search(r"^LAMMPS \((.*)\)", p.stdout, re.M)
    return float(m.group(1)), (head.group(1) if head else "?"), m.group(0)


def ours(exe, eps, spt, phase, kind="pair"):
    cmd = [exe, "collide", "--kind", kind, "--eps", repr(eps), "--dt-over-tc", repr(1.0 / spt),
           "--phase", repr(phase)]
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return float(re.search(r"^restitution (\S+)", p.stdout, re.M).group(1)), p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--dt-study", default=os.path.join(ROOT, "build/bench/tapdecay_dt_study"))
    ap.add_argument("--results", default=os.path.join(ROOT, "bench/results"))
    ap.add_argument("--eps", default="0.9,0.98")
    ap.add_argument("--steps-per-tc", default="50,10,400")
    ap.add_argument("--phases", default="0.5,0.25,0.75,0.03125")
    ap.add_argument("--kind", default="pair", choices=("pair", "wall"))
    a = ap.parse_args()
    if a.kind == "wall":
        return wall(a)
    rows, version = [], "?"
    for eps in [float(x) for x in a.eps.split(",")]:
        for spt in [int(x) for x in a.steps_per_tc.split(",")]:
            for phase in [float(x) for x in a.phases.split(",")]:
                e_ours, _ = ours(a.dt_study, eps, spt, phase)
                row = {"eps": eps, "steps_per_tc": spt, "phase": phase, "tapdecay": e_ours}
                for model in MODELS:
                    row[model], version, _ = lammps(a.lmp, model, eps, spt, phase)
                rows.append(row)
                print(f"eps {eps} dt = t_c/{spt} phase {phase}: tapdecay {e_ours:.10f}  " +
                      "  ".join(f"{mdl} {row[mdl]:.10f}" for mdl in MODELS), flush=True)
    L = ["# One binary collision: LAMMPS against tapdecay (bench/lammps/compare.py)", "",
         f"LAMMPS {version} (`{a.lmp}`), fix nve/sphere (velocity-Verlet); tapdecay "
         "`tapdecay_dt_study collide --kind pair` (dem::Column1D). d = 5 mm, rho = 7850 kg/m^3, "
         "t_c = 1e-5 s, no gravity, closing speed 1 m/s; the surfaces meet at (3 + phase) dt.", "",
         "| eps | dt | phase | tapdecay | gran/hooke | granular, damping velocity | granular, damping mass_velocity | "
         "max abs diff (these three) | gran/hooke limit_damping |",
         "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        diff = max(abs(r[m] - r["tapdecay"]) for m in MODELS[:3])
        L.append(f"| {r['eps']} | t_c/{r['steps_per_tc']} | {r['phase']} | {r['tapdecay']:.10f} | "
                 f"{r['gran_hooke']:.10f} | {r['granular_velocity']:.10f} | {r['granular_mass']:.10f} | "
                 f"{diff:.1e} | {r['gran_hooke_limit']:.10f} |")
    md = "\n".join(L) + "\n"
    os.makedirs(a.results, exist_ok=True)
    with open(os.path.join(a.results, "lammps.json"), "w") as f:
        json.dump({"lammps_version": version, "rows": rows}, f, indent=1)
    with open(os.path.join(a.results, "lammps.md"), "w") as f:
        f.write(md)
    print(md)
    worst = max(abs(r[m] - r["tapdecay"]) for r in rows for m in MODELS[:3])
    if worst > 1e-9:
        print(f"DIFFERENCE: LAMMPS and tapdecay differ by up to {worst:.2e}", file=sys.stderr)
        return 1
    return 0


def wall(a):
    """--kind wall: the particle-base collision, LAMMPS' two wall fixes against tapdecay."""
    rows, version = [], "?"
    for eps in [float(x) for x in a.eps.split(",")]:
        for spt in [int(x) for x in a.steps_per_tc.split(",")]:
            for phase in [float(x) for x in a.phases.split(",")]:
                e_ours, _ = ours(a.dt_study, eps, spt, phase, "wall")
                row = {"eps": eps, "steps_per_tc": spt, "phase": phase, "tapdecay": e_ours}
                for model in WALL_MODELS:
                    row[model], version, _ = lammps(a.lmp, model, eps, spt, phase, "wall_collision.in")
                rows.append(row)
                print(f"wall eps {eps} dt = t_c/{spt} phase {phase}: tapdecay {e_ours:.12f}  " +
                      "  ".join(f"{m} {row[m]:.12f}" for m in WALL_MODELS), flush=True)
    L = ["# One particle-base collision: LAMMPS against tapdecay (bench/lammps/compare.py --kind wall)", "",
         f"LAMMPS {version} (`{a.lmp}`), fix nve/sphere; tapdecay `tapdecay_dt_study collide --kind wall` "
         "(dem::Column1D, N = 1). d = 5 mm, rho = 7850 kg/m^3, t_c = 1e-5 s, m_ij = m, no gravity, "
         "1 m/s onto the base; the surfaces meet at (3 + phase) dt. `region`: fix wall/gran/region on "
         "a plane region, as `tapdecay export lammps` writes the base; `plane`: fix wall/gran zplane.", "",
         "| eps | dt | phase | tapdecay | LAMMPS region | LAMMPS plane | max abs diff |",
         "|---|---|---|---|---|---|---|"]
    for r in rows:
        diff = max(abs(r[m] - r["tapdecay"]) for m in WALL_MODELS)
        L.append(f"| {r['eps']} | t_c/{r['steps_per_tc']} | {r['phase']} | {r['tapdecay']:.12f} | "
                 f"{r['region']:.12f} | {r['plane']:.12f} | {diff:.1e} |")
    worst = max(abs(r[m] - r["tapdecay"]) for r in rows for m in WALL_MODELS)
    L += ["", f"Largest difference: {worst:.1e} (judged: <= 1e-6)."]
    md = "\n".join(L) + "\n"
    os.makedirs(a.results, exist_ok=True)
    with open(os.path.join(a.results, "lammps_wall.json"), "w") as f:
        json.dump({"lammps_version": version, "rows": rows, "max_abs_diff": worst}, f, indent=1)
    with open(os.path.join(a.results, "lammps_wall.md"), "w") as f:
        f.write(md)
    print(md)
    return 1 if worst > 1e-6 else 0


if __name__ == "__main__":
    sys.exit(main())
