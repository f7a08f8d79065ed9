#!/usr/bin/python3
"""Plot the energy decay of one tapdecay DEM run: E(t)/E0 against t.

Top panel: E(t)/E0 on a log axis (non-positive samples, which occur at the very start and once the
bed has settled, are left out), the rest threshold E_r/E0, the measured rest time tau_r (solid) and
the theory's tau_r: self-consistent with launch at v_peak (dashed), as printed in the paper
(dash-dotted) and self-consistent with the measured launch speed (dotted). A box lists N, epsilon,
A/d, f, t_c, the measured launch speed in units of v_peak and E_max/E0.
Bottom panel (when /series/z_cm is present): height of the centre of mass above its rest value,
in particle diameters, which shows the bed's flights.

Sample run:
    postprocess/plot_run.py runs/quickstart.h5 -o runs/quickstart.png
"""

import argparse
import math
import os

import numpy as np

import tdio
import tdplot
from tdplot import plt

MAX_PLOT_POINTS = 200_000  # longer series are reduced to a per-bin min/max envelope


def envelope(t, y, max_points=MAX_PLOT_POINTS):
    """Reduce (t, y) to at most ~max_points samples keeping each bin's min and max (NaN-aware)."""
    n = t.size
    if n <= max_points:
        return t, y
    nbins = max_points // 2
    edges = np.linspace(0, n, nbins + 1).astype(int)
    tt, yy = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        seg = y[a:b]
        ok = np.isfinite(seg)
        if not ok.any():
            tt.append(t[a])
            yy.append(np.nan)
            continue
        idx = np.flatnonzero(ok)
        i_min = idx[np.argmin(seg[idx])]
        i_max = idx[np.argmax(seg[idx])]
        for i in sorted({i_min, i_max}):
            tt.append(t[a + i])
            yy.append(seg[i])
    return np.asarray(tt), np.asarray(yy)


def finite(x):
    try:
        return x is not None and math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def info_lines(s):
    """The parameter box: the run's key numbers in the paper's notation."""
    lines = [f"$N$ = {int(s['n_particles'])}"]
    eps = rf"$\varepsilon$ = {tdplot.fmt_num(s['restitution'])}"
    if finite(s.get("wall_restitution")):
        eps += rf",  $\varepsilon_w$ = {tdplot.fmt_num(s['wall_restitution'])}"
    lines.append(eps)
    a_over_d = s.get("amplitude_over_d")
    if not finite(a_over_d):
        a_over_d = s["amplitude"] / s["diameter"]
    ad = rf"$A/d$ = {tdplot.fmt_num(a_over_d)}"
    if finite(s.get("frequency")):
        ad += rf",  $f$ = {tdplot.fmt_num(s['frequency'])} Hz"
    lines.append(ad)
    tc = rf"$t_c$ = {tdplot.fmt_pow10(s['contact_time'])} s"
    if finite(s.get("dt")) and s["dt"] > 0:
        tc += rf",  $\delta t = t_c/{s['contact_time'] / s['dt']:.3g}$"
    lines.append(tc)
    if finite(s["v_peak"]) and s["v_peak"] > 0:
        lines.append(r"$v_\mathrm{launch}/v_\mathrm{peak}$ = "
                     f"{s['launch_velocity'] / s['v_peak']:.3f}")
    if finite(s["e0"]) and s["e0"] > 0:
        lines.append(r"$E_0 = \frac{1}{2} N m v_\mathrm{peak}^2$ = "
                     + tdplot.fmt_pow10(s["e0"]) + " J")
        lines.append(rf"$E_\mathrm{{max}}/E_0$ = {s['e_max'] / s['e0']:.3f}")
    if "collisions_pp" in s and "collisions_pw" in s:
        lines.append(f"collisions: {int(s['collisions_pp'])} p-p, {int(s['collisions_pw'])} p-w")
    return lines


def plot(run, out, title=None, show_z=True):
    s = run["summary"]
    ser = run["series"]
    t = np.asarray(ser["time"], dtype=float)
    e0 = float(s["e0"])
    if not (finite(e0) and e0 > 0):
        raise tdio.TdioError(f"{run['path']}: /summary e0 = {e0} is not a positive energy")
    ratio = np.asarray(ser["energy"], dtype=float) / e0
    # the first sample is the bed at rest (E = 0) by construction: only count the others
    n_nonpos = int(np.sum(~(ratio[1:] > 0)))
    ratio = np.where(ratio > 0, ratio, np.nan)
    threshold = float(s["threshold"])

    has_z = show_z and "z_cm" in ser
    tdplot.setup()
    if has_z:
        fig, (ax, axz) = plt.subplots(2, 1, figsize=(7.2, 6.0), sharex=True,
                                      gridspec_kw=dict(height_ratios=[3.0, 1.2], hspace=0.06))
    else:
        fig, ax = plt.subplots(figsize=(7.2, 4.6))
        axz = None

    tp, rp = envelope(t, ratio)
    ax.semilogy(tp, rp, color="#0072B2", lw=1.1, label=r"$E(t)/E_0$ (DEM)", zorder=3)
    ax.axhline(1.0, color="0.55", lw=0.8, ls=(0, (1, 2)), zorder=1)
    ax.axhline(threshold, color="#D55E00", lw=1.0, ls="--", zorder=2,
               label=rf"threshold $E_r/E_0$ = {tdplot.fmt_pow10(threshold)}")

    verticals = [
        ("tau_r", "measured $\\tau_r$", dict(color="black", ls="-", lw=1.6)),
        ("theory_tau_r", "theory, launch at $v_\\mathrm{peak}$",
         dict(color="#009E73", ls="--", lw=1.4)),
        ("theory_tau_r_printed", "theory as printed", dict(color="#CC79A7", ls="-.", lw=1.2)),
        ("theory_tau_r_launch", "theory, measured launch speed",
         dict(color="#E69F00", ls=":", lw=1.8)),
    ]
    xmax = float(np.nanmax(t)) if t.size else 1.0
    for key, label, style in verticals:
        val = s.get(key)
        if finite(val):
            for a in (ax, axz):
                if a is not None:
                    a.axvline(float(val), zorder=4, **style,
                              label=f"{label}: {float(val):#.4g} s" if a is ax else None)
            xmax = max(xmax, float(val))
    if not finite(s.get("tau_r")):
        tdplot.note(ax, f"not at rest by the end of the run (t = {np.nanmax(t):.4g} s):\n"
                        r"no measured $\tau_r$", loc="lower left")

    ax.set_xlim(0.0, 1.03 * xmax)
    finite_r = rp[np.isfinite(rp)]
    hi = max(float(finite_r.max()) if finite_r.size else 1.0, 1.0) * 4.0
    lo = float(finite_r.min()) if finite_r.size else threshold
    lo = max(lo, threshold * 1e-3) / 3.0
    ax.set_ylim(lo, hi)
    ax.set_ylabel(r"$E(t)/E_0$")
    # Legend and parameter box sit right of the axes, where they never hide the curve.
    ax.legend(loc="upper left", bbox_to_anchor=(1.015, 1.0), borderaxespad=0.0, fontsize=8.5)
    box = "\n".join(info_lines(s))
    ax.text(1.015, 0.0, box, transform=ax.transAxes, ha="left", va="bottom", fontsize=9,
            linespacing=1.45,
            bbox=dict(boxstyle="round,pad=0.5", fc="#f7f7f7", ec="0.7"), zorder=5)
    status = run["attrs"].get("status", "")
    head = title or os.path.splitext(os.path.basename(run["path"]))[0]
    sub = []
    if status:
        sub.append(str(status).replace("_", " "))
    if n_nonpos:
        sub.append(f"{n_nonpos} samples with $E \\leq 0$ not shown")
    ax.set_title(f"Energy decay after one tap: {head}" + (f"   ({'; '.join(sub)})" if sub else ""),
                 fontsize=10.5)

    if axz is not None:
        z = np.asarray(ser["z_cm"], dtype=float)
        d = float(s["diameter"])
        rest = run.get("rest_state")
        z_rest = float(np.mean(rest["z"])) if rest is not None and len(rest["z"]) else float(z[-1])
        tz, zz = envelope(t, (z - z_rest) / d)
        axz.plot(tz, zz, color="#0072B2", lw=1.0)
        axz.axhline(0.0, color="0.55", lw=0.8, ls=(0, (1, 2)))
        axz.set_ylabel(r"$(z_\mathrm{cm} - z_\mathrm{cm}^\mathrm{rest})/d$")
        axz.set_xlabel(r"time since the start of the tap, $t$ (s)")
    else:
        ax.set_xlabel(r"time since the start of the tap, $t$ (s)")

    fig.align_ylabels()
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Plot E(t)/E0 of one tapdecay DEM run file (HDF5) with the measured and "
                    "theoretical rest times.",
        epilog="Example: postprocess/plot_run.py runs/quickstart.h5 -o runs/quickstart.png")
    ap.add_argument("run", metavar="RUN.h5", help="run file written by tapdecay")
    ap.add_argument("-o", "--output", metavar="OUT.png",
                    help="output PNG (default: RUN.png beside the run file)")
    ap.add_argument("--title", help="title text (default: the run file's name)")
    ap.add_argument("--no-zcm", action="store_true",
                    help="leave out the centre-of-mass height panel")
    args = ap.parse_args(argv)
    run = tdio.read_run(args.run)
    out = args.output or os.path.splitext(args.run)[0] + ".png"
    outdir = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(outdir):
        raise tdio.TdioError(f"{out}: output folder {outdir} does not exist")
    plot(run, out, title=args.title, show_z=not args.no_zcm)
    print(out)
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
