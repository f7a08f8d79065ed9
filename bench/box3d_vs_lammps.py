#!/usr/bin/python3
"""Throughput of tapdecay's box3d scene beside LAMMPS on the same settled bed, same steps,
frictionless and with friction, and the agreement of the bed's mean state between the codes.

    /usr/bin/python3 bench/box3d_vs_lammps.py [--n 10000] [--width 20] [--settle-steps 250000]
        [--settled-steps 2000] [--tapped-steps 16668] [--threads 1,2] [--friction 0,0.5,1]
        [--repeat 3] [--perturb 1e-8] [--load BED.data] [--lmp lmp]
        [--bench build/bench/tapdecay_box3d_throughput] [--results bench/results]
        [--name box3d_lammps] [--check] [--report RESULTS.json]

1. tapdecay_box3d_throughput deposits and settles the bed (periodic L x L, t_c = 1e-4,
   dt = t_c/50, eps = 0.9, settled frictionless) and writes it as a LAMMPS data file (or reads
   --load and writes it again); both codes start every run from that file.
2. For each repeat and each mu of --friction (particles and base; 0: frictionless, no rotation;
   mu > 0: Eq. 2, k_t = 2/7 k_n, zeta_t = zeta_n, Coulomb limit mu |f_n|, rotation), tapdecay
   times --settled-steps with the base at rest and --tapped-steps from the start of a
   raised-cosine tap z_b = A (1 - cos 2 pi f t)/2, t <= 1/f (f = 30 Hz, A/d = 2) for each thread
   count, and LAMMPS (serial, one core) runs bench/lammps/box3d.in on the same steps: pair_style
   granular hooke with the same k_n and zeta_n (damping velocity) and, for mu > 0, tangential
   linear_history k_t 1.0 mu; the base a wall/gran with the wall's constants; the same dt, skin
   (0.1 d), list criterion (half the skin); the tap as wiggle z A/2 1/f for one period (LAMMPS'
   wiggle is a (1 - cos omega t) in fix_wall_gran.cpp, not a sine; fewer steps if --tapped-steps
   is shorter), then the base at rest. Each new base fix in LAMMPS starts its contacts'
   tangential springs from zero (this engine keeps them across the phases). The repeats alternate which code runs first (the machine is shared); each rate is the best of the
   repeats.
3. Agreement: the bed's mean height, translational and (mu > 0) rotational kinetic energy after
   the settled and after the tapped steps, tapdecay against LAMMPS. Both start from the settled
   positions at rest. Chaos: the codes sum the forces in another order and, with friction, apply
   the tangential force with another torque arm (r here, r - delta/2 in LAMMPS' pair_style
   granular: relative delta/d, bench/lammps/box3d_single_contacts.py); the difference grows. Its
   size is measured by one more tapdecay run (first thread count) from the same bed with every
   sphere moved by up to --perturb d along x (1e-8 d: the shift whose spread after the settled
   steps matches the torque arm's difference; at 1e-9 d it is 10-100 times smaller). The codes
   agree where |tapdecay - LAMMPS| <= 3 |tapdecay - perturbed| + 1e-9 |tapdecay| (the factor 3:
   one perturbed run is one sample of the spread).
Prints particle-steps/s of both and the ratios; writes RESULTS/NAME.json and .md. --check exits 1
when the agreement fails and 77 when LAMMPS is not installed (for CTest).
"""
import argparse
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
QUANTITIES = ("mean_z", "ke", "erot")
CHAOS_FACTOR, REL_FLOOR = 3.0, 1e-9


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def run_ours(a, data, mu, threads, out_json, extra=()):
    """One tapdecay_box3d_throughput run from the data file; returns its JSON."""
    cmd = [a.bench, "--n", str(a.n), "--width", str(a.width), "--load", data,
           "--settled-steps", str(a.settled_steps), "--tapped-steps", str(a.tapped_steps),
           "--threads", threads, "--friction", repr(mu), "--json", out_json, *extra]
    print("$", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True)
    print(p.stdout, end="", flush=True)
    if p.returncode != 0:
        sys.exit(f"tapdecay bench failed: {p.stderr}")
    with open(out_json) as f:
        return json.load(f)


def run_lammps(a, data, mu, c):
    """One serial LAMMPS run of bench/lammps/box3d.in; returns its rates and mean states."""
    window = min(int(math.floor(1.0 / c["freq"] / c["dt"] + 1e-9)), a.tapped_steps)
    var = {"data": data, "kn": c["kn"], "zetan": c["zn"], "knw": c["kw"], "zetaw": c["zw"],
           "kt": c["kt"], "ktw": c["ktw"], "mu": float(mu), "dt": c["dt"], "skin": 0.1 * c["d"],
           "settled": a.settled_steps, "window": window, "after": a.tapped_steps - window,
           "amp": c["amp"], "period": 1.0 / c["freq"]}
    cmd = [a.lmp, "-in", os.path.join(ROOT, "bench/lammps/box3d.in"), "-log", "none", "-echo", "none"]
    for k, v in var.items():
        cmd += ["-var", k, repr(v) if isinstance(v, float) else str(v)]
    print("$", " ".join(cmd), flush=True)
    q = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    if q.returncode != 0:
        sys.exit(f"LAMMPS failed: {q.stdout[-3000:]}{q.stderr[-2000:]}")
    loops = [(float(t), int(s), int(na)) for t, s, na in
             re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", q.stdout)]
    cpu_pct = [float(x) for x in re.findall(r"([\d.]+)% CPU use with", q.stdout)]
    version = re.search(r"^LAMMPS \((.*)\)", q.stdout, re.M)
    states = {}
    for phase, *vals in re.findall(r"^RESULT (\w+) mean_z (\S+) mean_vz (\S+) ke (\S+) erot (\S+)",
                                   q.stdout, re.M):
        states[phase] = dict(zip(("mean_z", "mean_vz", "ke", "erot"), map(float, vals)))
    t_settled, t_tapped = max(loops[0][0], 1e-9), max(sum(t for t, _, _ in loops[1:]), 1e-9)
    steps_tapped = sum(s for _, s, _ in loops[1:])
    # CPU seconds from LAMMPS' own "% CPU use" of each run (wall time less the time others held
    # the core), the measure the per-core comparison uses on a shared machine.
    cpu = max(sum(t * p / 100.0 for (t, _, _), p in zip(loops, cpu_pct)), 1e-9)
    steps = a.n * (a.settled_steps + steps_tapped)
    r = {"version": version.group(1) if version else "?", "wall_settled_s": t_settled,
         "wall_tapped_s": t_tapped, "rate": steps / (t_settled + t_tapped),
         "rate_settled": a.n * a.settled_steps / t_settled, "rate_tapped": a.n * steps_tapped / t_tapped,
         "atoms_left": loops[-1][2], "cpu_s": cpu, "rate_per_cpu_s": steps / cpu,
         "cpu_use_percent": cpu_pct, "after_settled": states.get("settled"),
         "after_tapped": states.get("tapped")}
    print(f"LAMMPS mu {mu:g}: all {r['rate']:.3e} particle-steps/s wall, {r['rate_per_cpu_s']:.3e} per "
          f"CPU-second; tapped mean z {r['after_tapped']['mean_z']:.12e} m", flush=True)
    return r


def best(samples, key):
    return max(samples, key=lambda s: s[key])


def agreement(ours, chaos, lammps, mu):
    """Per phase and quantity: the values, the differences and the verdict."""
    rows, ok = [], True
    for phase in ("after_settled", "after_tapped"):
        for q in QUANTITIES:
            if q == "erot" and mu == 0:
                continue
            o, c, lm = ours[phase][q], chaos[phase][q], lammps[phase][q]
            tol = CHAOS_FACTOR * abs(o - c) + REL_FLOOR * abs(o)
            good = abs(o - lm) <= tol
            ok &= good
            rows.append({"phase": phase, "quantity": q, "tapdecay": o, "lammps": lm, "perturbed": c,
                         "codes_differ": abs(o - lm), "chaos": abs(o - c), "tolerance": tol, "agree": good})
    return rows, ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--width", type=float, default=20.0)
    ap.add_argument("--settle-steps", type=int, default=250000)
    ap.add_argument("--settled-steps", type=int, default=2000)
    ap.add_argument("--tapped-steps", type=int, default=16668)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--friction", default="0", help="comma-separated mu (particles and base); 0: frictionless")
    ap.add_argument("--repeat", type=int, default=1, help="timings per code and mu, alternating the codes")
    ap.add_argument("--perturb", type=float, default=1e-8, help="the chaos run's shift, in d")
    ap.add_argument("--load", help="start from this settled bed (a data file written before) instead of settling")
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--bench", default=os.path.join(ROOT, "build/bench/tapdecay_box3d_throughput"))
    ap.add_argument("--results", default=os.path.join(ROOT, "bench/results"))
    ap.add_argument("--name", default="box3d_lammps", help="basename of the results files")
    ap.add_argument("--check", action="store_true", help="exit 1 if the codes disagree, 77 without LAMMPS")
    ap.add_argument("--report", metavar="JSON", help="only write the .md beside a results file written before")
    a = ap.parse_args()
    if a.report:
        with open(a.report) as f:
            out = json.load(f)
        with open(os.path.splitext(a.report)[0] + ".md", "w") as f:
            write_md(f, out)
        return
    if shutil.which(a.lmp) is None:
        print(f"{a.lmp}: LAMMPS not found", file=sys.stderr)
        sys.exit(77 if a.check else 2)
    frictions = [float(x) for x in a.friction.split(",")]
    load_before = os.getloadavg()

    tmp = tempfile.mkdtemp(prefix="box3d_lammps_")
    data = os.path.join(tmp, "bed.data")
    cmd = [a.bench, "--n", str(a.n), "--width", str(a.width), "--settle-steps", str(a.settle_steps),
           "--threads", "none", "--data", data] + (["--load", a.load] if a.load else [])
    print("$", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True)
    print(p.stdout, end="")
    if p.returncode != 0:
        sys.exit(f"tapdecay bench failed: {p.stderr}")
    m = re.search(r"k_n (\S+), zeta_n (\S+), base k (\S+), zeta (\S+), dt (\S+); tangential k_t (\S+), "
                  r"zeta_t (\S+), base k_t (\S+), zeta_t (\S+)\)", p.stdout)
    kn, zn, kw, zw, dt, kt, ztn, ktw, ztw = (float(x) for x in m.groups())
    # LAMMPS' linear_history takes zeta_t as x_gamma_t zeta_n: the deck passes x_gamma_t = 1.
    assert ztn == zn and ztw == zw, "zeta_t = zeta_n (x_gamma_t = 1 in the LAMMPS deck)"
    consts = {"kn": kn, "zn": zn, "kw": kw, "zw": zw, "kt": kt, "ktw": ktw, "dt": dt, "d": 0.005,
              "freq": 30.0, "amp": 0.5 * 2 * 0.005}

    # The chaos runs first, so that the results written after every repeat are complete.
    chaos = {mu: run_ours(a, data, mu, a.threads.split(",")[0], os.path.join(tmp, "chaos.json"),
                          ["--perturb", repr(a.perturb)])["runs"][0] for mu in frictions}
    ours = {mu: [] for mu in frictions}
    lammps = {mu: [] for mu in frictions}
    for r in range(a.repeat):
        for mu in frictions:
            steps = [lambda: ours[mu].append(run_ours(a, data, mu, a.threads, os.path.join(tmp, "ours.json"))),
                     lambda: lammps[mu].append(run_lammps(a, data, mu, consts))]
            for s in (steps if r % 2 == 0 else steps[::-1]):
                s()
        all_ok = report(a, frictions, ours, lammps, chaos, dt, load_before, r + 1)
    if a.check and not all_ok:
        sys.exit(1)


def report(a, frictions, ours, lammps, chaos, dt, load_before, done):
    """The best rates, the agreement, and the results files after `done` repeats."""
    results, all_ok = [], True
    for mu in frictions:
        thread_counts = [r["threads"] for r in ours[mu][0]["runs"]]
        best_ours = {th: best([s["runs"][k] for s in ours[mu]], "rate") for k, th in enumerate(thread_counts)}
        best_ours_cpu = {th: best([s["runs"][k] for s in ours[mu]], "rate_per_cpu_s")
                         for k, th in enumerate(thread_counts)}
        bl, bl_cpu = best(lammps[mu], "rate"), best(lammps[mu], "rate_per_cpu_s")
        one = best_ours[thread_counts[0]]
        rows, ok = agreement(ours[mu][0]["runs"][0], chaos[mu], lammps[mu][0], mu)
        all_ok &= ok
        entry = {"friction": mu, "lammps_version": bl["version"], "lammps_best": {"rate": bl["rate"],
                 "rate_settled": bl["rate_settled"], "rate_tapped": bl["rate_tapped"],
                 "rate_per_cpu_s": bl_cpu["rate_per_cpu_s"]},
                 "tapdecay_best": {str(th): {"rate": best_ours[th]["rate"], "rate_settled": best_ours[th]["rate_settled"],
                                             "rate_tapped": best_ours[th]["rate_tapped"],
                                             "rate_per_cpu_s": best_ours_cpu[th]["rate_per_cpu_s"]}
                                   for th in thread_counts},
                 "ratio_one_thread": one["rate"] / bl["rate"],
                 "ratio_one_thread_per_cpu_s": best_ours_cpu[thread_counts[0]]["rate_per_cpu_s"] / bl_cpu["rate_per_cpu_s"],
                 "agreement": rows, "agree": ok,
                 "samples": {"tapdecay": ours[mu], "lammps": lammps[mu], "perturbed": chaos[mu]}}
        if len(thread_counts) > 1:
            th2 = thread_counts[1]
            entry["speedup"] = best_ours[th2]["rate"] / one["rate"]
            entry["efficiency"] = entry["speedup"] * thread_counts[0] / th2
        results.append(entry)
        print(f"mu {mu:g}: LAMMPS best {bl['rate']:.3e} particle-steps/s (1 core); tapdecay best "
              + ", ".join(f"{th} thread(s) {best_ours[th]['rate']:.3e}" for th in thread_counts)
              + f"; one-thread ratio {entry['ratio_one_thread']:.2f} (per CPU-second "
              f"{entry['ratio_one_thread_per_cpu_s']:.2f})"
              + (f"; {th2}-thread efficiency {100 * entry['efficiency']:.0f} %" if len(thread_counts) > 1 else ""))
        for row in rows:
            print(f"  {row['phase']:>13} {row['quantity']:>6}: tapdecay {row['tapdecay']:.10e} LAMMPS "
                  f"{row['lammps']:.10e} differ {row['codes_differ']:.2e}, chaos {row['chaos']:.2e}, "
                  f"tolerance {row['tolerance']:.2e}: {'agree' if row['agree'] else 'DISAGREE'}")

    out = {"machine": {"cpu": cpu_name(), "cores": os.cpu_count(), "load_before": load_before,
                       "load_after": os.getloadavg()},
           "command": " ".join(sys.argv), "bench": os.path.abspath(a.bench), "n": a.n, "width_over_d": a.width,
           "dt": dt, "settled_steps": a.settled_steps, "tapped_steps": a.tapped_steps, "repeat": done,
           "perturb_over_d": a.perturb, "chaos_factor": CHAOS_FACTOR, "results": results, "agree": all_ok}
    os.makedirs(a.results, exist_ok=True)
    with open(os.path.join(a.results, a.name + ".json"), "w") as f:
        json.dump(out, f, indent=1)
    with open(os.path.join(a.results, a.name + ".md"), "w") as f:
        write_md(f, out)
    return all_ok


def write_md(f, out):
    mc = out["machine"]
    f.write(f"# box3d throughput beside LAMMPS\n\nMachine: {mc['cpu']}, {mc['cores']} cores, load average "
            f"{mc['load_before'][0]:.2f} before, {mc['load_after'][0]:.2f} after (shared with other work). "
            f"Bed: {out['n']} spheres, periodic {out['width_over_d']:g} d x {out['width_over_d']:g} d, "
            f"dt = {out['dt']:.3g} s, settled frictionless, started at rest; {out['settled_steps']} settled steps, "
            f"{out['tapped_steps']} steps from the start of the tap; mu at the particles and the base. Each rate: "
            f"the best of {out['repeat']} run(s), the codes alternated. Efficiency: the speed-up over one thread "
            "per thread, from the wall rates and from the rates per CPU-second (the second excludes the time "
            "other processes held the cores, and a waiting thread's idle time). "
            f"Bench binary: `{out['bench']}`.\n\n"
            "| mu | code | threads | settled (particle-steps/s, wall) | tapped | all | ratio to LAMMPS | "
            "per CPU-second | ratio | efficiency (wall) | efficiency (CPU) |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n")
    for e in out["results"]:
        lb = e["lammps_best"]
        f.write(f"| {e['friction']:g} | LAMMPS {e['lammps_version']} | 1 | {lb['rate_settled']:.3e} | "
                f"{lb['rate_tapped']:.3e} | {lb['rate']:.3e} | 1 | {lb['rate_per_cpu_s']:.3e} | 1 | | |\n")
        one = None
        for th, r in e["tapdecay_best"].items():
            one = one or r
            eff = (f"{100 * r['rate'] / one['rate'] / int(th):.0f} % | "
                   f"{100 * r['rate_per_cpu_s'] / one['rate_per_cpu_s']:.0f} %") if r is not one else " | "
            f.write(f"| {e['friction']:g} | tapdecay | {th} | {r['rate_settled']:.3e} | {r['rate_tapped']:.3e} | "
                    f"{r['rate']:.3e} | {r['rate'] / lb['rate']:.2f} | {r['rate_per_cpu_s']:.3e} | "
                    f"{r['rate_per_cpu_s'] / lb['rate_per_cpu_s']:.2f} | {eff} |\n")
    f.write(f"\nAgreement of the bed's mean state (tolerance {out['chaos_factor']:g} x the chaos spread, the "
            f"difference to a run from the bed moved by up to {out['perturb_over_d']:g} d, + 1e-9 relative):\n\n"
            "| mu | after | quantity | tapdecay | LAMMPS | codes differ | chaos | verdict |\n"
            "|---|---|---|---|---|---|---|---|\n")
    for e in out["results"]:
        for r in e["agreement"]:
            f.write(f"| {e['friction']:g} | {r['phase'].split('_')[1]} | {r['quantity']} | {r['tapdecay']:.10e} | "
                    f"{r['lammps']:.10e} | {r['codes_differ']:.2e} | {r['chaos']:.2e} | "
                    f"{'agree' if r['agree'] else '**differ**'} |\n")


if __name__ == "__main__":
    main()
