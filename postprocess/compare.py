#!/usr/bin/python3
"""tapdecay compare -- the DEM against the continuum (BSR) on the same scene.

Subcommands (docs/bridge.md, "Comparing the engines"):

    compare.py runs DEM.h5 BSR.h5 [-o OUTDIR]
        E(t)/E0 on log axes and the decay rate -d ln E/dt of both on one figure, and a table of
        the differences: tau_r, E_max/E0, launch speed, relative L2 of ln E over the common window.
    compare.py case CASE.toml [-o OUTDIR] [--set KEY=VALUE ...] [--tapdecay BIN]
        runs the case with scene.engine = dem and = bsr (output.trajectories and [coarse_grain] on,
        so the space-time plot is drawn too), then does what `runs` does.
    compare.py sweeps DEM/results.h5 BSR/results.h5 [-o OUTDIR]
        tau_r(N) of both sweeps with the fitted Eq. 5 (alpha, beta, gamma per data set) side by side.
    compare.py spacetime DEM.h5 BSR.h5 [-o PNG] [--tmax T]
        rho(z, t) from the DEM run's /coarse_grain and from the BSR run's /profiles side by side.

The metrics (module functions, tested in tests/postprocess/test_compare.py):

* ln E is ln(max(E/E0, threshold)): energies below the rest threshold count as at the threshold
  (the noise of a bed at rest and the exact 0 of the first sample carry no information). A run that
  came to rest is held at the threshold after its last sample.
* the decay rate is -d ln E/dt by a centred difference of that clipped ln E, resampled on a uniform
  grid, over a window `rate_window` (default: 1/50 of the longer tau_r); E is constant in free
  flight and drops at impacts, so the rate of a single sample interval is a comb of spikes.
* the common window is [t_tap, T], t_tap = 1/(2 f) the end of the tap, T = the larger tau_r of the two (or the shorter series' end if a run
  did not come to rest); rel_L2 = ||lnE_b - lnE_a|| / ||lnE_a|| on a uniform grid of that window
  (a the reference: the DEM).
"""

import argparse
import csv
import math
import os
import subprocess
import sys

import numpy as np

import tdio
import tdtheory

N_GRID = 4000


# --------------------------------------------------------------------------- loading

def load_energy(path):
    """The energy series and summary of a run file (either engine)."""
    run = tdio.read_run(path, summary=("e0", "threshold", "tau_r", "e_max", "v_peak",
                                       "launch_velocity", "n_particles"))
    s = run["summary"]
    return {
        "path": path,
        "engine": tdio.to_str(s.get("engine", "dem")),
        "t": np.asarray(run["series"]["time"], dtype=float),
        "E": np.asarray(run["series"]["energy"], dtype=float),
        "e0": float(s["e0"]),
        "threshold": float(s["threshold"]),
        "tau_r": float(s["tau_r"]),
        "at_rest": tdio.to_str(s.get("status", "")) == "at_rest",
        "summary": s,
    }


# --------------------------------------------------------------------------- metrics

def clipped_ln_energy(E, e0, threshold):
    """ln(max(E/E0, threshold)), elementwise."""
    rel = np.asarray(E, dtype=float) / float(e0)
    return np.log(np.maximum(rel, float(threshold)))


def sample_ln_energy(t, E, e0, threshold, grid, at_rest=True):
    """Clipped ln(E/E0) of a series linearly interpolated at ``grid``; after the series' end the
    value is ln(threshold) for a run at rest and NaN otherwise (before its start: NaN)."""
    ln = clipped_ln_energy(E, e0, threshold)
    out = np.interp(grid, t, ln)
    out[grid < t[0]] = np.nan
    after = grid > t[-1]
    out[after] = math.log(threshold) if at_rest else np.nan
    return out


def decay_rate(t, E, e0, threshold, window, n=N_GRID, t_end=None):
    """-d ln E/dt: centred difference of the clipped ln(E/E0) over ``window`` seconds.

    Returns (times, rate) on a uniform grid of ``n`` points over [t[0] + window/2, t_end -
    window/2] (t_end: the series' end by default)."""
    t = np.asarray(t, dtype=float)
    t_end = t[-1] if t_end is None else float(t_end)
    h = float(window)
    if not (h > 0) or t_end - t[0] <= h:
        return np.array([]), np.array([])
    grid = np.linspace(t[0] + h / 2, t_end - h / 2, n)
    ln = clipped_ln_energy(E, e0, threshold)
    hi = np.interp(grid + h / 2, t, ln)
    lo = np.interp(grid - h / 2, t, ln)
    return grid, -(hi - lo) / h


def tap_end(run):
    """End of the half-sine tap, 1/(2 f) (0 if the summary lacks the frequency)."""
    f = float(run["summary"].get("frequency", float("nan")))
    return 0.5 / f if math.isfinite(f) and f > 0 else 0.0


def common_window(a, b):
    """[t0, T] of the comparison: from the end of the tap (E only decays after it) to the larger tau_r of the two runs (a run
    not at rest caps T at its own end)."""
    t0 = max(a["t"][0], b["t"][0], tap_end(a), tap_end(b))
    taus = [x["tau_r"] for x in (a, b) if x["at_rest"] and math.isfinite(x["tau_r"])]
    T = max(taus) if taus else min(a["t"][-1], b["t"][-1])
    for x in (a, b):
        if not x["at_rest"]:
            T = min(T, x["t"][-1])
    return t0, T


def rel_l2_ln_energy(a, b, window=None, n=N_GRID):
    """||lnE_b - lnE_a||_2 / ||lnE_a||_2 over the common window (a: the reference)."""
    t0, T = window if window is not None else common_window(a, b)
    if not T > t0:
        return float("nan")
    grid = np.linspace(t0, T, n)
    la = sample_ln_energy(a["t"], a["E"], a["e0"], a["threshold"], grid, a["at_rest"])
    lb = sample_ln_energy(b["t"], b["E"], b["e0"], b["threshold"], grid, b["at_rest"])
    ok = np.isfinite(la) & np.isfinite(lb)
    if not ok.any():
        return float("nan")
    den = math.sqrt(float(np.mean(la[ok] ** 2)))
    if den == 0:
        return float("nan")
    return math.sqrt(float(np.mean((lb[ok] - la[ok]) ** 2))) / den


def difference_table(a, b):
    """Rows (quantity, value_a, value_b, b - a, (b - a)/a) of the comparison table."""
    rows = []
    for key, label in (("tau_r", "tau_r (s)"), ("e_max_over_e0", "E_max/E0"),
                       ("launch_velocity", "launch speed (m/s)"),
                       ("launch_over_v_peak", "launch speed / v_peak")):
        vals = []
        for x in (a, b):
            s = x["summary"]
            if key == "e_max_over_e0":
                vals.append(float(s["e_max"]) / float(s["e0"]))
            elif key == "launch_over_v_peak":
                vals.append(float(s["launch_velocity"]) / float(s["v_peak"]))
            else:
                vals.append(float(s[key]))
        va, vb = vals
        rel = (vb - va) / va if va != 0 and math.isfinite(va) else float("nan")
        rows.append((label, va, vb, vb - va, rel))
    t0, T = common_window(a, b)
    l2 = rel_l2_ln_energy(a, b, (t0, T))
    rows.append((f"rel. L2 of ln E on [{t0:.3g}, {T:.4g}] s", float("nan"), float("nan"), l2,
                 float("nan")))
    return rows


def fmt(x, sig=4):
    return f"{x:.{sig}g}" if isinstance(x, float) and math.isfinite(x) else (
        "" if isinstance(x, float) else str(x))


def table_markdown(rows, name_a="DEM", name_b="BSR"):
    out = [f"| quantity | {name_a} | {name_b} | {name_b} - {name_a} | relative |",
           "|---|---|---|---|---|"]
    for label, va, vb, d, rel in rows:
        out.append(f"| {label} | {fmt(va)} | {fmt(vb)} | {fmt(d)} | {fmt(rel, 3)} |")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- figures

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_runs(runs, labels, png, rate_window=None):
    """E/E0 (log) and -d ln E/dt of several runs, one figure with two panels."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    taus = [r["tau_r"] for r in runs if math.isfinite(r["tau_r"])]
    tmax = max(taus) * 1.15 if taus else max(r["t"][-1] for r in runs)
    h = rate_window or tmax / 50.0
    for r, lab in zip(runs, labels):
        rel = np.maximum(r["E"] / r["e0"], r["threshold"] * 0.1)
        ax1.semilogy(r["t"], rel, lw=0.8, label=f"{lab} (tau_r = {fmt(r['tau_r'])} s)")
        after = r["t"] >= tap_end(r)
        tg, rate = decay_rate(r["t"][after], r["E"][after], r["e0"], r["threshold"], h,
                              t_end=min(r["t"][-1], tmax))
        ax2.plot(tg, rate, lw=1.0, label=lab)
    ax1.axhline(runs[0]["threshold"], color="k", ls=":", lw=0.8, label="rest threshold")
    ax1.set_ylabel("E / E0")
    ax1.set_xlim(0, tmax)
    ax1.legend(fontsize=8)
    ax2.set_ylabel(f"-d ln E/dt (1/s), window {h:.3g} s")
    ax2.set_xlabel("t (s)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def eq5(n, alpha, beta, gamma):
    """Eq. 5, from tapdecay's theory."""
    return tdtheory.rest_time_model(n, alpha, beta, gamma)


def plot_sweeps(results, labels, png):
    """tau_r(N) per data set of each sweep with its Eq. 5 fit; one panel per sweep."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(5.5 * len(results), 4.5), squeeze=False)
    for ax, res, lab in zip(axes[0], results, labels):
        pts = res["points"]
        fits = {int(r["set"]): r for r in tdio.fit_rows(res)}
        sets = np.asarray(pts["set"], dtype=int)
        for sid in np.unique(sets):
            sel = sets == sid
            n = np.asarray(pts["n_particles"], dtype=float)[sel]
            tau = np.asarray(pts["tau_r_mean"], dtype=float)[sel]
            err = np.asarray(pts["tau_r_std"], dtype=float)[sel]
            row = fits.get(int(sid), {})
            name = tdio.to_str(row.get("label", f"set {sid}"))
            line = ax.errorbar(n, tau, yerr=err, fmt="o", ms=3, capsize=2)
            if row and tdio.usable_beta(row):
                nn = np.linspace(n.min(), n.max(), 200)
                ax.plot(nn, eq5(nn, row["alpha"], row["beta"], row["gamma"]),
                        color=line[0].get_color(), lw=1,
                        label=f"{name}: beta = {row['beta']:.3f}")
            else:
                line[0].set_label(f"{name}: no fit")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("N")
        ax.set_ylabel("tau_r (s)")
        ax.set_title(lab)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def sweep_fit_table(results, labels):
    """Markdown: alpha, beta, gamma of every data set of every sweep."""
    out = ["| sweep | data set | points | alpha (s) | beta | gamma (s) | chi2_red |",
           "|---|---|---|---|---|---|---|"]
    for res, lab in zip(results, labels):
        for r in tdio.fit_rows(res):
            pm = lambda k: (f"{float(r[k]):.4g} +- {float(r[k + '_err']):.2g}"
                            if math.isfinite(float(r[k])) else "nan")
            out.append(f"| {lab} | {tdio.to_str(r['label'])} | {r['n_points']} | {pm('alpha')} | "
                       f"{pm('beta')} | {pm('gamma')} | {float(r['reduced_chi2']):.3g} |")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- space-time

def read_cg_density(path):
    """(t, z_edges, rho[n_t, n_z]) of a DEM run's /coarse_grain."""
    with tdio.open_h5(path) as f:
        if "coarse_grain" not in f:
            raise tdio.TdioError(f"{path}: no /coarse_grain (run the DEM with [coarse_grain] "
                                 "enabled = true, or `tapdecay cg`)")
        g = f["coarse_grain"]
        return g["time"][()], g["z_edges"][()], g["density"][()]


def lagrangian_density(z_nodes, node_mass, edges):
    """Cell averages of the density of a Lagrangian column on ``edges``: the cumulative mass
    M(z) is linear between nodes, node k standing for the mass (k + 1/2) m_node below it."""
    z_nodes = np.asarray(z_nodes, dtype=float)
    m = np.asarray(node_mass, dtype=float)
    cum = np.cumsum(m) - 0.5 * m
    M = np.interp(edges, z_nodes, cum, left=0.0, right=float(m.sum()))
    # the half node masses at both ends sit within the outer nodes' half spacing
    lo = z_nodes[0] - (z_nodes[1] - z_nodes[0]) / 2 if len(z_nodes) > 1 else z_nodes[0]
    hi = z_nodes[-1] + (z_nodes[-1] - z_nodes[-2]) / 2 if len(z_nodes) > 1 else z_nodes[-1]
    M = np.where(edges <= z_nodes[0],
                 np.clip((edges - lo) / max(z_nodes[0] - lo, 1e-300), 0, 1) * cum[0], M)
    M = np.where(edges >= z_nodes[-1],
                 cum[-1] + np.clip((edges - z_nodes[-1]) / max(hi - z_nodes[-1], 1e-300), 0, 1)
                 * 0.5 * m[-1], M)
    return np.diff(M) / np.diff(edges)


def read_bsr_density(path, edges):
    """(t, rho[n_t, n_z]) of a BSR run's /profiles on the cells ``edges``."""
    with tdio.open_h5(path) as f:
        if "profiles" not in f:
            raise tdio.TdioError(f"{path}: no /profiles (run the BSR with output.trajectories = "
                                 "true)")
        g = f["profiles"]
        t = g["time"][()]
        if "z" in g:
            z = g["z"][()]
            m = g["node_mass"][()]
            rho = np.array([lagrangian_density(z[k], m, edges) for k in range(len(t))])
        else:
            centres = g["cell_centre"][()]
            r = g["rho"][()]
            # The Eulerian grid moves (docs/bsr.md): lab heights are centre + grid_position.
            base = g["grid_position"][()] if "grid_position" in g else np.zeros(len(t))
            mid = 0.5 * (edges[1:] + edges[:-1])
            rho = np.array([np.interp(mid, centres + base[k], r[k], left=0, right=0)
                            for k in range(len(t))])
    return t, rho


def bsr_top(path):
    """Highest point the BSR column reaches (Lagrangian: top node plus half a node spacing;
    Eulerian: top of the highest cell with mass); NaN without /profiles."""
    with tdio.open_h5(path) as f:
        if "profiles" not in f:
            return float("nan")
        g = f["profiles"]
        if "z" in g:
            z = g["z"][()]
            gap = np.max(z[:, -1] - z[:, -2]) if z.shape[1] > 1 else 0.0
            return float(np.max(z[:, -1]) + 0.5 * gap)
        c = g["cell_centre"][()]
        base = g["grid_position"][()] if "grid_position" in g else np.zeros(1)
        has = np.any(g["rho"][()] > 0, axis=0)
        h = c[1] - c[0] if c.size > 1 else 0.0
        return (float(c[has].max() + 0.5 * h + base.max()) if has.any() else float("nan"))


def extend_edges(edges, rho, top):
    """Cells of the same width continued up to ``top`` (rho padded with zeros)."""
    if not math.isfinite(top) or top <= edges[-1]:
        return edges, rho
    h = edges[-1] - edges[-2]
    extra = int(math.ceil((top - edges[-1]) / h))
    edges = np.concatenate([edges, edges[-1] + h * np.arange(1, extra + 1)])
    rho = np.concatenate([rho, np.zeros((rho.shape[0], extra))], axis=1)
    return edges, rho


def plot_spacetime(dem_path, bsr_path, png, tmax=None):
    plt = _plt()
    t1, edges, rho1 = read_cg_density(dem_path)
    edges, rho1 = extend_edges(edges, rho1, bsr_top(bsr_path))
    top = edges[-1]
    t2, rho2 = read_bsr_density(bsr_path, edges)
    tmax = tmax or max(t1[-1], t2[-1])
    vmax = max(np.percentile(rho1, 99.5), np.percentile(rho2, 99.5), 1e-30)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True, sharey=True)
    for ax, t, rho, lab in ((axes[0], t1, rho1, f"DEM, CG ({os.path.basename(dem_path)})"),
                            (axes[1], t2, rho2, f"BSR ({os.path.basename(bsr_path)})")):
        sel = t <= tmax
        im = ax.pcolormesh(t[sel], 0.5 * (edges[1:] + edges[:-1]), rho[sel].T, shading="auto",
                           vmin=0, vmax=vmax, cmap="viridis")
        ax.set_title(lab, fontsize=9)
        ax.set_xlabel("t (s)")
    axes[0].set_ylabel("z (m)")
    axes[0].set_ylim(edges[0], top)
    axes[0].set_xlim(0, tmax)
    fig.colorbar(im, ax=axes, label="rho (kg/m)")
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return {"dem_snapshots": len(t1), "bsr_snapshots": len(t2)}


# --------------------------------------------------------------------------- commands

def cmd_runs(dem_path, bsr_path, out, rate_window=None, stem="compare"):
    a, b = load_energy(dem_path), load_energy(bsr_path)
    os.makedirs(out, exist_ok=True)
    png = os.path.join(out, f"{stem}_energy.png")
    plot_runs([a, b], [f"{a['engine']}: {os.path.basename(dem_path)}",
                       f"{b['engine']}: {os.path.basename(bsr_path)}"], png, rate_window)
    rows = difference_table(a, b)
    md = os.path.join(out, f"{stem}_table.md")
    with open(md, "w") as fh:
        fh.write(f"Reference (a): `{dem_path}`; compared (b): `{bsr_path}`\n\n")
        fh.write(table_markdown(rows, a["engine"], b["engine"]))
    with open(os.path.join(out, f"{stem}_table.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["quantity", "a", "b", "b_minus_a", "relative"])
        w.writerows(rows)
    sys.stdout.write(table_markdown(rows, a["engine"], b["engine"]))
    sys.stdout.write(f"wrote {png}, {md}\n")
    return rows


find_tapdecay = tdtheory.find_tapdecay


def run_case(tapdecay, case, directory, name, sets):
    """`tapdecay run CASE --set ...` into directory/name.h5; returns the path."""
    cmd = [tapdecay, "run", case, "--set", f"output.directory={directory}",
           "--set", f"output.name={name}"]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    path = os.path.join(directory, f"{name}.h5")
    if proc.returncode != 0 or not os.path.exists(path):
        raise tdio.TdioError(f"{' '.join(cmd)} failed ({proc.returncode}): "
                             f"{proc.stderr.strip()[-500:]}")
    return path


def cmd_case(case, out, sets, tapdecay=None, tmax=None):
    exe = find_tapdecay(tapdecay)
    os.makedirs(out, exist_ok=True)
    dem = run_case(exe, case, out, "dem", list(sets) + [
        "scene.engine=dem", "coarse_grain.enabled=true", "coarse_grain.interval=0.005"])
    bsr = run_case(exe, case, out, "bsr", list(sets) + [
        "scene.engine=bsr", "output.trajectories=true"])
    rows = cmd_runs(dem, bsr, out)
    png = os.path.join(out, "compare_spacetime.png")
    plot_spacetime(dem, bsr, png, tmax)
    sys.stdout.write(f"wrote {png}\n")
    return rows


def cmd_sweeps(paths, out):
    results = [tdio.read_results(p, points=("set", "n_particles", "tau_r_mean", "tau_r_std"),
                                 fits=None) for p in paths]
    labels = tdio.unique_tags(paths)
    os.makedirs(out, exist_ok=True)
    png = os.path.join(out, "compare_sweeps.png")
    plot_sweeps(results, labels, png)
    md = sweep_fit_table(results, labels)
    with open(os.path.join(out, "compare_sweeps.md"), "w") as fh:
        fh.write(md)
    sys.stdout.write(md + f"wrote {png}\n")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="compare.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("runs", help="two run files (DEM first)")
    p.add_argument("dem")
    p.add_argument("bsr")
    p.add_argument("-o", "--out", default=".")
    p.add_argument("--rate-window", type=float, default=None, help="s")
    p = sub.add_parser("case", help="run a case with both engines and compare")
    p.add_argument("case")
    p.add_argument("-o", "--out", default="runs/compare")
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--tapdecay", default=None)
    p.add_argument("--tmax", type=float, default=None)
    p = sub.add_parser("sweeps", help="results.h5 of sweeps of both engines")
    p.add_argument("results", nargs="+")
    p.add_argument("-o", "--out", default=".")
    p = sub.add_parser("spacetime", help="rho(z, t): DEM /coarse_grain and BSR /profiles")
    p.add_argument("dem")
    p.add_argument("bsr")
    p.add_argument("-o", "--png", default="compare_spacetime.png")
    p.add_argument("--tmax", type=float, default=None)
    args = ap.parse_args(argv)
    if args.cmd == "runs":
        cmd_runs(args.dem, args.bsr, args.out, args.rate_window)
    elif args.cmd == "case":
        cmd_case(args.case, args.out, args.set, args.tapdecay, args.tmax)
    elif args.cmd == "sweeps":
        cmd_sweeps(args.results, args.out)
    else:
        info = plot_spacetime(args.dem, args.bsr, args.png, args.tmax)
        sys.stdout.write(f"wrote {args.png} ({info})\n")
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
