#!/usr/bin/python3
"""The cost of each figure of Windows-Yule et al. (2017) at full scale (docs/scaling.md):
particle-steps, CPU-hours and hours on P cores, from the throughputs measured in bench/results/.

    /usr/bin/python3 bench/scaling.py [--tapdecay build/src/cli/tapdecay] [--results bench/results]

Run lengths come from the theory (`tapdecay theory --json`; no equation is written here): tau_r of
Eq. 5 for the 1D column, and for the 3D beds Eq. 5 in N_L with eps -> eps^D, D = 3 (Eq. 21), eps
first scaled by f(mu) (Sec. IV C 1 of the paper) where there is friction; plus the tap's 1/(2f). Writes
RESULTS/scaling.md and RESULTS/scaling.json.
"""
import argparse
import json
import math
import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TC = 1e-5  # the paper's contact time (Sec. II A), dt = t_c/50
DT = TC / 50
F = 30.0  # tap frequency
CORES = [1, 16, 128, 1024]
# docs/performance.md, "Figs. 7 and 8": the frictional scene's wall time per particle-step was
# 1.2-3x the frictionless one's (loaded machine; no bench/results file): the middle is used.
FRICTION_COST = 2.0
# docs/performance.md, "Figs. 7 and 8" (t_c = 1e-4, eps = 0.99, A/d = 4, mu = 0): measured tau_r
# 42.8 s (N_L = 1) and 10.3 s (N_L = 8) against this theory's 25.8 s and 3.90 s.
MEASURED_OVER_THEORY = (42.8 / 25.8, 10.3 / 3.90)


def sweep_list(case, key):
    with open(ROOT / "cases" / case, "rb") as f:
        return tomllib.load(f)["sweep"]["vary"][key]


def theory(td, eps, a_over_d, ns, mu=0.0):
    """(tau_r per n, friction factor) from `tapdecay theory --json`."""
    cmd = [td, "theory", "--json", "--n", ",".join(str(n) for n in ns),
           "--set", f"contact.restitution={eps!r}", "--set", f"tap.amplitude_over_d={a_over_d!r}",
           "--set", f"contact.friction={mu!r}", "--set", f"tap.frequency={F!r}"]
    d = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return {r["n"]: r["tau_r"] for r in d["rest_times"]}, d["friction"]["factor"]


def column_runs(td, fig, eps_list, ad_list, members=5):
    runs = []
    for eps in eps_list:
        for ad in ad_list:
            tau, _ = theory(td, eps, ad, range(1, 21))
            for n in range(1, 21):
                runs += [(n, 1 / (2 * F) + tau[n])] * members
    return runs


def box_runs(td, eps, ad, sizes, layers, mus=(0.0,), members=5, n_fixed=None):
    """(N, T_run, frictional) per run of 3D beds L/d in sizes, N_L in layers (or N fixed)."""
    runs = []
    for mu in mus:
        _, f = theory(td, eps, ad, [1], mu)
        eps_d = (eps * f) ** 3
        for L in sizes:
            nls = [max(1, round(n_fixed / L**2))] if n_fixed else layers
            tau, _ = theory(td, eps_d, ad, nls)
            for nl in nls:
                n = n_fixed or nl * L * L
                runs += [(n, 1 / (2 * F) + tau[nl], mu > 0)] * members
    return runs


def rates(results):
    """Particle-steps per CPU-second: box3d (tapdecay 1 thread, LAMMPS 1 core) on the idle machine,
    and the 1D column's plain stepper at N = 20."""
    box, lmp = [], []
    for name in ("box3d_lammps_idle_load_active_1.json", "box3d_lammps_idle_load_active_2.json"):
        d = json.loads((results / name).read_text())
        box += [r["rate_per_cpu_s"] for r in d["tapdecay"]["runs"] if r["threads"] == 1]
        lmp.append(d["lammps"]["rate_per_cpu_s"])
    fig2 = json.loads((results / "fig2.json").read_text())
    plain = {p["n_particles"]: p["plain"]["steps_per_cpu_s"] * p["n_particles"] for p in fig2["plain"]}
    return {
        "box3d": sum(box) / len(box),
        "box3d_source": "box3d_lammps_idle_load_active_{1,2}.json, tapdecay 1 thread",
        "lammps": sum(lmp) / len(lmp),
        "lammps_source": "the same files, LAMMPS 29 Sep 2021, 1 core",
        "column_plain_n20": plain[20],
        "column_source": "fig2.json, plain stepper at N = 20",
        "fig2_cpu_s": fig2["total"]["cpu_s"] if "cpu_s" in fig2.get("total", {}) else
        sum(s["cpu_s"] for s in fig2["sweeps"]),
    }


def row(fig, what, runs, rate, engine, frictional_rate=None):
    cpu = [n * t / DT / (frictional_rate if fr and frictional_rate else rate)
           for n, t, fr in runs]
    steps = sum(n * t / DT for n, t, _ in runs)
    longest = max(cpu)
    total = sum(cpu)
    return {
        "figure": fig, "what": what, "engine": engine, "runs": len(runs),
        "n_max": max(n for n, _, _ in runs), "t_run_max_s": max(t for _, t, _ in runs),
        "particle_steps": steps, "cpu_hours": total / 3600,
        "longest_run_hours": longest / 3600,
        "hours_on": {p: max(total / p, longest) / 3600 for p in CORES},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tapdecay", default=str(ROOT / "build/src/cli/tapdecay"))
    ap.add_argument("--results", default=str(ROOT / "bench/results"))
    args = ap.parse_args()
    results = Path(args.results)
    r = rates(results)
    td = args.tapdecay
    box_fr = r["box3d"] / FRICTION_COST
    col = [(n, t, False) for n, t in
           column_runs(td, "2a", [0.98], sweep_list("fig2a.toml", "tap.amplitude_over_d"))
           + column_runs(td, "2b", sweep_list("fig2b.toml", "contact.restitution"), [2.0])]
    fig6 = box_runs(td, 0.98, 4.0, [10, 20, 40, 80], [1, 2, 4, 8, 15])
    fig7 = box_runs(td, 0.99, 4.0, [20], [1, 2, 4, 8], mus=(0, 0.01, 0.03, 0.1, 0.3, 1.0))
    fig9 = box_runs(td, 0.99, 4.0, [5, 10, 20, 40], None, members=5 * 5, n_fixed=1600)
    fig5 = box_runs(td, 0.99, 4.0, [20], [2], members=1)
    rows = [
        row("2a+2b", "1D column, N = 1-20, 13 curves x 5 members (plain stepper)", col,
            r["column_plain_n20"], "tapdecay (plain stepping)"),
        row("5", "box3d 20 x 20, N_L = 2 (N = 800), eps = 0.99, A/d = 4, one run", fig5,
            r["box3d"], "tapdecay"),
        row("6", "box3d L/d = 10, 20, 40, 80 x N_L = 1, 2, 4, 8, 15, eps = 0.98, A/d = 4, 5 packings",
            fig6, r["box3d"], "tapdecay"),
        row("6", "the same on LAMMPS", fig6, r["lammps"], "LAMMPS"),
        row("7 (8)", "box3d 20 x 20, 6 mu x N_L = 1, 2, 4, 8, eps = 0.99, A/d = 4, 5 packings", fig7,
            r["box3d"], "tapdecay", box_fr),
        row("9", "box3d L/d = 5, 10, 20, 40 x 5 eps_w, N = 1600, eps = 0.99, A/d = 4, 5 packings",
            fig9, r["box3d"], "tapdecay"),
    ]
    skip = {"figure": "2a+2b", "what": "the same, measured with free-flight jumps (fig2.json)",
            "cpu_hours": r["fig2_cpu_s"] / 3600}
    out = {"rates": r, "friction_cost": FRICTION_COST, "dt": DT,
           "measured_over_theory": MEASURED_OVER_THEORY, "rows": rows, "fig2_measured": skip}
    (results / "scaling.json").write_text(json.dumps(out, indent=1) + "\n")
    lines = [
        "| Fig. | runs | largest N | longest T_run [s] | particle-steps | engine | CPU-hours | "
        + " | ".join(f"hours on {p} core{'s' if p > 1 else ''}" for p in CORES) + " |",
        "|---|---|---|---|---|---|---|" + "---|" * len(CORES),
    ]
    for x in rows:
        lines.append(
            f"| {x['figure']}: {x['what']} | {x['runs']} | {x['n_max']} | {x['t_run_max_s']:.3g} | "
            f"{x['particle_steps']:.2e} | {x['engine']} | {x['cpu_hours']:.3g} | "
            + " | ".join(f"{x['hours_on'][p]:.3g}" for p in CORES) + " |")
    lines.append(f"| 2a+2b measured (free-flight jumps, full scale, fig2.json) | 1300 | 20 | | | "
                 f"tapdecay | {skip['cpu_hours']:.3g} | " + " | ".join(
                     f"{skip['cpu_hours'] / p:.2g}" for p in CORES) + " |")
    rates_text = (f"Rates (particle-steps per CPU-second): box3d {r['box3d']:.3g} ({r['box3d_source']}), "
                  f"frictional box3d {box_fr:.3g} (/{FRICTION_COST}, docs/performance.md), "
                  f"LAMMPS {r['lammps']:.3g} ({r['lammps_source']}), 1D plain stepper "
                  f"{r['column_plain_n20']:.3g} ({r['column_source']}); dt = {DT:g} s.")
    text = "\n".join(lines) + "\n\n" + rates_text + "\n"
    (results / "scaling.md").write_text(
        "Generated by `/usr/bin/python3 bench/scaling.py` (docs/scaling.md).\n\n" + text)
    print(text)


if __name__ == "__main__":
    main()
