#!/usr/bin/env python3
"""The whole-bed free-flight jump (integrator.flight_jump) in the box3d scenes of Figs. 5-7.

Part 1, steps and CPU time: each scene run without and with the jump, alternated, one after the
other (the same binary and case; only the key differs), CPU seconds of the child process
(rusage: the machine is shared and loaded, wall times say little). Steps of the tap are the
summary's steps_taken (steps_plain: what a plain stepper takes to the same time); the relaxation is
the same in both and is included in the CPU time, so the tap's share is given too (the relaxation
alone measured by a run with protocol.max_time = 0).

Part 2, tau_r: the scenes run to rest with and without the jump, each with perturbed members
(tap.amplitude_relative_shift = k 1e-12): the jump moves tau_r at round-off, which the chaotic DEM
amplifies like any perturbation, so the two ensembles are compared with each other's spread.

Usage: /usr/bin/python3 bench/box3d_skip_jump.py TAPDECAY OUTDIR [--members K] [--part 1|2|both]
Writes OUTDIR/skip_jump.json and OUTDIR/skip_jump.md; with --report A.json B.json ... only the
table, into OUTDIR/skip_jump.md (TAPDECAY is then not used).
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

import h5py

SCENES = [  # name, case, --set overrides (as bench/box3d_skip_counts.sh)
    ("fig5_1s", "cases/fig5.toml", ["protocol.max_time=1.0"]),
    ("fig6_L5_n25", "cases/fig6_L5.toml", ["scene.n_particles=25"]),
    ("fig6_L5_n200_2s", "cases/fig6_L5.toml", ["scene.n_particles=200", "protocol.max_time=2.0"]),
    ("fig7_mu0_n25_5s", "cases/fig7.toml",
     ["contact.friction=0", "scene.n_particles=25", "protocol.max_time=5.0"]),
    ("fig7_mu1_n25_5s", "cases/fig7.toml",
     ["contact.friction=1", "scene.n_particles=25", "protocol.max_time=5.0"]),
    ("fig7_mu1_n100_2s", "cases/fig7.toml",
     ["contact.friction=1", "scene.n_particles=100", "protocol.max_time=2.0"]),
]
TO_REST = [
    ("fig6_L5_n25", "cases/fig6_L5.toml", ["scene.n_particles=25"]),
    ("fig7_mu0_n25", "cases/fig7.toml", ["contact.friction=0", "scene.n_particles=25"]),
    ("fig7_mu1_n25", "cases/fig7.toml", ["contact.friction=1", "scene.n_particles=25"]),
]


def run(td, out, name, case, sets):
    args = ["nice", "-n", "10", td, "run", case, "--set", f"output.directory={out}",
            "--set", f"output.name={name}", "--set", "output.sample_interval=0"]
    for s in sets:
        args += ["--set", s]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    p = subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.time() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0, 3):
        sys.exit(f"{name} failed (exit {p.returncode}): {p.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with h5py.File(os.path.join(out, name + ".h5"), "r") as h:
        a = h["summary"].attrs
        r = {k: (a[k].item() if hasattr(a[k], "item") else a[k])
             for k in ("n_particles", "steps_taken", "steps_plain", "contact_steps", "tau_r",
                       "relax_steps", "end_time")}
        r["status"] = a["status"].decode() if isinstance(a["status"], bytes) else str(a["status"])
    os.remove(os.path.join(out, name + ".h5"))
    r.update(cpu_s=cpu, wall_s=wall)
    return r


def part1(td, out):
    rows = []
    for name, case, sets in SCENES:
        relax = run(td, out, name + "_relax", case,
                    [s for s in sets if "max_time" not in s] + ["protocol.max_time=1e-6"])
        off = run(td, out, name + "_off", case, sets + ["integrator.flight_jump=false"])
        on = run(td, out, name + "_on", case, sets + ["integrator.flight_jump=true"])
        row = dict(scene=name, relax=relax, off=off, on=on)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def part2(td, out, members, only=None):
    rows = []
    for name, case, sets in TO_REST:
        if only and name not in only:
            continue
        res = {"off": [], "on": []}
        for k in range(members):
            for mode in ("off", "on"):
                shift = f"tap.amplitude_relative_shift={k * 1e-12:.3e}"
                r = run(td, out, f"{name}_{mode}_{k}", case,
                        sets + [shift, f"integrator.flight_jump={'true' if mode == 'on' else 'false'}"])
                res[mode].append(r)
        row = dict(scene=name, **res)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def table(p1, p2, machine):
    lines = [f"Machine: {machine}", ""]
    if p1:
        # A run to rest ends where its own tau_r puts it: the tap's CPU time is compared per
        # simulated second (end_time), the steps removed as the jump run's own share of its grid.
        lines += ["| scene | N | tap steps without the jump (simulated s) | with the jump: steps taken / grid steps (simulated s) | removed | CPU-s without (of it relaxation) | CPU-s with | tap CPU per simulated s, without / with |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in p1:
            off, on, rx = r["off"], r["on"], r["relax"]
            tap_off = (off["cpu_s"] - rx["cpu_s"]) / off["end_time"]
            tap_on = (on["cpu_s"] - rx["cpu_s"]) / on["end_time"]
            removed = 1.0 - on["steps_taken"] / max(on["steps_plain"], 1)
            lines.append(
                f"| {r['scene']} | {off['n_particles']} | {off['steps_taken']:,} ({off['end_time']:.3f}) "
                f"| {on['steps_taken']:,} / {on['steps_plain']:,} ({on['end_time']:.3f}) "
                f"| {100 * removed:.1f} % | {off['cpu_s']:.1f} ({rx['cpu_s']:.1f}) | {on['cpu_s']:.1f} "
                f"| {tap_off:.2f} / {tap_on:.2f} = **{tap_off / tap_on if tap_on > 0 else float('nan'):.2f}x** |")
        lines.append("")
    if p2:
        lines += ["| scene (to rest) | members | tau_r without the jump: mean +- sd (s) | with: mean +- sd (s) | difference / sd | steps off / on (mean) |",
                  "|---|---|---|---|---|---|"]
        for r in p2:
            a = [x["tau_r"] for x in r["off"]]
            b = [x["tau_r"] for x in r["on"]]
            sa, sb = statistics.stdev(a), statistics.stdev(b)
            pooled = ((sa * sa + sb * sb) / 2) ** 0.5
            lines.append(
                f"| {r['scene']} | {len(a)} | {statistics.mean(a):.4f} +- {sa:.4f} "
                f"| {statistics.mean(b):.4f} +- {sb:.4f} "
                f"| {(statistics.mean(b) - statistics.mean(a)) / pooled:+.2f} "
                f"| {statistics.mean(x['steps_taken'] for x in r['off']):,.0f} / "
                f"{statistics.mean(x['steps_taken'] for x in r['on']):,.0f} |")
            lines.append("")
            lines.append(f"{r['scene']} members, tau_r off: " + ", ".join(f"{x:.4f}" for x in a)
                         + "; on: " + ", ".join(f"{x:.4f}" for x in b))
            lines.append("")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tapdecay")
    ap.add_argument("outdir")
    ap.add_argument("--members", type=int, default=4)
    ap.add_argument("--part", default="both")
    ap.add_argument("--rest-scenes", nargs="*", help="part 2: only these scenes (default: all)")
    ap.add_argument("--machine", default="2-core sandbox, loaded by other helpers")
    ap.add_argument("--report", nargs="*", help="only the table, from these skip_jump.json files")
    a = ap.parse_args()
    if a.report is not None:
        p1, p2 = [], []
        for f in a.report:
            with open(f) as h:
                d = json.load(h)
            p1 += d["part1"]
            p2 += d["part2"]
        md = table(p1, p2, a.machine)
        with open(os.path.join(a.outdir, "skip_jump.md"), "w") as f:
            f.write(md)
        print(md)
        return
    td = os.path.realpath(a.tapdecay)
    out = os.path.realpath(a.outdir)
    os.makedirs(out, exist_ok=True)
    os.chdir(os.path.join(os.path.dirname(os.path.realpath(__file__)), ".."))
    p1 = part1(td, out) if a.part in ("1", "both") else []
    p2 = part2(td, out, a.members, a.rest_scenes) if a.part in ("2", "both") else []
    with open(os.path.join(out, "skip_jump.json"), "w") as f:
        json.dump(dict(machine=a.machine, part1=p1, part2=p2), f, indent=1)
    md = table(p1, p2, a.machine)
    with open(os.path.join(out, "skip_jump.md"), "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
