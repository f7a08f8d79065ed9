#!/usr/bin/python3
"""Plot the run-time-against-error study of the DEM (bench/dt_study.cpp) and state the observed orders.

    build/bench/tapdecay_dt_study --out build/bench/dt_study.json
    /usr/bin/python3 bench/plot_dt_study.py build/bench/dt_study.json -o bench/results \
        [--copy-figure docs/figures/dt_study.png]

Writes OUT/dt_study.png (error against dt/t_c and against wall time, log-log) and OUT/dt_study.md
(tables and the fitted orders). Errors:
  e_eff:  |<e_eff> - eps| (mean over the phases of the first overlap; the exact value of the
          continuous law is eps), |median - eps|, max over phases of |e_eff - eps|, and
          |<e_eff> - <e_eff>(finest)|;
  t_c:    |<duration>/t_c - 1|;
  tau_r:  |<tau_r> - <tau_r>(finest)| / <tau_r>(finest), ensemble means; error bars: one standard
          error of that difference, sqrt(sem^2 + sem_finest^2) / <tau_r>(finest).
Orders are least-squares slopes of log(error) against log(dt) over dt <= t_c/50 (--fit-max; at
larger steps the errors are not yet asymptotic: the mean e_eff error of eps = 0.98 changes sign between
t_c/20 and t_c/50), excluding the finest step for errors measured against it; the local order between
t_c/200 and t_c/400, log2(err(t_c/200)/err(t_c/400)), is given beside it.
"""
import argparse
import json
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def slope(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json")
    ap.add_argument("-o", "--out", default="bench/results")
    ap.add_argument("--copy-figure", default="", help="also copy the PNG here if it is < 200 kB")
    ap.add_argument("--fit-max", type=float, default=1 / 50, help="largest dt/t_c used in the fits")
    a = ap.parse_args()
    with open(a.json) as f:
        d = json.load(f)
    os.makedirs(a.out, exist_ok=True)
    eps_list = sorted({c["eps"] for c in d["collisions"]})
    md = ["# DEM time-step study (bench/dt_study.cpp)", ""]
    md.append(f"Source: `{a.json}`; t_c = {d['contact_time']} s, impact speed {d['impact_speed']} m/s, "
              f"{d['phases']} phases of the first overlap per collision, ensembles of {d['members']} "
              f"for N > 1.")
    md.append("")
    orders = {}

    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    colors = {eps: c for eps, c in zip(eps_list, ["tab:blue", "tab:red", "tab:green", "tab:purple"])}

    # (a) contacts
    md += ["## (a) Single collisions (no gravity)", "",
           "| kind | eps | dt/t_c | <e_eff> | median e_eff | min e_eff | max e_eff | <e>-eps | median-eps | <e>-<e>(finest) | <t>/t_c - 1 | wall/collision [s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for eps in eps_list:
        for kind, marker in (("pair", "o"), ("wall", "x")):
            rows = sorted((c for c in d["collisions"] if c["eps"] == eps and c["kind"] == kind),
                          key=lambda c: -c["dt_over_tc"])
            x = np.array([c["dt_over_tc"] for c in rows])
            e = np.array([c["restitution"]["mean"] for c in rows])
            emed = np.array([c["restitution"]["median"] for c in rows])
            emin = np.array([c["restitution"]["min"] for c in rows])
            emax = np.array([c["restitution"]["max"] for c in rows])
            dur = np.array([c["duration_over_tc"]["mean"] for c in rows])
            wall = np.array([c["wall_s_per_collision"] for c in rows])
            err_nom = np.abs(e - eps)
            err_med = np.abs(emed - eps)
            err_max = np.maximum(np.abs(emin - eps), np.abs(emax - eps))
            err_fin = np.abs(e - e[-1])
            err_dur = np.abs(dur - 1)
            for i, c in enumerate(rows):
                md.append(f"| {kind} | {eps} | 1/{round(1 / x[i])} | {e[i]:.10f} | {emed[i]:.10f} | "
                          f"{emin[i]:.10f} | {emax[i]:.10f} | {e[i] - eps:+.3e} | {emed[i] - eps:+.3e} | "
                          f"{e[i] - e[-1]:+.3e} | {dur[i] - 1:+.3e} | "
                          f"{wall[i]:.2e} |")
            fit = x <= a.fit_max * (1 + 1e-9)
            fitf = fit & (x > x[-1])
            def local(err):
                return float(np.log2(err[-2] / err[-1])) if err[-1] > 0 and err[-2] > 0 else float("nan")

            orders[(kind, eps)] = dict(
                local_e=local(err_nom), local_max=local(err_max), local_dur=local(err_dur),
                e_vs_eps=slope(x[fit], err_nom[fit]), e_max_vs_eps=slope(x[fit], err_max[fit]),
                e_med_vs_eps=slope(x[fit], err_med[fit]),
                e_vs_finest=slope(x[fitf], err_fin[fitf]), duration=slope(x[fit], err_dur[fit]))
            if kind == "wall":
                continue  # identical to the pair values to 1e-10 (same relative dynamics); in the table
            col = colors[eps]
            ax[0, 0].loglog(x, err_nom, marker + "-", color=col, label=f"|<e_eff> - eps|, eps={eps}")
            ax[0, 0].loglog(x, err_med, "d-.", color=col, alpha=0.8, label=f"|median e_eff - eps|, eps={eps}")
            ax[0, 0].loglog(x, err_max, marker + ":", color=col, alpha=0.6,
                            label=f"max over phases |e_eff - eps|, eps={eps}")
            ax[0, 0].loglog(x, err_dur, "s--", color=col, mfc="none", label=f"|<t_contact>/t_c - 1|, eps={eps}")
            ax[1, 0].loglog(wall, err_nom, marker + "-", color=col, label=f"|<e_eff> - eps|, eps={eps}")
            ax[1, 0].loglog(wall, err_max, marker + ":", color=col, alpha=0.6,
                            label=f"max |e_eff - eps|, eps={eps}")
    md.append("")
    md.append(f"Observed orders (slope of log error vs log dt over dt <= t_c/{round(1 / a.fit_max)}; "
              "in brackets the local order between t_c/200 and t_c/400):")
    md.append("")
    md.append("| kind | eps | <e_eff> vs eps | median e_eff vs eps | max-over-phase e_eff vs eps | <e_eff> vs finest | duration vs t_c |")
    md.append("|---|---|---|---|---|---|---|")
    for (kind, eps), o in orders.items():
        md.append(f"| {kind} | {eps} | {o['e_vs_eps']:.2f} ({o['local_e']:.2f}) | {o['e_med_vs_eps']:.2f} | "
                  f"{o['e_max_vs_eps']:.2f} ({o['local_max']:.2f}) | {o['e_vs_finest']:.2f} | "
                  f"{o['duration']:.2f} ({o['local_dur']:.2f}) |")
    md.append("")

    # (b) rest times
    md += ["## (b) Rest time tau_r (A/d = 2, f = 30 Hz)", "",
           "| eps | N | dt/t_c | members | <tau_r> [s] | std [s] | (<tau>-<tau>_finest)/<tau>_finest | 1-sigma of that | wall/run [s] | cpu/run [s] | steps/run |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    tau_orders = {}
    styles = {1: "o-", 5: "s-", 20: "^-"}
    for eps in eps_list:
        for n in sorted({t["n"] for t in d["tau_r"]}):
            rows = sorted((t for t in d["tau_r"] if t["eps"] == eps and t["n"] == n),
                          key=lambda t: -t["dt_over_tc"])
            if not rows:
                continue
            x = np.array([t["dt_over_tc"] for t in rows])
            mean = np.array([t["tau_r_mean"] for t in rows])
            m = np.array([t["members"] for t in rows], float)
            sem = np.array([t["tau_r_std"] for t in rows]) / np.sqrt(m)
            wall = np.array([t["wall_s"] for t in rows]) / m
            cpu = np.array([t.get("cpu_s", np.nan) for t in rows]) / m
            steps = np.array([t["steps_taken"] for t in rows]) / m
            ref, sref = mean[-1], sem[-1]
            rel = np.abs(mean - ref) / ref
            bar = np.sqrt(sem ** 2 + sref ** 2) / ref
            for i in range(len(rows)):
                md.append(f"| {eps} | {n} | 1/{round(1 / x[i])} | {int(m[i])} | {mean[i]:.6f} | "
                          f"{rows[i]['tau_r_std']:.3g} | {(mean[i] - ref) / ref:+.2e} | "
                          f"{bar[i]:.1e} | {wall[i]:.3g} | {cpu[i]:.3g} | {steps[i]:.3g} |")
            fit = (x <= a.fit_max * (1 + 1e-9)) & (x > x[-1])
            allf = x > x[-1]
            tau_orders[(eps, n)] = (slope(x[fit], rel[fit]), slope(x[allf], rel[allf]))
            col = colors[eps]
            k = slice(0, -1)  # the finest step has zero error by definition
            lab = f"N={n}, eps={eps}"
            if n == 1:
                ax[0, 1].loglog(x[k], rel[k], styles[n], color=col, label=lab)
                ax[1, 1].loglog(wall[k], rel[k], styles[n], color=col, label=lab)
            else:
                ax[0, 1].errorbar(x[k], rel[k], yerr=bar[k], fmt=styles[n], color=col, mfc="none",
                                  capsize=3, label=lab + f" ({int(m[0])} members)")
                ax[1, 1].errorbar(wall[k], rel[k], yerr=bar[k], fmt=styles[n], color=col, mfc="none",
                                  capsize=3, label=lab)
    md.append("")
    md.append(f"Observed order of the tau_r error against the finest step (slope over t_c/200 <= dt <= "
              f"t_c/{round(1 / a.fit_max)}, and over t_c/200 <= dt <= t_c/10 in brackets; for N > 1 the "
              "differences are mostly inside the ensemble error, so the slope means little):")
    md.append("")
    md.append("| eps | N | order |")
    md.append("|---|---|---|")
    for (eps, n), o in tau_orders.items():
        md.append(f"| {eps} | {n} | {o[0]:.2f} ({o[1]:.2f}) |")
    md.append("")

    # reference slopes
    xs = np.array([1 / 400, 1 / 10])
    for p, ls in ((1, "k--"), (2, "k:")):
        ax[0, 0].loglog(xs, 2e-3 * (xs / xs[-1]) ** p, ls, lw=0.8, label=f"slope {p}")
        ax[0, 1].loglog(xs, 3e-3 * (xs / xs[-1]) ** p, ls, lw=0.8, label=f"slope {p}")
    ax[0, 0].set(xlabel="dt / t_c", ylabel="error", title="(a) one collision: restitution and duration")
    ax[0, 1].set(xlabel="dt / t_c", ylabel="|tau_r - tau_r(t_c/400)| / tau_r(t_c/400)",
                 title="(b) rest time against the finest step")
    ax[1, 0].set(xlabel="wall time per collision [s]", ylabel="error",
                 title="(c) restitution error against cost")
    ax[1, 1].set(xlabel="wall time per run [s]", ylabel="relative tau_r error",
                 title="(c) rest-time error against cost")
    for axis in ax.flat:
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=6.5)
    fig.suptitle("tapdecay DEM, velocity-Verlet: error against dt and against wall time "
                 f"(t_c = {d['contact_time']} s)", fontsize=11)
    fig.tight_layout()
    png = os.path.join(a.out, "dt_study.png")
    fig.savefig(png, dpi=72)
    size = os.path.getsize(png)
    md.append(f"Figure: `{png}` ({size / 1024:.0f} kB).")
    if a.copy_figure:
        if size < 200 * 1024:
            os.makedirs(os.path.dirname(a.copy_figure) or ".", exist_ok=True)
            shutil.copyfile(png, a.copy_figure)
            md.append(f"Copied to `{a.copy_figure}`.")
        else:
            print(f"not copied: {png} is {size / 1024:.0f} kB >= 200 kB", file=sys.stderr)
    with open(os.path.join(a.out, "dt_study.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
