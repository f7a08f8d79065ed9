#!/usr/bin/python3
"""Where the DEM column leaves the 1/N law, against eps, and why (docs/model.md, "Where the 1/N law
ends: the N = 19, 20 excess").

    /usr/bin/python3 bench/inelastic_collapse.py [--tapdecay build/src/cli/tapdecay] [--runs runs]
        [--results bench/results] [--figure docs/figures/inelastic_collapse.png] [--no-run]

1. Runs `tapdecay sweep cases/collapse_onset.toml` (eps = 0.84 .. 0.94, N = 1 .. 60, ensembles of
   5 by tap.amplitude_relative_shift, t_c = 1e-4 s) and `cases/collapse_onset_tc.toml` (eps = 0.88
   at t_c = 1e-5 s) into RUNS (a sweep reuses the run files it already has; about 5 minutes on 2
   cores from nothing). --no-run reads what is there.
2. Per eps: Eq. 5 fitted (tapdecay fit, the sweep's weights sqrt(sem^2 + (1e-3 tau_r)^2)) on the
   small-N part N <= N_FIT; its uncertainty at every N from B bootstrap refits in which every
   point's members are redrawn with replacement. The residual of N: z = (mean tau_r - trend) /
   sqrt(sem^2 + sd_trend^2). **Onset** N*: the first N > N_FIT with z > Z_ONSET at N and at the next
   N of the sweep (an excess that persists, not one point's noise); bracketed by the N before it.
3. Two direct indicators per run, from the run file (trajectories sampled every 1e-2 s): the
   **ejection height**, max over t after the landing (the first sample with E <= 0.1 E0 after the
   flight) of the top particle's height above its rest height, in d; and the **in-flight
   clustering**, the mean number of active contacts per particle over the flight (samples with
   E >= 0.5 E0 after 0.05 s): a collapsing gas forms clusters in enduring contact before it lands.
   Also the collisions per particle (collisions_pp / N) from the sweep's /runs.
4. Beside N*: McNamara & Young's threshold for collapse, N_c ~ ln(1/(1-eps))/(1-eps) (prefactor 1,
   the scaling of their abstract), and ln(4/(1-eps))/(1-eps), which gives their simulated ~88 at
   eps = 0.95; and one-parameter fits of N* to c ln(1/(1-eps))/(1-eps) and to c/(1-eps).
Writes RESULTS/inelastic_collapse.json (every number), RESULTS/inelastic_collapse.md (the tables),
RESULTS/inelastic_collapse_runs.csv (the per-run raw numbers) and the figure.
"""
import argparse
import csv
import datetime
import json
import math
import os
import platform
import subprocess
import sys

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "postprocess"))
import tdio  # noqa: E402
import tdtheory  # noqa: E402

CASES = ("collapse_onset", "collapse_onset_tc")
N_FIT = 10       # the trend is fitted on N <= N_FIT (8 N values: 1-6, 8, 10)
Z_ONSET = 3.0    # departure: z > 3 at N and at the next N
N_BOOT = 200
LANDED = 0.1     # E/E0 at or below which the bed has landed (after the flight, E ~ 3.6 E0)
FLIGHT = 0.5     # E/E0 at or above which the bed is in its flight


def run_sweeps(exe, runs):
    for name in CASES:
        cmd = [exe, "sweep", os.path.join(ROOT, "cases", f"{name}.toml"), "-q",
               "--set", f"output.directory={runs}"]
        print("running:", " ".join(cmd), flush=True)
        subprocess.run(["nice", "-n", "10"] + cmd, check=True, stdout=subprocess.DEVNULL)


def run_indicators(path, n, d, e0):
    """Ejection height (d), in-flight contacts per particle, from one run file."""
    with h5py.File(path, "r") as f:
        t = f["series/time"][:]
        e = f["series/energy"][:] / e0
        contacts = f["series/contacts"][:].astype(float)
        z = f["trajectories/z"][:]
        top_rest = float(np.max(f["rest_state/z"][:]))
    flight = (t >= 0.05) & (e >= FLIGHT)
    in_flight = float(np.mean(contacts[flight]) / n) if flight.any() else math.nan
    after = np.where((t > 0.05) & (e <= LANDED))[0]
    if after.size == 0:
        return math.nan, in_flight
    top = np.max(z[after[0]:], axis=1)
    return float((np.max(top) - top_rest) / d), in_flight


def read_sweep(path):
    res = tdio.read_results(path, points=("point", "n_particles", "restitution"),
                            runs=("point", "member", "status", "tau_r", "collisions_pp", "file"))
    folder = os.path.dirname(path)
    pts, runs = res["points"], res["runs"]
    rows = []
    for k in range(runs["_n"]):
        p = int(runs["point"][k])
        i = int(np.where(np.asarray(pts["point"]) == p)[0][0])
        n = int(pts["n_particles"][i])
        f = os.path.join(folder, tdio.to_str(runs["file"][k]))
        summ = tdio.read_run(f, series=())["summary"]
        ej, fl = run_indicators(f, n, float(summ["diameter"]), float(summ["e0"]))
        rows.append({"sweep": os.path.basename(folder), "eps": float(pts["restitution"][i]),
                     "n": n, "member": int(runs["member"][k]),
                     "status": tdio.to_str(runs["status"][k]), "tau_r": float(runs["tau_r"][k]),
                     "collisions_pp": int(runs["collisions_pp"][k]),
                     "contact_time": float(summ["contact_time"]), "ejection_d": ej,
                     "flight_contacts_pp": fl})
    return rows


def aggregate(rows):
    """{eps: {n: dict(mean, sem, std, members, ...)}} of the at-rest members."""
    out = {}
    for r in rows:
        if r["status"] != "at_rest" or not math.isfinite(r["tau_r"]):
            continue
        out.setdefault(r["eps"], {}).setdefault(r["n"], []).append(r)
    agg = {}
    for eps, by_n in out.items():
        agg[eps] = {}
        for n, rs in sorted(by_n.items()):
            tau = np.array([r["tau_r"] for r in rs])
            agg[eps][n] = {"tau": tau, "mean": float(tau.mean()),
                           "std": float(tau.std(ddof=1)) if tau.size > 1 else 0.0,
                           "sem": float(tau.std(ddof=1) / math.sqrt(tau.size)) if tau.size > 1
                           else 0.0,
                           "collisions_per_particle": float(np.mean([r["collisions_pp"] for r in rs])
                                                            / n),
                           "ejection_d": float(np.median([r["ejection_d"] for r in rs])),
                           "flight_contacts_pp": float(np.mean([r["flight_contacts_pp"]
                                                                for r in rs]))}
    return agg


def weights(tau, sem):
    return np.hypot(sem, 1e-3 * tau)


def onset(by_n, seed=1):
    """The Eq. 5 trend of N <= N_FIT, its bootstrap spread at every N, z and the onset N*."""
    ns = np.array(sorted(by_n))
    small = ns[ns <= N_FIT]
    mean = np.array([by_n[n]["mean"] for n in ns])
    sem = np.array([by_n[n]["sem"] for n in ns])
    sel = ns <= N_FIT
    fit = tdtheory.fit_rest_time([(ns[sel], mean[sel], weights(mean[sel], sem[sel]))])[0]
    rng = np.random.default_rng(seed)
    sets = []
    for _ in range(N_BOOT):
        m, s = [], []
        for n in small:
            x = rng.choice(by_n[n]["tau"], size=by_n[n]["tau"].size, replace=True)
            m.append(x.mean())
            s.append(x.std(ddof=1) / math.sqrt(x.size) if x.size > 1 else 0.0)
        m, s = np.array(m), np.array(s)
        sets.append((small, m, weights(m, s)))
    boots = [f for f in tdtheory.fit_rest_time(sets) if f["converged"]]
    curves = np.array([f["alpha"] / ns ** f["beta"] + f["gamma"] for f in boots])
    trend = fit["alpha"] / ns ** fit["beta"] + fit["gamma"]
    sd = np.std(curves, axis=0, ddof=1)
    z = (mean - trend) / np.hypot(sem, sd)
    n_star, prev = math.nan, math.nan
    for k in range(len(ns) - 1):
        if ns[k] > N_FIT and z[k] > Z_ONSET and z[k + 1] > Z_ONSET:
            n_star, prev = int(ns[k]), int(ns[k - 1])
            break
    # (B) model-free: the first N whose tau_r exceeds the previous N's by > Z_ONSET combined sem
    # (tau_r rising with N, which no Eq. 5 with alpha > 0 does).
    z_rise = [math.nan] + [(mean[k] - mean[k - 1]) / math.hypot(sem[k], sem[k - 1])
                           if math.hypot(sem[k], sem[k - 1]) > 0 else math.nan
                           for k in range(1, len(ns))]
    rise, rise_prev = math.nan, math.nan
    for k in range(1, len(ns)):
        if ns[k] > 2 and z_rise[k] > Z_ONSET:
            rise, rise_prev = int(ns[k]), int(ns[k - 1])
            break
    jump = int(np.argmax(np.diff(mean))) + 1
    return {"fit": {k: fit[k] for k in ("alpha", "beta", "gamma", "alpha_err", "beta_err",
                                        "gamma_err", "reduced_chi2")},
            "n_boot_converged": len(boots), "n": ns.tolist(), "mean": mean.tolist(),
            "sem": sem.tolist(), "trend": trend.tolist(), "trend_sd": sd.tolist(),
            "z": z.tolist(), "onset": n_star, "onset_after": prev, "z_rise": z_rise,
            "rise": rise, "rise_after": rise_prev, "largest_rise": int(ns[jump]),
            "largest_rise_after": int(ns[jump - 1]),
            "largest_rise_s": float(mean[jump] - mean[jump - 1]),
            "excess_at_onset": (float(mean[ns == n_star][0] / trend[ns == n_star][0] - 1)
                                if math.isfinite(n_star) else math.nan)}


def my_threshold(eps, four=False):
    """McNamara & Young's collapse threshold: ln(1/(1-eps))/(1-eps) (the scaling, prefactor 1),
    or ln(4/(1-eps))/(1-eps) (four=True: their simulated ~88 at eps = 0.95)."""
    return math.log((4.0 if four else 1.0) / (1.0 - eps)) / (1.0 - eps)


def one_parameter_fit(eps, n_star, shape):
    """c minimising sum (ln N* - ln c shape(eps))^2, and the rms relative deviation."""
    s = np.array([shape(e) for e in eps])
    lc = float(np.mean(np.log(n_star) - np.log(s)))
    dev = np.log(n_star) - lc - np.log(s)
    return math.exp(lc), float(np.sqrt(np.mean(dev ** 2)))


def plot(study, tc, fits, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    eps_list = sorted(study)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    cmap = plt.get_cmap("viridis")
    ax = axes[0]
    for k, eps in enumerate(eps_list):
        o = study[eps]["onset_data"]
        c = cmap(k / max(len(eps_list) - 1, 1))
        n = np.array(o["n"])
        ax.errorbar(n, o["mean"], yerr=o["sem"], fmt="o", ms=3, color=c, label=f"eps = {eps:g}")
        ax.plot(n, o["trend"], "-", color=c, lw=0.8)
        if math.isfinite(o["rise"]):
            ax.axvline(o["rise"], color=c, ls=":", lw=0.8)
    if tc:
        o = tc["onset_data"]
        ax.plot(o["n"], o["mean"], "kx", ms=4, label="eps = 0.88, t_c = 1e-5 s")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(0.5, 15)
    ax.set_xlabel("N")
    ax.set_ylabel("tau_r (s)")
    ax.set_title(f"tau_r (mean +- sem), Eq. 5 fitted on N <= {N_FIT} (lines); dotted: N*_B",
                 fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[1]
    for k, eps in enumerate(eps_list):
        c = cmap(k / max(len(eps_list) - 1, 1))
        by_n = study[eps]["points"]
        n = sorted(by_n)
        ax.plot(n, [max(by_n[m]["ejection_d"], 0.1) for m in n], "o-", ms=3, color=c, lw=0.8,
                label=f"eps = {eps:g}")
        if math.isfinite(study[eps]["onset_data"]["rise"]):
            ax.axvline(study[eps]["onset_data"]["rise"], color=c, ls=":", lw=0.8)
    if tc:
        ax.plot(sorted(tc["points"]), [max(tc["points"][m]["ejection_d"], 0.1)
                                       for m in sorted(tc["points"])], "kx", ms=4,
                label="eps = 0.88, t_c = 1e-5 s")
    ax.legend(fontsize=7)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N")
    ax.set_ylabel("ejection height after landing (d), median")
    ax.set_title("the top particle's rise above its rest height once the bed has landed",
                 fontsize=9)
    ax = axes[2]
    for key, mk, lab in (("onset", "s", "N*_A (Eq. 5 of N <= 10 left)"),
                         ("rise", "o", "N*_B (tau_r rises with N)"),
                         ("largest_rise", "^", "largest rise of tau_r")):
        e = np.array([x for x in eps_list if math.isfinite(study[x]["onset_data"][key])])
        ns = np.array([study[x]["onset_data"][key] for x in e], dtype=float)
        lo = np.array([study[x]["onset_data"][key + "_after"] for x in e], dtype=float)
        ax.errorbar(e, ns, yerr=[ns - lo, np.zeros_like(ns)], fmt=mk, mfc="none" if mk != "o"
                    else "k", color="k", capsize=2, label=lab + " (bar: from the N before)")
    ee = np.linspace(min(eps_list) - 0.01, max(eps_list) + 0.01, 100)
    ax.plot(ee, [my_threshold(x) for x in ee], "b-", label="ln(1/(1-eps))/(1-eps)")
    ax.plot(ee, [my_threshold(x, True) for x in ee], "b--", label="ln(4/(1-eps))/(1-eps)")
    c1 = fits["largest_rise: c/(1-eps)"]["c"]
    ax.plot(ee, c1 / (1 - ee), "r:", label=f"{c1:.2f}/(1-eps) (fit to the largest rise)")
    ax.set_yscale("log")
    ax.set_xlabel("eps")
    ax.set_ylabel("N")
    ax.set_title("onset N* against McNamara & Young's threshold", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tapdecay", default=None)
    ap.add_argument("--runs", default=os.path.join(ROOT, "runs"))
    ap.add_argument("--results", default=os.path.join(ROOT, "bench", "results"))
    ap.add_argument("--figure", default=os.path.join(ROOT, "docs", "figures",
                                                     "inelastic_collapse.png"))
    ap.add_argument("--no-run", action="store_true")
    args = ap.parse_args(argv)
    runs = os.path.abspath(args.runs)
    if not args.no_run:
        run_sweeps(tdtheory.find_tapdecay(args.tapdecay), runs)
    rows = []
    for name in CASES:
        rows += read_sweep(os.path.join(runs, name, "results.h5"))
    study, tc = {}, None
    for name in CASES:
        agg = aggregate([r for r in rows if r["sweep"] == name])
        for eps, by_n in sorted(agg.items()):
            entry = {"points": by_n, "onset_data": onset(by_n),
                     "contact_time": next(r["contact_time"] for r in rows if r["sweep"] == name)}
            if name == "collapse_onset":
                study[eps] = entry
            else:
                tc = entry
    fits = {}
    for key in ("onset", "rise", "largest_rise"):
        eps_on = [e for e in sorted(study) if math.isfinite(study[e]["onset_data"][key])]
        n_on = np.array([study[e]["onset_data"][key] for e in eps_on], dtype=float)
        if len(eps_on) >= 2:
            c, rms = one_parameter_fit(eps_on, n_on, my_threshold)
            fits[f"{key}: c ln(1/(1-eps))/(1-eps)"] = {"c": c, "rms_rel": rms}
            c, rms = one_parameter_fit(eps_on, n_on, lambda e: 1.0 / (1.0 - e))
            fits[f"{key}: c/(1-eps)"] = {"c": c, "rms_rel": rms}

    os.makedirs(args.results, exist_ok=True)
    with open(os.path.join(args.results, "inelastic_collapse_runs.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    md = ["# Where the DEM column leaves the 1/N law (bench/inelastic_collapse.py)", "",
          f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"{platform.node()} (2-core sandbox shared with other work), cases/collapse_onset.toml "
          f"(t_c = {study[min(study)]['contact_time']:g} s) and cases/collapse_onset_tc.toml "
          "(eps = 0.88, t_c = 1e-5 s). A/d = 2, f = 30 Hz, ensembles of 5.", "",
          f"- (A) N*_A: the first N > {N_FIT} with z = (mean - trend)/sqrt(sem^2 + sd_trend^2) > "
          f"{Z_ONSET:g} there and at the next N; trend = Eq. 5 fitted on N <= {N_FIT}, sd_trend "
          f"from {N_BOOT} bootstrap refits over the members.",
          f"- (B) N*_B: the first N > 2 whose mean tau_r exceeds the previous N's by > {Z_ONSET:g} "
          "sqrt(sem_N^2 + sem_prev^2): tau_r rising with N, which no Eq. 5 with alpha > 0 does.",
          "- largest rise: the N with the largest increase of mean tau_r over the previous N.",
          "- ejection: median over the members of the top particle's largest height above its "
          "rest height after the landing (d); collisions: particle-particle contacts opened per "
          "particle; in-flight contacts: active contacts per particle in the flight (largest "
          "value over N).", "",
          f"| eps | t_c (s) | Eq. 5 on N <= {N_FIT}: alpha, beta, gamma (chi2_red) | N*_A (N before) | "
          "N*_B (N before) | z of the rise | largest rise: N (N before), s | ejection at N*_B / "
          "N before (d) | collisions per particle at N*_B / N before | in-flight contacts per "
          "particle | ln(1/(1-eps))/(1-eps) | ln(4/(1-eps))/(1-eps) |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    json_out = {"n_fit": N_FIT, "z_onset": Z_ONSET, "n_boot": N_BOOT, "fits": fits, "eps": {}}
    entries = [(e, study[e]) for e in sorted(study)] + ([(0.88, tc)] if tc else [])
    for eps, s in entries:
        o, p = s["onset_data"], s["points"]
        f = o["fit"]

        def pair(key, n, prev):
            return f"{p[n][key]:.1f} / {p[prev][key]:.1f}" if math.isfinite(n) else "-"

        def fmt_n(n, prev):
            return f"{n} ({prev})" if math.isfinite(n) else "none"

        rz = o["z_rise"][o["n"].index(o["rise"])] if math.isfinite(o["rise"]) else math.nan
        flight = max(v["flight_contacts_pp"] for v in p.values())
        md.append(
            f"| {eps:g} | {s['contact_time']:g} | {f['alpha']:.3g}, {f['beta']:.3f}, "
            f"{f['gamma']:.3g} ({f['reduced_chi2']:.3g}) | {fmt_n(o['onset'], o['onset_after'])} | "
            f"{fmt_n(o['rise'], o['rise_after'])} | {rz:.1f} | {o['largest_rise']} "
            f"({o['largest_rise_after']}), {o['largest_rise_s']:+.2f} | "
            f"{pair('ejection_d', o['rise'], o['rise_after'])} | "
            f"{pair('collisions_per_particle', o['rise'], o['rise_after'])} | {flight:.3f} | "
            f"{my_threshold(eps):.1f} | {my_threshold(eps, True):.1f} |")
        json_out["eps"][f"{eps:g}, t_c = {s['contact_time']:g}"] = {
            "onset": o, "points": {str(n): {k: v for k, v in q.items() if k != "tau"}
                                   for n, q in p.items()}}
    md += ["", "One-parameter fits of the onset N*(eps) (t_c = 1e-4 s, the six eps), rms relative "
           "deviation of ln N*:"]
    for k, v in fits.items():
        md.append(f"- {k}: c = {v['c']:.3f}, rms {v['rms_rel']:.1%}")
    with open(os.path.join(args.results, "inelastic_collapse.json"), "w") as fh:
        json.dump(json_out, fh, indent=1, default=float)
    with open(os.path.join(args.results, "inelastic_collapse.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    os.makedirs(os.path.dirname(args.figure), exist_ok=True)
    plot(study, tc, fits, args.figure)
    print("\n".join(md))
    print("wrote", os.path.join(args.results, "inelastic_collapse.md"), "and", args.figure)


if __name__ == "__main__":
    main()
