#!/usr/bin/python3
"""Throughput of tapdecay's box3d scene beside LAMMPS on the same settled bed, same steps.

    /usr/bin/python3 bench/box3d_vs_lammps.py [--n 10000] [--width 20] [--settle-steps 250000]
        [--settled-steps 2000] [--tapped-steps 16668] [--threads 1,2] [--lmp lmp]
        [--bench build/bench/tapdecay_box3d_throughput] [--results bench/results]

1. tapdecay_box3d_throughput deposits and settles the bed (periodic L x L, t_c = 1e-4,
   dt = t_c/50, eps = 0.9, frictionless), writes it as a LAMMPS data file, then times
   --settled-steps with the base at rest and --tapped-steps from the start of a raised-cosine
   tap z_b = A (1 - cos 2 pi f t)/2, t <= 1/f (f = 30 Hz, A/d = 2) for each thread count.
2. LAMMPS (serial, one core) runs bench/lammps/box3d.in from the same data file: pair_style
   granular hooke with the same k_n and zeta_n (damping velocity), the base a wall/gran with the
   wall's k and zeta, the same dt, skin (0.1 d), list criterion (half the skin), and the same
   steps (the tap as wiggle z A/2 1/f for one period: LAMMPS' wiggle is a (1 - cos omega t) in
   fix_wall_gran.cpp, not a sine; then the base at rest). Agreement of the bed's mean height at the
   end (chaotic in detail, not in the mean) checks that both ran the same scene.
Prints particle-steps/s of both and the ratio; writes RESULTS/box3d_lammps.json and .md.
"""
import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--width", type=float, default=20.0)
    ap.add_argument("--settle-steps", type=int, default=250000)
    ap.add_argument("--settled-steps", type=int, default=2000)
    ap.add_argument("--tapped-steps", type=int, default=16668)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--load", help="start from this settled bed (a data file written before) instead of settling")
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--bench", default=os.path.join(ROOT, "build/bench/tapdecay_box3d_throughput"))
    ap.add_argument("--results", default=os.path.join(ROOT, "bench/results"))
    a = ap.parse_args()

    tmp = tempfile.mkdtemp(prefix="box3d_lammps_")
    data, ours_json = os.path.join(tmp, "bed.data"), os.path.join(tmp, "ours.json")
    cmd = [a.bench, "--n", str(a.n), "--width", str(a.width), "--settle-steps", str(a.settle_steps),
           "--settled-steps", str(a.settled_steps), "--tapped-steps", str(a.tapped_steps),
           "--threads", a.threads, "--data", data, "--json", ours_json] + (["--load", a.load] if a.load else [])
    print("$", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True)
    print(p.stdout, end="")
    if p.returncode != 0:
        sys.exit(f"tapdecay bench failed: {p.stderr}")
    m = re.search(r"k_n (\S+), zeta_n (\S+), base k (\S+), zeta (\S+), dt (\S+)\)", p.stdout)
    kn, zn, kw, zw, dt = (float(x) for x in m.groups())
    ours = json.load(open(ours_json))

    d, freq, amp = 0.005, 30.0, 0.5 * 2 * 0.005
    window = int(math.floor(1.0 / freq / dt + 1e-9))
    after = a.tapped_steps - window
    var = {"data": data, "kn": kn, "zetan": zn, "knw": kw, "zetaw": zw, "dt": dt, "skin": 0.1 * d,
           "settled": a.settled_steps, "window": window, "after": after, "amp": amp,
           "period": 1.0 / freq}
    lcmd = [a.lmp, "-in", os.path.join(ROOT, "bench/lammps/box3d.in"), "-log", "none", "-echo", "none"]
    for k, v in var.items():
        lcmd += ["-var", k, repr(v) if isinstance(v, float) else str(v)]
    print("$", " ".join(lcmd), flush=True)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    q = subprocess.run(lcmd, capture_output=True, text=True, env=env)
    if q.returncode != 0:
        sys.exit(f"LAMMPS failed: {q.stdout[-3000:]}{q.stderr[-2000:]}")
    loops = [(float(t), int(s), int(na)) for t, s, na in
             re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", q.stdout)]
    cpu_pct = [float(x) for x in re.findall(r"([\d.]+)% CPU use with", q.stdout)]
    version = re.search(r"^LAMMPS \((.*)\)", q.stdout, re.M)
    res = re.search(r"^RESULT mean_z (\S+) mean_vz (\S+)", q.stdout, re.M)
    t_settled = loops[0][0]
    t_tapped = sum(t for t, _, _ in loops[1:])
    steps_tapped = sum(s for _, s, _ in loops[1:])
    lrate = a.n * (a.settled_steps + steps_tapped) / (t_settled + t_tapped)
    # CPU seconds from LAMMPS' own "% CPU use" of each run (wall time less the time others held
    # the core), the measure the per-core comparison uses on a shared machine.
    lcpu = sum(t * p / 100.0 for (t, _, _), p in zip(loops, cpu_pct))
    lrate_cpu = a.n * (a.settled_steps + steps_tapped) / lcpu
    lammps = {"version": version.group(1) if version else "?", "wall_settled_s": t_settled,
              "wall_tapped_s": t_tapped, "rate": lrate, "rate_settled": a.n * a.settled_steps / t_settled,
              "rate_tapped": a.n * steps_tapped / t_tapped, "atoms_left": loops[-1][2],
              "cpu_s": lcpu, "rate_per_cpu_s": lrate_cpu, "cpu_use_percent": cpu_pct,
              "mean_z": float(res.group(1)) if res else None}
    one = ours["runs"][0]
    print(f"LAMMPS ({lammps['version']}, 1 core): settled {lammps['rate_settled']:.3e} particle-steps/s, "
          f"tapped {lammps['rate_tapped']:.3e}, all {lrate:.3e}; mean z {lammps['mean_z']:.6e} m "
          f"(tapdecay {one['mean_z']:.6e} m)")
    print(f"LAMMPS per CPU-second: {lrate_cpu:.3e} particle-steps")
    for r in ours["runs"]:
        print(f"tapdecay {r['threads']} thread(s): {r['rate']:.3e} particle-steps/s wall = "
              f"{r['rate'] / lrate:.2f} x LAMMPS on one core; per thread {r['rate'] / r['threads'] / lrate:.2f} x; "
              f"per CPU-second {r['rate_per_cpu_s']:.3e} = {r['rate_per_cpu_s'] / lrate_cpu:.2f} x LAMMPS'")
    if len(ours["runs"]) > 1:
        r2 = ours["runs"][1]
        print(f"speed-up on {r2['threads']} threads: {r2['rate'] / one['rate']:.2f} "
              f"(efficiency {100 * r2['rate'] / one['rate'] / r2['threads']:.0f} %)")
    out = {"machine": {"cpu": cpu_name(), "cores": os.cpu_count(), "load_before": os.getloadavg()},
           "command": " ".join(sys.argv), "tapdecay": ours, "lammps": lammps,
           "ratio_one_core": one["rate"] / lrate, "ratio_per_cpu_s": one["rate_per_cpu_s"] / lrate_cpu}
    os.makedirs(a.results, exist_ok=True)
    with open(os.path.join(a.results, "box3d_lammps.json"), "w") as f:
        json.dump(out, f, indent=1)
    with open(os.path.join(a.results, "box3d_lammps.md"), "w") as f:
        f.write(f"# box3d throughput beside LAMMPS\n\nMachine: {out['machine']['cpu']}, "
                f"{out['machine']['cores']} cores, load average before {out['machine']['load_before'][0]:.2f}. "
                f"Bed: {a.n} spheres, periodic {a.width:g} d x {a.width:g} d, dt = {dt:.3g} s; "
                f"{a.settled_steps} settled steps, {a.tapped_steps} steps from the start of the tap.\n\n"
                "| code | threads | settled (particle-steps/s, wall) | tapped | all | ratio to LAMMPS | per CPU-second | ratio |\n"
                "|---|---|---|---|---|---|---|---|\n")
        f.write(f"| LAMMPS {lammps['version']} | 1 | {lammps['rate_settled']:.3e} | {lammps['rate_tapped']:.3e} | "
                f"{lrate:.3e} | 1 | {lrate_cpu:.3e} | 1 |\n")
        for r in ours["runs"]:
            f.write(f"| tapdecay | {r['threads']} | {r['rate_settled']:.3e} | {r['rate_tapped']:.3e} | "
                    f"{r['rate']:.3e} | {r['rate'] / lrate:.2f} | {r['rate_per_cpu_s']:.3e} | "
                    f"{r['rate_per_cpu_s'] / lrate_cpu:.2f} |\n")


if __name__ == "__main__":
    main()
