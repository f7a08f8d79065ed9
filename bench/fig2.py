#!/usr/bin/python3
"""Cost of the Fig. 2 sweeps, and what skipping free flights saves (bench/README.md).

    /usr/bin/python3 bench/fig2.py [--tapdecay build/src/cli/tapdecay] [--out build/bench/fig2]
                                   [--results bench/results] [--plain-n 1,2,5,10,20] [--jobs 0]

1. Runs `tapdecay sweep cases/fig2a.toml` and `cases/fig2b.toml` with --force on all cores (or
   --jobs) into OUT/sweeps, and reads /runs of each results.h5: steps taken (steps_taken), the steps
   a plain stepper would take to the same rest times (steps_plain), steps with a contact active
   (contact_steps) and the collision count (collisions_pp + collisions_pw) times t_c/dt, the
   contact-steps figure of the brief; plus the tap window (no skipping while the base moves:
   1/(2f)/dt steps per run).
2. Runs the plain stepper for real on a few representative columns (cases/quickstart.toml: eps =
   0.98, A/d = 2, with integrator.skip_free_flight = false and scene.n_particles = each of
   --plain-n), and the same columns with skipping, one at a time: plain steps per second against N,
   and the measured speed-up of skipping per column.
3. Estimates the plain-stepping cost of all of fig2a + fig2b: the sum over runs of
   steps_plain / (plain steps per CPU-second at that run's N, interpolated linearly in N in time per
   step), as CPU time and as wall time on the sweep's threads (perfect parallel speed-up assumed),
   and compares it with the measured sweeps.
Writes RESULTS/fig2.json and RESULTS/fig2.md (and the same under OUT). Wall and CPU times are both
recorded: on a shared machine the wall time includes waiting for a core, the CPU time does not.
"""
import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import time
import tomllib

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def machine():
    info = {"hostname": platform.node(), "cores": os.cpu_count(), "python": sys.version.split()[0]}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            k, _, v = line.partition(":")
            if k.strip() in ("Model name", "CPU(s)", "Thread(s) per core", "Core(s) per socket",
                             "Hypervisor vendor", "L2 cache", "L3 cache"):
                info[k.strip()] = v.strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    try:
        info["git"] = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"],
                                     capture_output=True, text=True).stdout.strip()
    except OSError:
        pass
    return info


def loadavg():
    with open("/proc/loadavg") as f:
        return [float(x) for x in f.read().split()[:3]]


def busy_seconds():
    """CPU seconds the whole machine has been busy (all processes, all cores), from /proc/stat."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    idle = v[3] + v[4]  # idle + iowait
    return (sum(v[:8]) - idle) / os.sysconf("SC_CLK_TCK")


OTHERS = []  # cores used by other processes during each timed command


def wait_quiet(max_wait, threshold=0.3, window=5.0):
    """Waits (up to max_wait s) until other processes use less than `threshold` cores over `window`
    seconds; returns the last measured load in cores."""
    deadline = time.time() + max_wait
    while True:
        b0 = busy_seconds()
        time.sleep(window)
        load = (busy_seconds() - b0) / window
        if load < threshold or time.time() > deadline:
            return load


def timed(cmd, log=None):
    """Runs cmd; returns (wall s, child CPU s (user + sys), returncode, stdout). Also records how many
    cores other processes on the machine kept busy meanwhile (OTHERS), since a shared machine
    stretches wall times."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    b0 = busy_seconds()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    b1 = busy_seconds()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    OTHERS.append(max(0.0, (b1 - b0) - cpu) / wall if wall > 0 else 0.0)
    if log:
        with open(log, "w") as f:
            f.write("$ " + " ".join(cmd) + "\n" + p.stdout + p.stderr)
    return wall, cpu, p.returncode, p.stdout + p.stderr


def read_sweep(folder):
    with h5py.File(os.path.join(folder, "results.h5"), "r") as f:
        text = f.attrs["case"]
        case = tomllib.loads(text.decode() if isinstance(text, bytes) else text)
        r = f["runs"]
        cols = {k: r[k][()] for k in ("n_particles", "steps_taken", "steps_plain", "contact_steps",
                                       "collisions_pp", "collisions_pw", "wall_time_s", "frequency",
                                       "tau_r")}
        status = [s.decode() if isinstance(s, bytes) else s for s in r["status"][()]]
    cols["status"] = np.array(status)
    return case, cols


def summarise(name, case, c, wall, cpu, threads):
    x = case["integrator"]["dt_over_tc"]
    tc = case["contact"]["contact_time"]
    dt = x * tc
    per_contact = int(round(1.0 / x))
    coll = int(c["collisions_pp"].sum() + c["collisions_pw"].sum())
    tap_window = int(np.sum(np.floor(1.0 / (2.0 * c["frequency"]) / dt)))
    s = {
        "sweep": name, "runs": int(len(c["steps_taken"])),
        "at_rest": int(np.sum(c["status"] == "at_rest")), "failed": int(np.sum(c["status"] == "failed")),
        "contact_time": tc, "dt_over_tc": x, "threads": threads,
        "wall_s": wall, "cpu_s": cpu, "sum_run_wall_s": float(c["wall_time_s"].sum()),
        "steps_taken": int(c["steps_taken"].sum()), "steps_plain": int(c["steps_plain"].sum()),
        "contact_steps": int(c["contact_steps"].sum()),
        "collisions_pp": int(c["collisions_pp"].sum()), "collisions_pw": int(c["collisions_pw"].sum()),
        "collisions_x_tc_over_dt": coll * per_contact,
        "tap_window_steps": tap_window,
        "simulated_time_s": float(np.nansum(c["tau_r"])),
    }
    s["plain_over_taken"] = s["steps_plain"] / s["steps_taken"]
    s["taken_over_contact_steps"] = s["steps_taken"] / s["contact_steps"]
    s["taken_over_collision_steps"] = s["steps_taken"] / s["collisions_x_tc_over_dt"]
    s["contact_steps_over_collision_steps"] = s["contact_steps"] / s["collisions_x_tc_over_dt"]
    s["tap_window_share_of_taken"] = tap_window / s["steps_taken"]
    s["steps_per_cpu_s"] = s["steps_taken"] / cpu if cpu > 0 else float("nan")
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tapdecay", default=os.path.join(ROOT, "build/src/cli/tapdecay"))
    ap.add_argument("--out", default=os.path.join(ROOT, "build/bench/fig2"))
    ap.add_argument("--results", default=os.path.join(ROOT, "bench/results"))
    ap.add_argument("--plain-n", default="1,2,5,10,20")
    ap.add_argument("--jobs", type=int, default=0, help="sweep threads (0: all cores)")
    ap.add_argument("--skip-sweeps", action="store_true", help="reuse OUT/sweeps (no rerun)")
    ap.add_argument("--repeat", type=int, default=2,
                    help="run every timed command this many times and keep the fastest (default 2)")
    ap.add_argument("--wait-quiet", type=float, default=0.0,
                    help="before each timed command wait up to this many seconds for the machine to be "
                         "idle (other processes < 0.3 cores), for timings on a shared machine")
    a = ap.parse_args()
    exe = os.path.abspath(a.tapdecay)
    os.makedirs(a.out, exist_ok=True)
    sweeps_dir = os.path.join(a.out, "sweeps")
    threads = a.jobs if a.jobs > 0 else os.cpu_count()
    res = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "machine": machine(), "tapdecay": exe, "sweeps": [], "plain": []}
    res["loadavg_before"] = loadavg()

    # 1. the sweeps
    for name in ("fig2a", "fig2b"):
        cmd = [exe, "sweep", f"cases/{name}.toml", "--force", "-q",
               "--set", f"output.directory={sweeps_dir}"]
        if a.jobs > 0:
            cmd += ["--jobs", str(a.jobs)]
        if a.skip_sweeps:
            wall = cpu = float("nan")
        else:
            best, reps = None, []
            for rep in range(a.repeat):
                if a.wait_quiet > 0:
                    print(f"  machine load before: {wait_quiet(a.wait_quiet):.2f} cores", flush=True)
                print("$", " ".join(cmd), flush=True)
                la0 = loadavg()
                w, c, rc, out = timed(cmd, os.path.join(a.out, f"{name}.log"))
                if rc != 0:
                    sys.exit(f"{name} failed (rc {rc}):\n{out[-3000:]}")
                print(f"  wall {w:.1f} s, CPU {c:.1f} s, others {OTHERS[-1]:.2f} cores", flush=True)
                reps.append({"wall_s": w, "cpu_s": c, "other_cores_busy": OTHERS[-1]})
                if best is None or w < best[0]:
                    best = (w, c, OTHERS[-1], la0)
            wall, cpu, others, la = best
        case, cols = read_sweep(os.path.join(sweeps_dir, name))
        s = summarise(name, case, cols, wall, cpu, threads)
        s["command"] = " ".join(["tapdecay"] + cmd[1:])
        if not a.skip_sweeps:
            s["loadavg_before"] = la
            s["loadavg_after"] = loadavg()
            s["other_cores_busy"] = others
            s["repeats"] = reps
        s["_cols"] = cols
        res["sweeps"].append(s)
        print(f"  {name}: {s['runs']} runs, wall {wall:.1f} s, CPU {cpu:.1f} s, "
              f"other processes kept {s.get('other_cores_busy', float('nan')):.2f} cores busy, "
              f"{s['steps_taken']:.4g} steps taken, {s['steps_plain']:.4g} plain", flush=True)

    # 2. the plain stepper for real, and the same columns with skipping
    plain_dir = os.path.join(a.out, "plain")
    for n in [int(v) for v in a.plain_n.split(",")]:
        row = {"n_particles": n}
        for skip in (False, True):
            tag = "skip" if skip else "plain"
            name = f"quickstart_n{n}_{tag}"
            cmd = [exe, "run", "cases/quickstart.toml", "-q",
                   "--set", f"integrator.skip_free_flight={'true' if skip else 'false'}",
                   "--set", f"scene.n_particles={n}", "--set", f"output.directory={plain_dir}",
                   "--set", f"output.name={name}", "--set", "output.sample_interval=1e-2"]
            best, reps = None, []
            for rep in range(a.repeat):
                if a.wait_quiet > 0:
                    wait_quiet(a.wait_quiet)
                w, c, rc, out = timed(cmd, os.path.join(a.out, name + ".log"))
                if rc != 0:
                    sys.exit(f"{name} failed (rc {rc}):\n{out[-3000:]}")
                with open(os.path.join(plain_dir, name + ".summary.json")) as f:
                    sm1 = json.load(f)
                reps.append({"run_wall_s": sm1["wall_time_s"], "process_cpu_s": c,
                             "other_cores_busy": OTHERS[-1]})
                if best is None or sm1["wall_time_s"] < best[3]["wall_time_s"]:
                    best = (w, c, OTHERS[-1], sm1)
            wall, cpu, others, sm = best
            row[tag] = {"command": " ".join(["tapdecay"] + cmd[1:]), "process_wall_s": wall,
                        "other_cores_busy": others, "repeats": reps,
                        "process_cpu_s": cpu, "run_wall_s": sm["wall_time_s"], "tau_r": sm["tau_r"],
                        "steps_taken": sm["steps_taken"], "steps_plain": sm["steps_plain"],
                        "collisions": sm["collisions_pp"] + sm["collisions_pw"]}
        p, s = row["plain"], row["skip"]
        # The engine's own wall time of the run (relaxation + tap, no process start or file close);
        # the process CPU time beside it shows whether the core was shared.
        p["steps_per_s"] = p["steps_taken"] / p["run_wall_s"]
        p["steps_per_cpu_s"] = p["steps_taken"] / p["process_cpu_s"]
        s["steps_per_s"] = s["steps_taken"] / s["run_wall_s"]
        row["speedup_wall"] = p["run_wall_s"] / s["run_wall_s"]
        row["step_ratio"] = p["steps_taken"] / s["steps_taken"]
        row["tau_r_rel_diff"] = (s["tau_r"] - p["tau_r"]) / p["tau_r"]
        res["plain"].append(row)
        print(f"  N={n}: plain {p['steps_taken']:.4g} steps in {p['run_wall_s']:.2f} s "
              f"({p['steps_per_s']:.3g} steps/s, CPU {p['process_cpu_s']:.2f} s); skip "
              f"{s['steps_taken']:.4g} steps in {s['run_wall_s']:.3f} s; speed-up "
              f"{row['speedup_wall']:.1f}x; tau_r {p['tau_r']:.6g} vs {s['tau_r']:.6g}", flush=True)
    res["loadavg_after"] = loadavg()

    # 3. the plain-stepping estimate for the whole sweeps
    ns = np.array([r["n_particles"] for r in res["plain"]], float)
    # CPU seconds per plain step (the process CPU time of the plain run: robust against a shared
    # core; it includes the process start and file writing, a few ms against seconds).
    sec_per_step = np.array([1.0 / r["plain"]["steps_per_cpu_s"] for r in res["plain"]])
    order = np.argsort(ns)
    ns, sec_per_step = ns[order], sec_per_step[order]
    total = {k: 0.0 for k in ("wall_s", "cpu_s", "sum_run_wall_s", "plain_cpu_est_s")}
    total_int = {k: 0 for k in ("runs", "steps_taken", "steps_plain", "contact_steps",
                                "collisions_x_tc_over_dt", "tap_window_steps")}
    for s in res["sweeps"]:
        c = s.pop("_cols")
        est = float(np.sum(c["steps_plain"] * np.interp(c["n_particles"], ns, sec_per_step)))
        s["plain_cpu_est_s"] = est
        s["plain_wall_est_s"] = est / threads
        s["speedup_est_cpu"] = est / s["cpu_s"]
        s["speedup_est_wall"] = s["plain_wall_est_s"] / s["wall_s"]
        for k in total:
            total[k] += s[k]
        for k in total_int:
            total_int[k] += s[k]
    t = {**total, **total_int}
    t["plain_wall_est_s"] = t["plain_cpu_est_s"] / threads
    t["plain_over_taken"] = t["steps_plain"] / t["steps_taken"]
    t["taken_over_contact_steps"] = t["steps_taken"] / t["contact_steps"]
    t["taken_over_collision_steps"] = t["steps_taken"] / t["collisions_x_tc_over_dt"]
    t["contact_steps_over_collision_steps"] = t["contact_steps"] / t["collisions_x_tc_over_dt"]
    t["tap_window_share_of_taken"] = t["tap_window_steps"] / t["steps_taken"]
    t["speedup_est_cpu"] = t["plain_cpu_est_s"] / t["cpu_s"]
    t["speedup_est_wall"] = t["plain_wall_est_s"] / t["wall_s"]
    res["total"] = t

    # Markdown
    m = res["machine"]
    L = ["# Fig. 2 sweep cost (bench/fig2.py)", "",
         f"{res['date']}; {m.get('Model name', '?')}, {m['cores']} cores; tapdecay {m.get('git', '?')}; "
         f"load average before {res['loadavg_before']}, after {res['loadavg_after']}.", "",
         "| sweep | runs | threads | wall [s] | CPU [s] | steps taken | steps plain | plain/taken | "
         "contact steps | collisions x t_c/dt | taken/contact | taken/(coll x t_c/dt) | tap-window share | "
         "est. plain wall [s] | est. speed-up (wall) | other cores busy |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in res["sweeps"] + [dict(t, sweep="total", threads=threads)]:
        L.append(f"| {s['sweep']} | {s['runs']} | {s['threads']} | {s['wall_s']:.1f} | {s['cpu_s']:.1f} | "
                 f"{s['steps_taken']:.4g} | {s['steps_plain']:.4g} | {s['plain_over_taken']:.1f} | "
                 f"{s['contact_steps']:.4g} | {s['collisions_x_tc_over_dt']:.4g} | "
                 f"{s['taken_over_contact_steps']:.3f} | {s['taken_over_collision_steps']:.3f} | "
                 f"{s['tap_window_share_of_taken']:.3f} | {s['plain_wall_est_s']:.0f} | "
                 f"{s['speedup_est_wall']:.0f} | {s.get('other_cores_busy', float('nan')):.2f} |")
    L += ["", f"Times: the fastest of {a.repeat} repeats of each command; 'other cores busy' is the load of other "
          "processes on the machine during that repeat (a shared machine stretches wall times).", ""]
    L += ["Plain stepper measured (cases/quickstart.toml, eps = 0.98, A/d = 2, t_c = 1e-5 s, dt = t_c/50):", "",
          "| N | plain steps | plain wall [s] | plain CPU [s] | plain steps/CPU-s | skip steps | skip wall [s] | "
          "speed-up | tau_r plain [s] | tau_r skip [s] | rel. diff | other cores busy |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["plain"]:
        p, s = r["plain"], r["skip"]
        L.append(f"| {r['n_particles']} | {p['steps_taken']:.4g} | {p['run_wall_s']:.2f} | "
                 f"{p['process_cpu_s']:.2f} | {p['steps_per_cpu_s']:.3g} | {s['steps_taken']:.4g} | "
                 f"{s['run_wall_s']:.3f} | {r['speedup_wall']:.1f} | {p['tau_r']:.6f} | {s['tau_r']:.6f} | "
                 f"{r['tau_r_rel_diff']:+.1e} | {p['other_cores_busy']:.2f} |")
    L += ["", f"Estimated plain stepping of fig2a + fig2b: {t['plain_cpu_est_s']:.0f} CPU-s, "
          f"{t['plain_wall_est_s']:.0f} s wall on {threads} threads, against {t['wall_s']:.1f} s measured "
          f"(speed-up {t['speedup_est_wall']:.0f}x in wall time; {t['speedup_est_cpu']:.0f}x in CPU time, "
          f"against the sweeps' {t['cpu_s']:.1f} CPU-s).", ""]
    L += [f"All repeats of {s['sweep']}: " + ", ".join(
        f"{r['wall_s']:.1f} s wall / {r['cpu_s']:.1f} CPU-s (others {r['other_cores_busy']:.2f})"
        for r in s.get("repeats", [])) for s in res["sweeps"]]
    L += ["", "Commands:", ""]
    L += [f"    {s['command']}" for s in res["sweeps"]]
    L += [f"    {r[k]['command']}" for r in res["plain"] for k in ("plain", "skip")]
    md = "\n".join(L) + "\n"
    for d in {a.out, a.results}:
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "fig2.json"), "w") as f:
            json.dump(res, f, indent=1)
        with open(os.path.join(d, "fig2.md"), "w") as f:
            f.write(md)
    print(md)


if __name__ == "__main__":
    main()
