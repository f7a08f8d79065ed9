#!/usr/bin/python3
"""box3d speed of two builds, alternated in one run (before, after, before, after, ...).

Two workloads:
  bed   the frictionless 10,000-sphere bed of bench/box3d_throughput.cpp, started from a settled bed
        saved once (--bed, a data file written by its --data), on 1 and 2 threads;
  fig7  the paper's Fig. 7 scene at full size with friction (cases/fig7_full.toml: 4000 spheres,
        20 d x 20 d, mu = 1 everywhere, 2 threads), relaxation and the start of the tap as the case
        file sets them, with `tapdecay run` (docs/performance.md ran shorter spans on 1 thread with
        --set, from bench/results/box3d_before_after_fig7.txt's loop).
For each, the best of --reps (wall time and CPU time of the process, from its rusage) per build.

  /usr/bin/python3 bench/box3d_before_after.py --before /tmp/demperf/before --after build \\
      --bed /tmp/demperf/bed.data --reps 3 --out bench/results/box3d_before_after
"""
import argparse
import json
import os
import re
import resource
import subprocess
import time


def timed(cmd, env):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.monotonic() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if p.returncode not in (0, 3):
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return p.stdout, wall, cpu


def load():
    return os.getloadavg()[0]


def bed_run(build, args, env):
    out, wall, cpu = timed([os.path.join(build, "bench/tapdecay_box3d_throughput"), "--n", "10000",
                            "--width", "20", "--load", args.bed, "--settled-steps",
                            str(args.settled_steps), "--tapped-steps", str(args.tapped_steps),
                            "--threads", "1,2"], env)
    runs = {}
    for m in re.finditer(r"threads (\d+): .*? all ([0-9.e+]+) .*?([0-9.e+]+) per CPU-second.*?"
                         r"mean z ([0-9.e+-]+) m, mean v_z ([0-9.e+-]+)", out):
        runs[int(m.group(1))] = {"rate": float(m.group(2)), "rate_per_cpu_s": float(m.group(3)),
                                 "mean_z": m.group(4), "mean_vz": m.group(5)}
    return {"wall_s": wall, "cpu_s": cpu, "threads": runs}


def fig7_run(build, args, env, tag):
    name = f"fig7_full_{tag}"
    out, wall, cpu = timed([os.path.join(build, "src/cli/tapdecay"), "run", args.case, "--set",
                            f"output.directory={args.runs}", "--set", f"output.name={name}"], env)
    m = re.search(r"steps: (\d+) taken", out)
    return {"wall_s": wall, "cpu_s": cpu, "steps_taken": int(m.group(1)) if m else None,
            "summary": out[-600:]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--bed", required=True)
    ap.add_argument("--case", default="cases/fig7_full.toml")
    ap.add_argument("--runs", default="/tmp/demperf/runs")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--settled-steps", type=int, default=2000)
    ap.add_argument("--tapped-steps", type=int, default=16668)
    ap.add_argument("--workloads", default="bed,fig7")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    env = dict(os.environ)
    work = args.workloads.split(",")
    res = {"machine": "2-core shared sandbox (AMD EPYC), loaded by other engineers' builds",
           "args": vars(args), "reps": []}
    for rep in range(args.reps):
        for tag, build in (("before", args.before), ("after", args.after)):
            row = {"rep": rep, "build": tag, "load_before": load()}
            if "bed" in work:
                row["bed"] = bed_run(build, args, env)
            if "fig7" in work:
                row["fig7"] = fig7_run(build, args, env, tag)
            row["load_after"] = load()
            res["reps"].append(row)
            print(json.dumps({k: v for k, v in row.items()}, default=str)[:600], flush=True)
            with open(args.out + ".json", "w") as f:
                json.dump(res, f, indent=1)
    lines = [f"# box3d before/after ({args.before} vs {args.after}), best of {args.reps}, "
             "alternated; 2-core shared machine", ""]
    for w in work:
        for tag in ("before", "after"):
            rows = [r[w] for r in res["reps"] if r["build"] == tag]
            if w == "bed":
                for th in (1, 2):
                    best = max(r["threads"][th]["rate"] for r in rows if th in r["threads"])
                    cpu = max(r["threads"][th]["rate_per_cpu_s"] for r in rows
                              if th in r["threads"])
                    lines.append(f"bed {tag} threads {th}: best {best:.4g} particle-steps/s "
                                 f"(wall), {cpu:.4g} per CPU-second")
            else:
                lines.append(f"fig7 {tag}: best wall {min(r['wall_s'] for r in rows):.1f} s, "
                             f"best CPU {min(r['cpu_s'] for r in rows):.1f} s")
    with open(args.out + ".md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
