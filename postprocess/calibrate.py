#!/usr/bin/python3
"""Kernel calibration (docs/bridge.md, "Kernel calibration"): fit one free parameter of a continuum (BSR) kernel so
that the continuum's E(t) matches the DEM's over a training set of N; validate on held-out N.

    calibrate.py CASE [--param viscosity] [--target kernel|wall] [--train 2,4,6]
                 [--validate 3,5,8] [--lo 1e-8] [--hi 1e-4] [--grid 5] [--out DIR] [--set K=V ...]

For every N of both sets the DEM run (scene.engine = dem) is the reference, run once. The
objective is the mean over the training N of the relative L2 distance of the clipped ln(E/E0)
(compare.rel_l2_ln_energy: from the end of the tap to the larger tau_r). The parameter p is
searched in log10 p on [lo, hi]: a grid of ``--grid`` values, then a bounded Brent search
(scipy.optimize.minimize_scalar) between the grid neighbours of the best grid value. The
calibrated value is then run at the validation N. Output: DIR/calibration.json (every
evaluation, with its run files), DIR/calibration.md, DIR/calibration.png.

Runs go through the tapdecay binary (build/src/cli/tapdecay, or $TAPDECAY, or --tapdecay).
"""

import argparse
import json
import math
import os
import sys

import numpy as np

import compare
import tdio


def parse_n(text):
    return [int(x) for x in str(text).split(",") if x.strip()]


def fit_scalar(objective, lo, hi, n_grid=5, xatol=0.02, log=True, maxiter=12):
    """Minimise objective(p) over p in [lo, hi] (in log10 p when ``log``): a grid of n_grid
    values, then bounded Brent between the grid neighbours of the best one.

    Returns (p_best, f_best, history) with history a list of (p, f) in evaluation order; NaN
    objective values count as +inf."""
    from scipy.optimize import minimize_scalar

    fwd = (lambda p: math.log10(p)) if log else (lambda p: p)
    inv = (lambda x: 10.0 ** x) if log else (lambda x: x)
    history = []
    cache = {}

    def f(x):
        key = round(x, 12)
        if key not in cache:
            p = inv(x)
            val = float(objective(p))
            cache[key] = val if math.isfinite(val) else math.inf
            history.append((p, val))
        return cache[key]

    a, b = fwd(lo), fwd(hi)
    grid = np.linspace(a, b, max(int(n_grid), 3))
    vals = [f(x) for x in grid]
    k = int(np.argmin(vals))
    left, right = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = minimize_scalar(f, bounds=(left, right), method="bounded",
                          options={"xatol": xatol, "maxiter": maxiter})
    best_x = min(cache, key=cache.get)
    if math.isfinite(res.fun) and res.fun <= cache[best_x]:
        best_x = round(res.x, 12)
    return inv(best_x), cache[best_x], history


class Runner:
    """Runs DEM references and BSR evaluations of one case with tapdecay, caching the files."""

    def __init__(self, case, out, sets, target, param, exe):
        self.case, self.out, self.sets = case, out, list(sets)
        self.target, self.param, self.exe = target, param, exe
        os.makedirs(os.path.join(out, "runs"), exist_ok=True)
        self.dem = {}

    def dem_run(self, n):
        if n not in self.dem:
            name = f"dem_n{n:02d}"
            path = os.path.join(self.out, "runs", f"{name}.h5")
            if not os.path.exists(path):
                compare.run_case(self.exe, self.case, os.path.join(self.out, "runs"), name,
                                 self.sets + ["scene.engine=dem", f"scene.n_particles={n}"])
            self.dem[n] = compare.load_energy(path)
        return self.dem[n]

    def bsr_run(self, n, p):
        name = f"bsr_n{n:02d}_{self.param}_{p:.6e}".replace("+", "")
        path = os.path.join(self.out, "runs", f"{name}.h5")
        key = "bsr.kernel_parameters" if self.target == "kernel" else "bsr.wall_parameters"
        if not os.path.exists(path):
            compare.run_case(self.exe, self.case, os.path.join(self.out, "runs"), name,
                             self.sets + ["scene.engine=bsr", f"scene.n_particles={n}",
                                          f"{key}={self.param} = {p:.9g}"])
        return compare.load_energy(path)

    def errors(self, n, p):
        a, b = self.dem_run(n), self.bsr_run(n, p)
        tau_rel = (b["tau_r"] - a["tau_r"]) / a["tau_r"]
        return {"n": n, "param": p, "rel_l2_lnE": compare.rel_l2_ln_energy(a, b),
                "tau_r_dem": a["tau_r"], "tau_r_bsr": b["tau_r"], "tau_r_rel_err": tau_rel,
                "dem_file": a["path"], "bsr_file": b["path"]}


OBJECTIVES = {
    # mean over N of the relative L2 distance of ln E (compare.rel_l2_ln_energy)
    "lnE": lambda e: e["rel_l2_lnE"],
    # mean over N of |ln(tau_r BSR / tau_r DEM)|
    "tau_r": lambda e: abs(math.log(e["tau_r_bsr"] / e["tau_r_dem"]))
    if e["tau_r_bsr"] > 0 and e["tau_r_dem"] > 0 else float("nan"),
}


OBJECTIVE_LABELS = {"lnE": "mean rel. L2 of ln E", "tau_r": "mean |ln(tau_r BSR / tau_r DEM)|"}


def summary_errors(result):
    """Mean rel. L2 of ln E and mean |relative tau_r error| of the training and validation runs
    at the calibrated value, whatever the objective."""
    out = {}
    for key in ("train", "validate"):
        rows = result[key]
        out[f"{key}_l2"] = float(np.mean([e["rel_l2_lnE"] for e in rows])) if rows else math.nan
        out[f"{key}_tau"] = float(np.mean([abs(e["tau_r_rel_err"]) for e in rows])) if rows \
            else math.nan
    return out


def calibrate(runner, train, validate, lo, hi, n_grid, objective_name="lnE"):
    evals = []
    score = OBJECTIVES[objective_name]

    def objective(p):
        errs = [runner.errors(n, p) for n in train]
        evals.append({"param": p, "objective": float(np.mean([score(e) for e in errs])),
                      "runs": errs})
        sys.stdout.write(f"  {runner.param} = {p:.4g}: objective = {evals[-1]['objective']:.4f}"
                         f"  tau_r(BSR)/tau_r(DEM) = "
                         + ", ".join(f"{e['tau_r_bsr'] / e['tau_r_dem']:.3g}" for e in errs)
                         + "\n")
        sys.stdout.flush()
        return evals[-1]["objective"]

    p_best, f_best, _ = fit_scalar(objective, lo, hi, n_grid)
    train_errs = [runner.errors(n, p_best) for n in train]
    val_errs = [runner.errors(n, p_best) for n in validate]
    return {"param_name": runner.param, "target": runner.target, "lo": lo, "hi": hi,
            "best": p_best, "train_objective": f_best,
            "objective": objective_name,
            "validate_objective": float(np.mean([score(e) for e in val_errs]))
            if val_errs else float("nan"),
            "train": train_errs, "validate": val_errs, "evaluations": evals,
            "case": runner.case, "sets": runner.sets}


def write_outputs(result, runner, out):
    with open(os.path.join(out, "calibration.json"), "w") as fh:
        json.dump(result, fh, indent=1)
    lines = [f"Calibrated `{result['target']}` parameter `{result['param_name']}` = "
             f"{result['best']:.4g} (searched {result['lo']:.3g} .. {result['hi']:.3g}, log scale; "
             f"case `{result['case']}`, overrides {result['sets']})", "",
             "| set | N | rel. L2 of ln E | tau_r DEM (s) | tau_r BSR (s) | tau_r rel. error | BSR run |",
             "|---|---|---|---|---|---|---|"]
    for label, rows in (("train", result["train"]), ("validate", result["validate"])):
        for e in rows:
            lines.append(f"| {label} | {e['n']} | {e['rel_l2_lnE']:.4f} | {e['tau_r_dem']:.4g} | "
                         f"{e['tau_r_bsr']:.4g} | {e['tau_r_rel_err']:+.3f} | `{e['bsr_file']}` |")
    label = OBJECTIVE_LABELS[result.get("objective", "lnE")]
    stats = summary_errors(result)
    lines += ["", f"Objective ({label}): training {result['train_objective']:.4f}, "
                  f"validation {result['validate_objective']:.4f}.",
              f"Mean rel. L2 of ln E: training {stats['train_l2']:.4f}, validation "
              f"{stats['validate_l2']:.4f}; mean |tau_r error|: training "
              f"{stats['train_tau']:.3f}, validation {stats['validate_tau']:.3f}.", ""]
    md = "\n".join(lines)
    with open(os.path.join(out, "calibration.md"), "w") as fh:
        fh.write(md)
    plt = compare._plt()
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.5))
    ev = sorted(result["evaluations"], key=lambda e: e["param"])
    ax0.semilogx([e["param"] for e in ev], [e["objective"] for e in ev], "o-")
    ax0.axvline(result["best"], color="k", ls=":")
    ax0.set_xlabel(result["param_name"])
    ax0.set_ylabel(f"{OBJECTIVE_LABELS[result.get('objective', 'lnE')]} (training N)")
    for rows, ls in ((result["train"], "-"), (result["validate"], "--")):
        for e in rows:
            a = compare.load_energy(e["dem_file"])
            b = compare.load_energy(e["bsr_file"])
            line = ax1.semilogy(a["t"], np.maximum(a["E"] / a["e0"], 1e-6), ls, lw=0.8,
                                label=f"N={e['n']} DEM")
            ax1.semilogy(b["t"], np.maximum(b["E"] / b["e0"], 1e-6), ls, lw=1.6, alpha=0.5,
                         color=line[0].get_color(), label=f"N={e['n']} BSR")
    ax1.set_xlabel("t (s)")
    ax1.set_ylabel("E/E0")
    ax1.set_title("solid: training N, dashed: validation N; thin: DEM, thick: BSR", fontsize=9)
    ax1.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "calibration.png"), dpi=110)
    plt.close(fig)
    return md


def main(argv=None):
    ap = argparse.ArgumentParser(prog="calibrate.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("--param", default="viscosity")
    ap.add_argument("--target", choices=("kernel", "wall"), default="kernel")
    ap.add_argument("--train", default="2,4,6")
    ap.add_argument("--validate", default="3,5,8")
    ap.add_argument("--lo", type=float, default=1e-8)
    ap.add_argument("--hi", type=float, default=1e-4)
    ap.add_argument("--grid", type=int, default=5)
    ap.add_argument("--objective", choices=sorted(OBJECTIVES), default="lnE",
                    help="lnE: mean rel. L2 of ln E (default); tau_r: mean |ln(tau_BSR/tau_DEM)|")
    ap.add_argument("--out", default="runs/calibration")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--tapdecay", default=None)
    args = ap.parse_args(argv)
    exe = compare.find_tapdecay(args.tapdecay)
    runner = Runner(args.case, args.out, args.set, args.target, args.param, exe)
    result = calibrate(runner, parse_n(args.train), parse_n(args.validate), args.lo, args.hi,
                       args.grid, args.objective)
    sys.stdout.write(write_outputs(result, runner, args.out))
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
