#!/usr/bin/python3
"""Errors, tables and the work-precision figure of the continuum solver (bench/bsr_work_precision.cpp).

    build/bench/tapdecay_bsr_work_precision --out build/bench/bsr_wp.json [options]
    /usr/bin/python3 bench/plot_bsr_work_precision.py build/bench/bsr_wp*.json -o bench/results

Several raw JSON files (several invocations of the benchmark) are merged; a run given twice (same
group, kernel, N, nodes, method, rtol, member) keeps the last one. Writes OUT/bsr_work_precision.png
(error against wall time, log-log), OUT/bsr_work_precision.md (tables) and
OUT/bsr_work_precision.json (every run with its errors, without the series).

Definitions (all per kernel and N):
  reference   the `ref` run of the same kernel, N and node count (tightest tolerance), bdf_band if
              there is one, else adams; the other method's ref run gives the reference's own
              uncertainty. The node count is not a convergent parameter of these kernels at the
              reachable resolutions (docs/performance.md), so errors are against the reference of
              the same node count; tau_r against the finest node count is listed beside.
  tau_r error |tau_r - tau_r,ref| / tau_r,ref.
  E error     RMS over the common grid t_k = k * series_dt of |ln E(t_k) - ln E_ref(t_k)| (E floored
              at 1e-6 E0), over two windows starting at 1 ms: "full" up to 0.9 min(tau_r, tau_r,ref),
              and "pred" up to the predictability horizon T_h of that kernel, N and node count.
  T_h         from the `sens` ensembles (tap amplitude changed by k * 1e-9): the first time at which
              max_k |ln E_k - ln E_0| exceeds 1e-3 (the smallest over the ensembles' methods).
  floor       std/mean of tau_r over an ensemble: no setting can be judged on tau_r below it.
"""
import argparse
import json
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

E_FLOOR = 1e-6
T_START = 1e-3
TARGET = 1e-3
METHOD_COLOR = {"bdf_band": "tab:blue", "adams": "tab:red", "bdf_gmres": "tab:green"}
NODE_MARKER = {1: "o", 2: "s", 3: "D", 4: "^", 8: "v"}


def key(r):
    return (r["group"], r["kernel"], r["n"], r["nodes"], r["method"], r["rtol"], r["member"], r["max_time"])


def has_series(r):
    return r.get("status") in ("ok", "not_at_rest") and "e_over_e0" in r


def ln_e(r):
    return np.log(np.maximum(np.asarray(r["e_over_e0"], float), E_FLOOR))


def e_error(a, b, dt, t_end):
    """RMS and max of |ln E_a - ln E_b| on k*dt in [T_START, t_end]."""
    la, lb = ln_e(a), ln_e(b)
    n = min(len(la), len(lb))
    t = np.arange(n) * dt
    m = (t >= T_START) & (t <= t_end)
    if m.sum() < 2:
        return float("nan"), float("nan")
    d = np.abs(la[:n][m] - lb[:n][m])
    return float(np.sqrt(np.mean(d * d))), float(d.max())


def clean(x):
    """JSON has no inf/nan: None."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    return x


def fmt(x, spec=".3g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", nargs="+")
    ap.add_argument("-o", "--out", default="bench/results")
    a = ap.parse_args()

    runs, scenes, meta = {}, [], []
    for path in a.json:
        with open(path) as f:
            d = json.load(f)
        scenes.append(d["scene"])
        ov = d["scene"].get("kernel_overrides") or {}
        label = "".join(f"[{k}={v:g}]" for k, v in sorted(ov.items()))
        meta.append({"file": path, "wall_s": d.get("wall_s"), "threads": d.get("threads"),
                     "other_cores_busy": d.get("other_cores_busy"), "ref_rtol": d.get("ref_rtol")})
        for r in d["runs"]:
            if r["status"] in ("pending", "running"):
                continue
            r["kernel"] = r["kernel"] + label  # kernel overrides make a kernel of their own
            r["max_time"] = d["scene"]["max_time"]
            runs[key(r)] = r
    s0 = scenes[0]
    for s in scenes[1:]:
        for k in ("eps", "amplitude_over_d", "frequency", "contact_time", "atol", "series_dt"):  # not overrides
            if s[k] != s0[k]:
                sys.exit(f"scenes differ in {k}: {s[k]} vs {s0[k]}")
    dt = s0["series_dt"]
    # protocol max_time is CVODE's first tout, so it changes the first step and with it the whole
    # step sequence: runs at other max_time values form the step-sequence ensembles below.
    main_mt = s0["max_time"]
    all_runs = list(runs.values())
    runs = [r for r in all_runs if r["max_time"] == main_mt]

    # --- sensitivity ---------------------------------------------------------------------------
    ens = defaultdict(list)
    for r in runs:
        if r["group"] == "sens" and has_series(r) and r.get("at_rest"):
            ens[(r["kernel"], r["n"], r["nodes"], r["method"], r["rtol"])].append(r)
    sens_rows, horizon, floor = [], {}, {}
    for k, rs in sorted(ens.items()):
        rs.sort(key=lambda r: r["member"])
        tau = np.array([r["tau_r"] for r in rs])
        L = min(len(r["e_over_e0"]) for r in rs)
        lE = np.array([ln_e(r)[:L] for r in rs])
        t = np.arange(L) * dt
        m = (t >= T_START) & (t <= 0.9 * tau.min())
        spread = np.max(np.abs(lE[:, m] - lE[0, m]), axis=0)
        tt = t[m]

        def first_above(th):
            return float(tt[np.argmax(spread > th)]) if spread.size and spread.max() > th else float("inf")

        rms = float(np.sqrt(np.mean((lE[:, m] - lE[:, m].mean(0)) ** 2)))
        row = {"kernel": k[0], "n": k[1], "nodes": k[2], "method": k[3], "rtol": k[4],
               "members": len(rs), "tau_r": tau.tolist(), "tau_mean": float(tau.mean()),
               "tau_std": float(tau.std(ddof=1)) if len(rs) > 1 else float("nan"),
               "horizon_1e-4": first_above(1e-4), "horizon_1e-3": first_above(1e-3),
               "horizon_1e-2": first_above(1e-2), "horizon_1e-1": first_above(1e-1),
               "ln_e_rms_spread": rms, "cpu_s_mean": float(np.mean([r["cpu_s"] for r in rs]))}
        row["tau_rel_std"] = row["tau_std"] / row["tau_mean"]
        sens_rows.append(row)
        kk = (k[0], k[1], k[2])
        horizon[kk] = min(horizon.get(kk, float("inf")), row["horizon_1e-3"])
        floor[kk] = max(floor.get(kk, 0.0), row["tau_rel_std"])

    # --- references ----------------------------------------------------------------------------
    refs = defaultdict(dict)
    for r in runs:
        if r["group"] == "ref" and has_series(r) and r.get("at_rest"):
            refs[(r["kernel"], r["n"], r["nodes"])][r["method"]] = r
    ref_of, ref_rows = {}, []
    for k, by in sorted(refs.items()):
        main_m = "bdf_band" if "bdf_band" in by else sorted(by)[0]
        ref = by[main_m]
        ref_of[k] = ref
        row = {"kernel": k[0], "n": k[1], "nodes": k[2], "method": main_m, "rtol": ref["rtol"],
               "tau_r": ref["tau_r"], "wall_s": ref["wall_s"], "cpu_s": ref["cpu_s"],
               "relaxed_height_over_nd": ref["relaxed_height_over_nd"],
               "e_max_over_e0": ref["e_max"] / ref["e0"], "steps": ref["tap_stats"]["steps"]}
        for m, other in by.items():
            if m == main_m:
                continue
            t_end = 0.9 * min(ref["tau_r"], other["tau_r"])
            row["other_method"] = m
            row["other_tau_r"] = other["tau_r"]
            row["other_tau_rel_diff"] = abs(other["tau_r"] - ref["tau_r"]) / ref["tau_r"]
            row["other_e_rms_full"] = e_error(other, ref, dt, t_end)[0]
            h = horizon.get(k, float("nan"))
            row["other_e_rms_pred"] = e_error(other, ref, dt, min(t_end, h))[0] if math.isfinite(h) else float("nan")
            row["other_cpu_s"] = other["cpu_s"]
        ref_rows.append(row)
    finest = {}
    for (kern, n, nodes) in ref_of:
        if nodes > finest.get((kern, n), 0):
            finest[(kern, n)] = nodes

    # --- matrix --------------------------------------------------------------------------------
    mat = []
    for r in runs:
        if r["group"] != "matrix":
            continue
        k = (r["kernel"], r["n"], r["nodes"])
        row = {x: r.get(x) for x in ("kernel", "n", "nodes", "method", "rtol", "status", "message",
                                     "wall_s", "cpu_s", "tau_r", "relaxed_height_over_nd",
                                     "relax_steps", "tap_stats", "samples")}
        if r.get("e0"):
            row["e_max_over_e0"] = r["e_max"] / r["e0"]
        ref = ref_of.get(k)
        h = horizon.get(k, float("nan"))
        row["horizon"] = h
        row["tau_floor"] = floor.get(k, float("nan"))
        if ref is not None and has_series(r) and r.get("at_rest"):
            row["tau_err"] = abs(r["tau_r"] - ref["tau_r"]) / ref["tau_r"]
            t_end = 0.9 * min(ref["tau_r"], r["tau_r"])
            row["e_rms_full"], row["e_max_full"] = e_error(r, ref, dt, t_end)
            if math.isfinite(h):
                row["e_rms_pred"], row["e_max_pred"] = e_error(r, ref, dt, min(t_end, h))
        fk = (r["kernel"], r["n"], finest.get((r["kernel"], r["n"]), 0))
        if fk in ref_of and r.get("at_rest"):
            row["tau_err_vs_finest"] = abs(r["tau_r"] - ref_of[fk]["tau_r"]) / ref_of[fk]["tau_r"]
            row["finest_nodes"] = fk[2]
        mat.append(row)
    mat.sort(key=lambda x: (x["kernel"], x["n"], x["method"], x["nodes"], -x["rtol"]))

    # E(t) is judged over t < T_h where the ensembles diverge, else over the whole run.
    for x in mat:
        h = x.get("horizon")
        x["e_judged"] = x.get("e_rms_pred") if h is not None and math.isfinite(h) else x.get("e_rms_full")
    # --- step-sequence ensembles (same setting, other max_time) ------------------------------------
    step_rows = []
    groups = defaultdict(list)
    for r in all_runs:
        if r["group"] in ("matrix", "ref") and has_series(r) and r.get("at_rest"):
            groups[(r["kernel"], r["n"], r["nodes"], r["method"], r["rtol"], r["group"])].append(r)
    for k, rs in sorted(groups.items()):
        if len({r["max_time"] for r in rs}) < 2:
            continue
        k3 = (k[0], k[1], k[2])
        ref = ref_of.get(k3)
        if ref is None:
            continue
        rs.sort(key=lambda r: r["max_time"])
        h = horizon.get(k3, float("nan"))
        tau_err, e_err = [], []
        for r in rs:
            tau_err.append(abs(r["tau_r"] - ref["tau_r"]) / ref["tau_r"])
            t_end = 0.9 * min(ref["tau_r"], r["tau_r"])
            e_err.append(e_error(r, ref, dt, min(t_end, h) if math.isfinite(h) else t_end)[0])
        step_rows.append({"kernel": k[0], "n": k[1], "nodes": k[2], "method": k[3], "rtol": k[4], "group": k[5],
                          "max_time": [r["max_time"] for r in rs], "tau_r": [r["tau_r"] for r in rs],
                          "tau_err": tau_err, "tau_err_max": max(tau_err), "e_err": e_err,
                          "e_err_max": max(e_err), "wall_s": [r["wall_s"] for r in rs],
                          "window": "t < T_h" if math.isfinite(h) else "whole run"})

    ens_of = {(r["kernel"], r["n"], r["nodes"], r["method"], r["rtol"]): r for r in step_rows if r["group"] == "matrix"}
    for x in mat:
        e = ens_of.get((x["kernel"], x["n"], x["nodes"], x["method"], x["rtol"]))
        if e is not None:
            x["step_ensemble"] = len(e["max_time"])
            x["tau_err_worst"] = max(e["tau_err_max"], x.get("tau_err") or 0.0)
            x["e_err_worst"] = max(e["e_err_max"], x.get("e_judged") or 0.0)

    # --- the fastest settings that reach TARGET ------------------------------------------------
    def chain_ok(row, metric):
        """row passes, and so does every tighter tolerance of its chain that ran."""
        tighter = [x for x in mat if x["kernel"] == row["kernel"] and x["n"] == row["n"]
                   and x["nodes"] == row["nodes"] and x["method"] == row["method"]
                   and x["rtol"] < row["rtol"] and x.get(metric) is not None]
        return all(x[metric] <= TARGET for x in tighter)

    named = []
    for kern in sorted({x["kernel"] for x in mat}):
        for n in sorted({x["n"] for x in mat}):
            for nodes in sorted({x["nodes"] for x in mat if x["kernel"] == kern and x["n"] == n}):
                k3 = (kern, n, nodes)
                for metric, label in (("tau_err", "tau_r"), ("e_rms_pred", "E(t), t < T_h"),
                                      ("e_rms_full", "E(t), whole run")):
                    rows = [x for x in mat if x["kernel"] == kern and x["n"] == n and x["nodes"] == nodes]
                    if k3 not in ref_of:
                        why = "no reference"
                    elif metric == "tau_err" and not floor.get(k3, 0) <= TARGET:
                        why = ("chaos floor unmeasured" if k3 not in floor
                               else f"chaos floor {floor[k3]:.1e} > 1e-3")
                    elif metric == "e_rms_pred" and not math.isfinite(horizon.get(k3, float("nan"))):
                        why = "T_h unmeasured" if k3 not in horizon else "no divergence: see whole run"
                    else:
                        why = ""
                    worst = {"tau_err": "tau_err_worst", "e_rms_pred": "e_err_worst",
                             "e_rms_full": "e_err_worst"}[metric]

                    def uses_worst(x):  # the ensemble's E error is over the judged window only
                        return worst in x and (metric == "tau_err" or (metric == "e_rms_pred") == math.isfinite(
                            horizon.get(k3, float("nan"))))

                    def err(x):  # the worst over the step-sequence ensemble where there is one
                        return x[worst] if uses_worst(x) else x.get(metric)

                    cand = [] if why else [x for x in rows if err(x) is not None
                                           and math.isfinite(err(x)) and err(x) <= TARGET]
                    strict = [x for x in cand if chain_ok(x, metric)]
                    for variant, c in (("any", cand), ("and all tighter", strict)):
                        best = min(c, key=lambda x: x["wall_s"]) if c else None
                        st = None
                        if best is not None:
                            st = {y: best[y] for y in ("method", "nodes", "rtol", "wall_s", "cpu_s", "tau_r")}
                            st["error"] = err(best)
                            st["step_ensemble"] = best.get("step_ensemble", 1) if uses_worst(best) else 1
                        named.append({"kernel": kern, "n": n, "nodes": nodes, "metric": label,
                                      "variant": variant, "why_none": why or ("none reaches it" if not c else ""),
                                      "setting": st})

    # --- figure ---------------------------------------------------------------------------------
    kernels = sorted({x["kernel"] for x in mat}, key=lambda k: (not k.startswith("pure_bsr"), k))
    ns = sorted({x["n"] for x in mat})
    fig, axes = plt.subplots(len(kernels), 2 * len(ns), figsize=(4.4 * 2 * len(ns), 3.6 * len(kernels)),
                             squeeze=False)
    for i, kern in enumerate(kernels):
        for j, n in enumerate(ns):
            for c, (metric, title) in enumerate((("tau_err", "tau_r"), ("e_judged", "ln E(t)"))):
                ax = axes[i][2 * j + c]
                for meth in ("bdf_band", "adams", "bdf_gmres"):
                    for nodes in sorted({x["nodes"] for x in mat}):
                        pts = [x for x in mat if x["kernel"] == kern and x["n"] == n and x["method"] == meth
                               and x["nodes"] == nodes and x.get(metric) is not None and x[metric] > 0
                               and math.isfinite(x[metric])]
                        if not pts:
                            continue
                        pts.sort(key=lambda x: -x["rtol"])
                        ax.plot([x["wall_s"] for x in pts], [x[metric] for x in pts], "-",
                                marker=NODE_MARKER.get(nodes, "x"), color=METHOD_COLOR[meth], ms=4, lw=1,
                                label=f"{meth}, {nodes}/particle")
                        for x in pts:
                            ax.annotate(f"{-math.log10(x['rtol']):.0f}", (x["wall_s"], x[metric]),
                                        fontsize=5, alpha=0.7, xytext=(2, 2), textcoords="offset points")
                ax.axhline(TARGET, color="k", ls=":", lw=0.8)
                notes = []
                for nd in (1, 2, 4, 8):
                    k3 = (kern, n, nd)
                    if metric == "tau_err" and k3 in floor:
                        ax.axhline(floor[k3], color="0.5", ls="--", lw=0.8)
                        notes.append(f"{nd}/p: {floor[k3]:.1e}")
                    if metric == "e_judged" and k3 in horizon:
                        h = horizon[k3]
                        notes.append(f"{nd}/p: " + (f"t < {h * 1e3:.0f} ms" if math.isfinite(h) else "whole run"))
                if notes:
                    ax.text(0.02, 0.02, ("chaos floor (dashed) " if metric == "tau_err" else "window ")
                            + "; ".join(notes), transform=ax.transAxes, fontsize=6)
                ax.set_xscale("log")
                ax.set_yscale("log")
                ax.set_title(f"{kern}, N = {n}: error of {title}", fontsize=8)
                ax.set_xlabel("wall time per run [s]", fontsize=7)
                ax.set_ylabel("|tau_r - tau_ref| / tau_ref" if metric == "tau_err" else "RMS |ln E - ln E_ref|",
                              fontsize=7)
                ax.tick_params(labelsize=6)
                ax.grid(True, which="both", alpha=0.25)
                if ax.lines and any(not l.get_label().startswith("_") for l in ax.lines):
                    ax.legend(fontsize=5, loc="upper right")
    fig.suptitle(f"Continuum (BSR) solver, Lagrangian nodes + CVODE: eps = {s0['eps']}, A/d = "
                 f"{s0['amplitude_over_d']}, f = {s0['frequency']} Hz, t_c = {s0['contact_time']} s. "
                 f"Point labels: -log10(rtol); dotted: 1e-3", fontsize=9)
    fig.tight_layout()
    os.makedirs(a.out, exist_ok=True)
    png = os.path.join(a.out, "bsr_work_precision.png")
    fig.savefig(png, dpi=100)

    # --- markdown ------------------------------------------------------------------------------
    md = ["# Continuum (BSR) solver: work against precision (bench/bsr_work_precision.cpp)", "",
          f"Scene: eps = eps_w = {s0['eps']}, A/d = {s0['amplitude_over_d']}, f = {s0['frequency']} Hz, "
          f"t_c = {s0['contact_time']} s, steel d = {s0['diameter']} m; CVODE atol = {s0['atol']}; E(t) on a "
          f"grid of {dt} s (every CVODE step sampled, interpolated between steps). Sources: "
          + ", ".join(f"`{m['file']}` ({fmt(m['wall_s'], '.0f')} s on {m['threads']} threads, others "
                      f"{fmt(m['other_cores_busy'], '.2f')} cores busy)" for m in meta) + ".", "",
          "## Sensitivity: tap amplitude changed by k x 1e-9 relative", "",
          "| kernel | N | nodes/particle | method | rtol | members | tau_r mean [s] | std/mean | T_h(1e-4) [s] | T_h(1e-3) [s] | T_h(1e-2) [s] | RMS spread ln E | CPU/run [s] |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sens_rows:
        md.append(f"| {r['kernel']} | {r['n']} | {r['nodes']} | {r['method']} | {r['rtol']:.0e} | {r['members']} | "
                  f"{r['tau_mean']:.6g} | {fmt(r['tau_rel_std'], '.2e')} | {fmt(r['horizon_1e-4'], '.4f')} | "
                  f"{fmt(r['horizon_1e-3'], '.4f')} | {fmt(r['horizon_1e-2'], '.4f')} | {fmt(r['ln_e_rms_spread'], '.2e')} | "
                  f"{r['cpu_s_mean']:.2f} |")
    md += ["", "T_h(x): first time (after 1 ms) at which some member's ln E differs from member 0's by more "
           "than x. RMS spread: over members and the grid up to 0.9 min tau_r.", "",
           "## References", "",
           "| kernel | N | nodes | method | rtol | tau_r [s] | H/(N d) | E_max/E0 | steps | CPU [s] | other method | its tau_r | rel. diff | E err (full) | E err (t < T_h) | its CPU [s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in ref_rows:
        md.append(f"| {r['kernel']} | {r['n']} | {r['nodes']} | {r['method']} | {r['rtol']:.0e} | {r['tau_r']:.7g} | "
                  f"{r['relaxed_height_over_nd']:.4f} | {r['e_max_over_e0']:.3f} | {r['steps']} | {r['cpu_s']:.2f} | "
                  f"{r.get('other_method', '-')} | {fmt(r.get('other_tau_r'), '.7g')} | {fmt(r.get('other_tau_rel_diff'), '.2e')} | "
                  f"{fmt(r.get('other_e_rms_full'), '.2e')} | {fmt(r.get('other_e_rms_pred'), '.2e')} | {fmt(r.get('other_cpu_s'), '.2f')} |")
    md += ["", "## Matrix", "",
           "Errors against the reference of the same kernel, N and node count. `E err` columns: RMS of "
           "|ln E - ln E_ref| over 1 ms .. 0.9 min(tau_r) (full) and over 1 ms .. T_h (pred). Counters: "
           "CVODE's, of the tap (after the relaxation).", ""]
    for kern in kernels:
        for n in ns:
            rows = [x for x in mat if x["kernel"] == kern and x["n"] == n]
            if not rows:
                continue
            md += [f"### {kern}, N = {n}", "",
                   "| method | nodes | rtol | status | tau_r [s] | tau_r err | vs finest | E err full | E err pred | wall [s] | CPU [s] | steps | rhs | Jac | NLI | LI | ETF | relax steps | H/(N d) |",
                   "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
            for x in rows:
                st = x.get("tap_stats") or {}
                msg = "" if x["status"] in ("ok",) else f" ({x['message'][:90]})" if x.get("message") else ""
                md.append(f"| {x['method']} | {x['nodes']} | {x['rtol']:.0e} | {x['status']}{msg} | {fmt(x.get('tau_r'), '.7g')} | "
                          f"{fmt(x.get('tau_err'), '.2e')} | {fmt(x.get('tau_err_vs_finest'), '.2e')} | "
                          f"{fmt(x.get('e_rms_full'), '.2e')} | {fmt(x.get('e_rms_pred'), '.2e')} | {fmt(x['wall_s'], '.3f')} | "
                          f"{fmt(x['cpu_s'], '.3f')} | {st.get('steps', '-')} | {st.get('rhs_evals', '-')} | {st.get('jac_evals', '-')} | "
                          f"{st.get('nonlinear_iters', '-')} | {st.get('linear_iters', '-')} | {st.get('error_test_fails', '-')} | "
                          f"{x.get('relax_steps', '-')} | {fmt(x.get('relaxed_height_over_nd'), '.4f')} |")
            md.append("")
    md += ["## Step-sequence ensembles", "",
           f"The same setting with protocol max_time = {sorted({r['max_time'] for r in all_runs})} s: CVODE's "
           "first step depends on its first tout (here max_time), so the whole step sequence changes. The "
           "spread is a sample of the integration error at that tolerance; a single run's error "
           "(the matrix) can be luckily small. Errors against the reference of the main max_time "
           f"({main_mt} s).", "",
           "| kernel | N | nodes | method | rtol | group | tau_r per max_time [s] | max tau_r err | max E err | E window |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in step_rows:
        md.append(f"| {r['kernel']} | {r['n']} | {r['nodes']} | {r['method']} | {r['rtol']:.0e} | {r['group']} | "
                  + ", ".join(f"{t:.6g}" for t in r["tau_r"]) + f" | {r['tau_err_max']:.2e} | {r['e_err_max']:.2e} | {r['window']} |")
    md.append("")
    md += ["## Fastest setting reaching 1e-3", "",
           "tau_r only where the chaos floor of that node count is below 1e-3; E(t) over t < T_h where "
           "the ensembles diverge, else over the whole run. Where a step-sequence ensemble exists the "
           "error is its worst member's (\"worst of k\"). `and all tighter`: every tighter tolerance of "
           "the same method and node count that ran also reaches it. Wall times are those of the matrix "
           "run (2 threads, shared machine).", "",
           "| kernel | N | nodes | error of | variant | method | rtol | wall [s] | CPU [s] | tau_r [s] | error |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in named:
        s = r["setting"]
        if s is None:
            if r["variant"] == "any":
                md.append(f"| {r['kernel']} | {r['n']} | {r['nodes']} | {r['metric']} | | none: {r['why_none']} | | | | | |")
        else:
            ens = f" (worst of {s['step_ensemble']})" if s["step_ensemble"] > 1 else ""
            md.append(f"| {r['kernel']} | {r['n']} | {r['nodes']} | {r['metric']} | {r['variant']} | {s['method']} | "
                      f"{s['rtol']:.0e} | {s['wall_s']:.3f} | {s['cpu_s']:.3f} | {s['tau_r']:.7g} | {s['error']:.2e}{ens} |")
    md.append("")
    with open(os.path.join(a.out, "bsr_work_precision.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(a.out, "bsr_work_precision.json"), "w") as f:
        json.dump(clean({"scene": s0, "sources": meta, "target": TARGET, "sensitivity": sens_rows,
                         "references": ref_rows, "matrix": mat, "fastest": named,
                         "step_sequence_ensembles": step_rows,
                         "horizon_1e-3": {f"{k[0]}/N={k[1]}/nodes={k[2]}": v for k, v in horizon.items()}}),
                  f, indent=1, allow_nan=False)
    print(f"wrote {png}, bsr_work_precision.md, bsr_work_precision.json in {a.out}")


if __name__ == "__main__":
    main()
