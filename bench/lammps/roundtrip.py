#!/usr/bin/python3
"""The LAMMPS round trip: cases exported with `tapdecay export lammps`, run in LAMMPS, imported with
`tapdecay import lammps`, against this engine's own runs of the same cases (docs/lammps.md).

    nice -n 10 /usr/bin/python3 bench/lammps/roundtrip.py [--parts columns,box,cg]
        [--tapdecay build/src/cli/tapdecay] [--lmp lmp] [--work /tmp/lammps_roundtrip]
        [--members 8] [--box-members 4] [--jobs 2] [--results bench/results]

columns: 1D columns (bench/lammps/column.toml) at >= 10 points over N, eps, A/d and the waveform;
  each point an ensemble of --members runs whose amplitudes differ by k x 1e-9 (as the sweeps'
  ensembles: tau_r is chaotic for N > 2). Per point: the median and range of tau_r in both codes.
  Then Eq. 5 fitted (`tapdecay fit`) to the medians over N of both.
box: the bed of bench/lammps/box3d.toml, frictionless and with mu = 0.5, --box-members packings
  (packing.seed + k) in each code: the relaxed bed's mean height, E(t) at a few times and tau_r.
cg: `tapdecay cg` on every box member of both codes: the relaxed bed's coarse-grained mean height,
  height and bulk density, and the coarse-grained kinetic energy at a few times.
Raw results go to RESULTS/lammps_roundtrip.json, the tables to RESULTS/lammps_roundtrip.md.
"""
import argparse
import concurrent.futures as cf
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COLUMN = os.path.join(ROOT, "bench/lammps/column.toml")
BOX = os.path.join(ROOT, "bench/lammps/box3d.toml")

# (label, --set overrides): N, eps, A/d and the waveform around N = 4, eps = 0.9, A/d = 1.
COLUMN_POINTS = [
    ("N=1", {"scene.n_particles": 1}),
    ("N=2", {"scene.n_particles": 2}),
    ("N=4", {"scene.n_particles": 4}),
    ("N=8", {"scene.n_particles": 8}),
    ("N=16", {"scene.n_particles": 16}),
    ("N=4 eps=0.7", {"contact.restitution": 0.7}),
    ("N=4 eps=0.95", {"contact.restitution": 0.95}),
    ("N=4 A/d=0.5", {"tap.amplitude_over_d": 0.5}),
    ("N=4 A/d=2", {"tap.amplitude_over_d": 2.0}),
    ("N=4 A/d=3", {"tap.amplitude_over_d": 3.0}),
    ("N=4 raised_cosine", {"tap.waveform": "raised_cosine", "tap.amplitude_over_d": 2.0}),
    ("N=4 launch_velocity", {"tap.waveform": "launch_velocity"}),
]
FIT_POINTS = ["N=1", "N=2", "N=4", "N=8", "N=16"]
BOX_BEDS = [("frictionless", {}), ("mu=0.5", {"contact.friction": 0.5})]
E_TIMES = (0.0, 0.02, 0.05, 0.1, 0.2, 0.4)


def sets_of(d):
    out = []
    for k, v in d.items():
        out += ["--set", f"{k}={json.dumps(v) if isinstance(v, str) else repr(v)}"]
    return out


def sh(cmd, cwd=None):
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if p.returncode not in (0, 3):  # 3: not at rest by max_time (reported, not fatal)
        raise RuntimeError(f"rc {p.returncode}: {' '.join(cmd)}\n{p.stdout[-2000:]}{p.stderr[-2000:]}")
    return p


def summary(path):
    with open(path) as f:
        return json.load(f)


def engine_run(a, case, sets, name):
    out = os.path.join(a.work, "engine")
    sh([a.tapdecay, "run", case, "-q"] + sets + ["--set", f"output.directory={json.dumps(out)}",
                                                 "--set", f"output.name={json.dumps(name)}"])
    return os.path.join(out, name + ".h5")


def lammps_run(a, case, sets, name):
    folder = os.path.join(a.work, "lammps", name)
    run_file = folder + ".h5"
    if not (a.reuse and os.path.exists(run_file)):
        sh([a.tapdecay, "export", "lammps", case, folder] + sets)
        t0 = time.time()
        sh([a.lmp, "-in", "in.tapdecay", "-log", "lammps.log", "-echo", "none", "-screen", "none"],
           cwd=folder)
        with open(os.path.join(folder, "wall_s"), "w") as f:
            f.write(f"{time.time() - t0}\n")
        sh([a.tapdecay, "import", "lammps", folder, "-o", run_file])
    return run_file


def run_pair(a, case, sets, name):
    """This engine's run and the LAMMPS round trip of one case: both run files."""
    return engine_run(a, case, sets, name), lammps_run(a, case, sets, name)


def tau_r(run_file):
    return summary(run_file[:-3] + ".summary.json")["tau_r"]


def spread(xs):
    xs = [x for x in xs if x is not None and np.isfinite(x)]
    if not xs:
        return {"median": float("nan"), "min": float("nan"), "max": float("nan"), "n": 0}
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "n": len(xs),
            "values": xs}


def columns(a, pool):
    jobs = {}
    points = [(l, o) for l, o in COLUMN_POINTS if not a.points or l in a.points.split(",")]
    for label, over in points:
        for k in range(a.members):
            sets = sets_of(dict(over, **{"tap.amplitude_relative_shift": k * 1e-9}))
            name = "col_" + "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in label) + f"_m{k}"
            jobs[pool.submit(run_pair, a, COLUMN, sets, name)] = (label, k)
    got = {}
    for fut in cf.as_completed(jobs):
        label, k = jobs[fut]
        eng, lmp = fut.result()
        got.setdefault(label, []).append((k, tau_r(eng), tau_r(lmp)))
        print(f"column {label} member {k}: tau_r engine {got[label][-1][1]:.6g} s, "
              f"LAMMPS {got[label][-1][2]:.6g} s", flush=True)
    rows = []
    for label, _ in points:
        members = sorted(got[label])
        e, l = spread([m[1] for m in members]), spread([m[2] for m in members])
        rel = abs(l["median"] - e["median"]) / e["median"]
        width = max(e["max"] - e["min"], l["max"] - l["min"])
        inside = e["min"] <= l["median"] <= e["max"] or abs(l["median"] - e["median"]) <= width
        rows.append({"point": label, "engine": e, "lammps": l, "rel_diff_median": rel,
                     "spread": width, "within": bool(inside or rel <= 0.01)})
    return rows


def fit(a, rows):
    """Eq. 5 fitted by `tapdecay fit` to the medians over N of each code."""
    lines = ["n,tau,sigma,set"]
    for r in rows:
        if r["point"] in FIT_POINTS:
            n = int(r["point"].split("=")[1])
            for code in ("engine", "lammps"):
                s = r[code]
                sigma = max((s["max"] - s["min"]) / 2, 1e-3 * s["median"])
                lines.append(f"{n},{s['median']!r},{sigma!r},{code}")
    table = os.path.join(a.work, "fit_table.csv")
    with open(table, "w") as f:
        f.write("\n".join(lines) + "\n")
    p = sh([a.tapdecay, "fit", table])
    return {"table": lines, "fit": json.loads(p.stdout)}


def series(run_file):
    with h5py.File(run_file, "r") as f:
        s = {k: f["series"][k][()] for k in ("time", "energy", "z_cm")}
        s["e0"] = float(f["summary"].attrs["e0"])
    return s


def at(s, key, t):
    return float(np.interp(t, s["time"], s[key]))


def box(a, pool):
    jobs = {}
    for bed, over in BOX_BEDS:
        for k in range(a.box_members):
            sets = sets_of(dict(over, **{"packing.seed": 1 + k}))
            name = f"box_{bed.replace('=', '').replace('.', '')}_s{k + 1}"  # letters, digits, _
            jobs[pool.submit(run_pair, a, BOX, sets, name)] = (bed, k)
    got = {}
    for fut in cf.as_completed(jobs):
        bed, k = jobs[fut]
        eng, lmp = fut.result()
        got.setdefault(bed, []).append((k, eng, lmp))
        print(f"box {bed} packing {k + 1}: tau_r engine {tau_r(eng):.6g} s, LAMMPS {tau_r(lmp):.6g} s",
              flush=True)
    rows = []
    for bed, _ in BOX_BEDS:
        members = sorted(got[bed])
        row = {"bed": bed, "files": [(e, l) for _, e, l in members]}
        for code, idx in (("engine", 1), ("lammps", 2)):
            ss = [series(m[idx]) for m in members]
            row[code] = {"z_cm_rest": spread([at(s, "z_cm", 0.0) for s in ss]),
                         "tau_r": spread([tau_r(m[idx]) for m in members]),
                         "energy_over_e0": {str(t): spread([at(s, "energy", t) / s["e0"] for s in ss])
                                            for t in E_TIMES}}
        rows.append(row)
    return rows


def cg_measures(cg_file):
    """From `tapdecay cg`'s 1D fields: the bed's mean height, bulk density and height at rest (t = 0),
    and the coarse-grained kinetic energy (flow + thermal, J) at E_TIMES."""
    with h5py.File(cg_file, "r") as f:
        g = f["coarse_grain"]
        t, z, rho = g["time"][()], g["z"][()], g["density"][()]
        ke = g["kinetic_energy_flow"][()] + g["kinetic_energy_thermal"][()]
    r0 = rho[0]
    z_cm = float(np.sum(z * r0) / np.sum(r0))
    bulk = float(np.median(r0[(z > 0.25 * z_cm) & (z < 1.5 * z_cm)]))
    top = float(z[np.nonzero(r0 >= 0.5 * bulk)[0][-1]])
    return {"z_cm": z_cm, "bulk_density": bulk, "height": top,
            "kinetic": {str(x): float(np.interp(x, t, ke)) for x in E_TIMES[1:]}}


def cg(a, box_rows):
    """`tapdecay cg` on every packing of each bed in both codes."""
    out = []
    for row in box_rows:
        got = {"engine": [], "lammps": []}
        for eng, lmp in row["files"]:
            for code, run_file in (("engine", eng), ("lammps", lmp)):
                cg_file = run_file[:-3] + ".cg.h5"
                sh([a.tapdecay, "cg", run_file, "-o", cg_file])
                got[code].append(cg_measures(cg_file))
        r = {"bed": row["bed"]}
        for code, ms in got.items():
            r[code] = {k: spread([m[k] for m in ms]) for k in ("z_cm", "bulk_density", "height")}
            r[code]["kinetic"] = {x: spread([m["kinetic"][x] for m in ms]) for x in ms[0]["kinetic"]}
        out.append(r)
    return out


def fmt_spread(s, scale=1.0, digits=4):
    return (f"{s['median'] * scale:.{digits}g} [{s['min'] * scale:.{digits}g}, "
            f"{s['max'] * scale:.{digits}g}]")


def markdown(res):
    L = ["# LAMMPS round trip (bench/lammps/roundtrip.py)", "",
         f"Machine: {res['machine']}. LAMMPS: `{res['lmp']}` ({res['lammps_version']}). "
         f"Wall time {res['wall_s']:.0f} s.", ""]
    if "columns" in res:
        L += ["## 1D columns: tau_r (s), median [min, max] over the ensemble", "",
              f"bench/lammps/column.toml (t_c = 1e-4 s, dt = t_c/200, f = 30 Hz, eps = 0.9, A/d = 1, "
              f"half-sine unless named), {res['members']} members (A shifted by k x 1e-9).", "",
              "| point | tapdecay | LAMMPS | abs(median difference)/median | spread | within |",
              "|---|---|---|---|---|---|"]
        for r in res["columns"]:
            L.append(f"| {r['point']} | {fmt_spread(r['engine'])} | {fmt_spread(r['lammps'])} | "
                     f"{r['rel_diff_median']:.2e} | {r['spread']:.3g} | {'yes' if r['within'] else 'NO'} |")
        L += ["", "within: the LAMMPS median lies in this engine's range, or the medians differ by no "
              "more than the larger range, or by <= 1 % (the deterministic N = 1, 2).", ""]
    if "fit" in res:
        L += ["## Eq. 5 fitted to the medians over N (`tapdecay fit`)", "", "```",
              json.dumps(res["fit"]["fit"], indent=1), "```", ""]
    if "box" in res:
        L += ["## box3d bed: median [min, max] over the packings", "",
              "bench/lammps/box3d.toml (100 spheres, 5 d x 5 d, walls, eps = 0.9, A/d = 2).", "",
              "| bed | quantity | tapdecay | LAMMPS |", "|---|---|---|---|"]
        for r in res["box"]:
            L.append(f"| {r['bed']} | mean height at rest / d | "
                     f"{fmt_spread(r['engine']['z_cm_rest'], 200, 5)} | {fmt_spread(r['lammps']['z_cm_rest'], 200, 5)} |")
            L.append(f"| {r['bed']} | tau_r (s) | {fmt_spread(r['engine']['tau_r'])} | "
                     f"{fmt_spread(r['lammps']['tau_r'])} |")
            for t in E_TIMES[1:]:
                L.append(f"| {r['bed']} | E({t} s)/E0 | {fmt_spread(r['engine']['energy_over_e0'][str(t)])} | "
                         f"{fmt_spread(r['lammps']['energy_over_e0'][str(t)])} |")
        L.append("")
    if "cg" in res:
        L += ["## `tapdecay cg` on the box beds: median [min, max] over the packings", "",
              "From the 1D coarse-grained fields (default coarse_grain settings): at t = 0 the bed's "
              "mean height and height (where the density falls below half its bulk value), and the "
              "bulk density; the coarse-grained kinetic energy (flow + thermal) at later times.", "",
              "| bed | quantity | tapdecay | LAMMPS |", "|---|---|---|---|"]
        for r in res["cg"]:
            e, l = r["engine"], r["lammps"]
            L.append(f"| {r['bed']} | z_cm / d | {fmt_spread(e['z_cm'], 200, 5)} | {fmt_spread(l['z_cm'], 200, 5)} |")
            L.append(f"| {r['bed']} | height / d | {fmt_spread(e['height'], 200, 4)} | {fmt_spread(l['height'], 200, 4)} |")
            L.append(f"| {r['bed']} | bulk density (kg/m) | {fmt_spread(e['bulk_density'])} | {fmt_spread(l['bulk_density'])} |")
            for x in e["kinetic"]:
                L.append(f"| {r['bed']} | CG kinetic energy at {x} s (J) | {fmt_spread(e['kinetic'][x])} | "
                         f"{fmt_spread(l['kinetic'][x])} |")
        L.append("")
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parts", default="columns,box,cg")
    ap.add_argument("--tapdecay", default=os.path.join(ROOT, "build/src/cli/tapdecay"))
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--work", default="/tmp/lammps_roundtrip")
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--box-members", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--points", default="", help="only these column points (labels, comma-separated)")
    ap.add_argument("--reuse", action="store_true", help="reuse LAMMPS run files already imported")
    ap.add_argument("--results", default=os.path.join(ROOT, "bench/results"))
    a = ap.parse_args()
    a.tapdecay = os.path.abspath(a.tapdecay)
    os.makedirs(a.work, exist_ok=True)
    parts = a.parts.split(",")
    import re
    v = re.search(r"\d+ \w+ \d{4}", subprocess.run([a.lmp, "-h"], capture_output=True, text=True).stdout)
    res = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared, "
                      f"load average {os.getloadavg()[0]:.1f} at the start)",
           "lmp": a.lmp, "lammps_version": v.group(0) if v else "?",
           "members": a.members, "box_members": a.box_members}
    t0 = time.time()
    with cf.ThreadPoolExecutor(a.jobs) as pool:
        if "columns" in parts:
            res["columns"] = columns(a, pool)
            res["fit"] = fit(a, res["columns"])
        if "box" in parts or "cg" in parts:
            res["box"] = box(a, pool)
        if "cg" in parts:
            res["cg"] = cg(a, res["box"])
    res["wall_s"] = time.time() - t0
    os.makedirs(a.results, exist_ok=True)
    tag = "" if a.parts == "columns,box,cg" else "_" + a.parts.replace(",", "_")
    with open(os.path.join(a.results, f"lammps_roundtrip{tag}.json"), "w") as f:
        json.dump(res, f, indent=1, default=str)
    md = markdown(res)
    with open(os.path.join(a.results, f"lammps_roundtrip{tag}.md"), "w") as f:
        f.write(md)
    print(md)
    bad = [r["point"] for r in res.get("columns", []) if not r["within"]]
    if bad:
        print("outside the spread: " + ", ".join(bad), file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
