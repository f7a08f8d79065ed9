#!/usr/bin/python3
"""Fig. 7 at the paper's size (docs/performance.md, "Fig. 7 at full size"): the 4000-sphere,
20 d x 20 d bed (N_L = 10) beside the reduced 5 d x 5 d beds of cases/fig7*.toml, and the flight of
the Fig. 5 bed.

Per run (a finished run file, or a checkpoint ``NAME.checkpoint.h5`` of a run still going, whose
samples so far are read and labelled partial): tau_r, E(t)/E0, T_z/T_x, the launch speed over
v_peak, and the flights read from the 1 ms samples of /series:

* off the base: the centre of mass in free fall, |dv_cm/dt + g| < 0.05 g between two samples (the
  base is the only external vertical force of a bed with frictionless side walls; with mu_w > 0 the
  walls' friction also enters, so there a flight ends at the first base or wall-friction impulse);
  the first flight runs from the summary's launch_time to the end of the free-fall interval after
  it, later flights are the later free-fall intervals of >= 5 ms;
* every contact open: /series/contacts == 0 (pairs, base, side walls), as in
  bench/box3d_skip_counts.sh;
* as one body: the spread of the velocities across the bed, sqrt(T_x + T_y + T_z) (T_k the
  granular temperatures about the mean, docs/output.md), against v_peak; "solid" below 1 % of
  v_peak.

The reduced beds: tau_r (mean and standard error of 2 packings) at N_L = 1, 2, 4, 8 from
docs/figures/fig7_box3d_points.csv and the primary fit's tau_r = alpha_mu/N_L + gamma_mu from
docs/figures/fig7_box3d_fits.csv, extrapolated to N_L = 10; their launch and flights from short runs
(``--reduced`` run files, e.g. the first 2 s of cases/fig7.toml at mu = 0 and 1 with 1 ms samples).

    postprocess/plot_fig7_full.py runs/fig7_full_mu*_s*.h5 --reduced runs/fig7_reduced_2s/runs/*.h5 \\
        --solid-body runs/fig5_traj.h5 -o docs/figures/fig7_full.png --csv docs/figures/fig7_full
"""

import argparse
import csv
import math
import os
import tomllib

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import tdplot  # noqa: E402

FREE_FALL_TOL = 0.05  # |dv_cm/dt + g| < this * g: no external vertical force but gravity
MIN_FLIGHT = 5e-3  # s: shorter free-fall intervals are not counted as flights
SOLID_SPREAD = 0.01  # sqrt(T_tot) / v_peak below this: the bed moves as one body
HERE = os.path.dirname(os.path.abspath(__file__))
DOCS_FIG = os.path.join(HERE, "..", "docs", "figures")


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def load(path):
    """A run file or a checkpoint: series, the summary's scalars, the case, partial or not."""
    with h5py.File(path, "r") as f:
        case = tomllib.loads(_s(f.attrs["case"]))
        if "samples" in f:  # a checkpoint of a run still going (docs/output.md, "A checkpoint")
            ser = {k: f["samples/reals"][k][:] for k in f["samples/reals"] if "." not in k}
            ser.update({k: f["samples/integers"][k][:] for k in f["samples/integers"] if "." not in k})
            res = {k[len("result."):]: f["state/reals"][k][0] for k in f["state/reals"]
                   if k.startswith("result.") and f["state/reals"][k].size == 1}
            summ = {k: float(res.get(k, math.nan)) for k in
                    ("tau_r", "e0", "v_peak", "launch_velocity", "launch_time", "relax_time")}
            summ.update(status="partial", end_time=float(f.attrs["time"]), wall_time_s=math.nan,
                        theory_tau_r=math.nan, created=_s(f.attrs["created_utc"]))
        else:
            ser = {k: f["series"][k][:] for k in f["series"] if f["series"][k].ndim == 1}
            a = f["summary"].attrs
            summ = {k: float(a[k]) for k in ("tau_r", "e0", "v_peak", "launch_velocity",
                                             "launch_time", "end_time", "wall_time_s",
                                             "theory_tau_r") if k in a}
            summ.update(status=_s(f.attrs["status"]), created=_s(f.attrs["created_utc"]),
                        steps_taken=int(a["steps_taken"]), contact_steps=int(a["contact_steps"]),
                        relax_steps=int(a["relax_steps"]))
    case.setdefault("particles", {}).setdefault("diameter", 0.005)
    sc = case["scene"]
    n_l = sc["n_particles"] / (sc["width_x_over_d"] * sc["width_y_over_d"])
    return {"path": path, "series": ser, "summary": summ, "case": case, "n_l": n_l,
            "mu": case["contact"]["friction"], "mu_w": case["walls"]["friction"],
            "seed": case["packing"]["seed"], "g": sc["gravity"],
            "partial": summ["status"] == "partial"}


def intervals(mask, t):
    """Maximal runs of True in mask (one entry per sample interval): [(t_start, t_end)]."""
    out, i, n = [], 0, mask.size
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((t[i], t[j + 1]))
            i = j + 1
        else:
            i += 1
    return out


def flights(run):
    """Free-fall intervals of the centre of mass after the launch (see the module doc)."""
    s, g = run["series"], run["g"]
    t, v = s["time"], s["v_cm"]
    a = np.diff(v) / np.diff(t)
    free = np.abs(a + g) < FREE_FALL_TOL * g
    t_l = run["summary"]["launch_time"]
    segs = [(max(t0, t_l), t1) for t0, t1 in intervals(free, t) if t1 > t_l + 1e-3]
    segs = [seg for seg in segs if seg[1] - seg[0] >= MIN_FLIGHT]
    # The first flight starts at the launch (within 2 samples); a bed braked from the start (by the
    # side walls' friction) has none: [None, later intervals].
    if not segs or segs[0][0] > t_l + 2e-3:
        return [None] + segs
    return segs


def window(run, t0, t1):
    t = run["series"]["time"]
    return (t >= t0) & (t <= t1)


def analyse(run):
    """The numbers of one run (a dict, one CSV row)."""
    s, su = run["series"], run["summary"]
    vp, t = su["v_peak"], s["time"]
    fl = flights(run)
    row = {"file": os.path.basename(run["path"]), "status": su["status"], "mu": run["mu"],
           "mu_walls": run["mu_w"], "seed": run["seed"], "N": run["case"]["scene"]["n_particles"],
           "N_L": run["n_l"], "g": run["g"], "end_time_s": su["end_time"], "tau_r_s": su["tau_r"],
           "theory_tau_r_s": su.get("theory_tau_r", math.nan),
           "v_launch_over_v_peak": su["launch_velocity"] / vp, "launch_time_s": su["launch_time"],
           "v_peak": vp, "wall_time_s": su.get("wall_time_s", math.nan)}
    ttot = s["temperature_x"] + s["temperature_y"] + s["temperature_z"]
    if fl and fl[0]:
        t0, t1 = fl[0]
        w = window(run, t0, t1)
        with np.errstate(divide="ignore", invalid="ignore"):
            aniso = s["temperature_z"][w] / s["temperature_x"][w]
        row.update(flight1_s=t1 - su["launch_time"], ballistic_2v_over_g_s=2 * su["launch_velocity"] / run["g"],
                   flight1_spread_over_v_peak=float(np.median(np.sqrt(ttot[w]))) / vp,
                   flight1_Tz_over_Tx=float(np.nanmedian(aniso)),
                   flight1_min_contacts=int(np.min(s["contacts"][w])),
                   flight1_all_open_s=open_time(run, t0, t1))
        row["flight1_open"] = bool(t1 >= t[-1])  # still flying where the samples end
        row["later_flights_s"] = ";".join(f"{b - a:.3f}@{a:.3f}" for a, b in fl[1:6])
    else:
        row.update(flight1_s=math.nan, later_flights_s=";".join(f"{b - a:.3f}@{a:.3f}" for a, b in fl[1:6]))
    # The centre of mass's first bounce: its apex (v_cm falls through 0) and its return (v_cm rises
    # through 0 again: the base has stopped the descent), also for a bed that flies apart as a gas;
    # v_cm averaged over 25 samples, so that one sphere's bounce in a small bed does not count.
    v, after = np.convolve(s["v_cm"], np.ones(25) / 25, mode="same"), t >= su["launch_time"]
    down = np.where(after[1:] & (v[:-1] > 0) & (v[1:] <= 0))[0]
    row["com_apex_s"] = t[down[0] + 1] if down.size else math.nan
    up = np.where(after[1:] & (t[1:] > row["com_apex_s"]) & (v[:-1] < 0) & (v[1:] >= 0))[0] if down.size \
        else np.array([], dtype=int)
    row["com_return_s"] = t[up[0] + 1] if up.size else math.nan
    row["z_cm_at_return_over_d"] = s["z_cm"][up[0] + 1] / run["case"]["particles"]["diameter"] if up.size else math.nan
    # 50 ms after the strike (the bed has left the base): the spread of its velocities and its contacts.
    i50 = min(int(np.searchsorted(t, 0.05)), t.size - 1)
    row["spread_50ms_over_v_peak"] = math.sqrt(ttot[i50]) / vp
    row["contacts_50ms"] = int(s["contacts"][i50])
    # Solid-body phase: from the launch to the first sample where the spread exceeds 1 % of v_peak.
    after = t >= su["launch_time"]
    loose = np.where(after & (np.sqrt(ttot) > SOLID_SPREAD * vp))[0]
    row["solid_until_s"] = t[loose[0]] if loose.size else math.nan
    row["solid_time_s"] = row["solid_until_s"] - su["launch_time"]
    # T_z/T_x after the first landing (the decay of Fig. 5): its median from the landing to the end.
    if fl and fl[0]:
        w = t >= fl[0][1]
        with np.errstate(divide="ignore", invalid="ignore"):
            row["Tz_over_Tx_after_landing"] = float(np.nanmedian(s["temperature_z"][w] / s["temperature_x"][w]))
    return row


def sphere_landings(path, after=0.05):
    """With /trajectories: the spread of v_z across the bed just after the strike and each sphere's
    ballistic first landing on the base at rest, from its z and v_z at t = after (s; the tap is over
    and the spheres fly apart: few contacts). None without trajectories."""
    with h5py.File(path, "r") as f:
        if "trajectories" not in f:
            return None
        t = f["series/time"][:]
        d, g = float(f["summary"].attrs["diameter"]), float(f["summary"].attrs["gravity"])
        i = int(np.searchsorted(t, after))
        z, v = f["trajectories/z"][i], f["trajectories/v"][i]
    t_land = t[i] + (v + np.sqrt(v * v + 2 * g * np.maximum(z - d / 2, 0))) / g
    q = np.percentile(t_land, [0, 10, 50, 90, 100])
    return {"file": os.path.basename(path), "at_s": t[i], "v_z_mean": v.mean(), "v_z_std": v.std(),
            "v_z_min": v.min(), "v_z_max": v.max(),
            **{f"landing_q{p}_s": x for p, x in zip((0, 10, 50, 90, 100), q)}}


def open_time(run, t0, t1):
    """Seconds within [t0, t1] in which every contact was open (sample-resolved)."""
    s = run["series"]
    mask = (s["contacts"][:-1] == 0) & (s["contacts"][1:] == 0)
    return sum(max(0.0, min(b, t1) - max(a, t0)) for a, b in intervals(mask, s["time"]))


def read_reduced_points(path):
    """mu -> list of (N_L, tau_r mean, sigma) from fig7_box3d_points.csv."""
    out = {}
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            out.setdefault(float(r["mu"]), []).append(
                (float(r["N_L"]), float(r["tau_r_mean_s"]), float(r["tau_r_sigma_s"])))
    return {mu: sorted(v) for mu, v in out.items()}


def read_primary_fit(path):
    """mu -> (alpha_mu, alpha_err, gamma_mu, gamma_err) of the primary fit (fig7_box3d_fits.csv)."""
    blocks, cur = [], []
    with open(path) as fh:
        for line in fh:
            if line.strip():
                cur.append(line)
            elif cur:
                blocks.append(cur)
                cur = []
    if cur:
        blocks.append(cur)
    fits = list(csv.DictReader(blocks[0]))
    prim = next(r for r in fits if r["primary"] == "True")
    gam = [float(x) for x in prim["gamma_s"].split(";")]
    gerr = [float(x) for x in prim["gamma_err"].split(";")]
    alpha = list(csv.DictReader(next(b for b in blocks if b[0].startswith("mu,alpha_mu_s"))))
    return {float(r["mu"]): (float(r["alpha_mu_s"]), float(r["alpha_mu_err"]), gam[k], gerr[k])
            for k, r in enumerate(alpha)}


def fit_per_mu(points):
    """tau_r = a/N_L + b through one mu's points (weighted by their standard errors): (a, b, b_err)."""
    p = np.array(points)
    x, y, w = 1 / p[:, 0], p[:, 1], 1 / np.maximum(p[:, 2], 1e-3) ** 2
    m = np.array([[np.sum(w * x * x), np.sum(w * x)], [np.sum(w * x), np.sum(w)]])
    a, b = np.linalg.solve(m, [np.sum(w * x * y), np.sum(w * y)])
    chi2 = np.sum(w * (y - a * x - b) ** 2) / max(len(y) - 2, 1)
    cov = np.linalg.inv(m) * max(chi2, 1.0)
    return a, b, math.sqrt(cov[0, 0] / 100 + cov[1, 1] + 2 * cov[0, 1] / 10)


def group_reduced(rows):
    """(mu, N_L) -> mean and standard error of the launch speed and first flight."""
    out = {}
    for r in rows:
        out.setdefault((r["mu"], r["N_L"]), []).append(r)
    stats = {}
    for key, rs in sorted(out.items()):
        v = np.array([r["v_launch_over_v_peak"] for r in rs])
        fl = np.array([r["flight1_s"] / (2 * r["v_peak"] / r["g"]) for r in rs])
        se = (lambda x: np.std(x, ddof=1) / math.sqrt(x.size) if x.size > 1 else math.nan)
        stats[key] = (v.mean(), se(v), fl.mean(), se(fl), len(rs))
    return stats


def plot(full, rows, reduced_pts, fit, red_stats, out):
    tdplot.setup()
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    styles = {0.0: ("tab:blue", "mu = 0"), 1.0: ("tab:red", "mu = 1")}
    for run, row in zip(full, rows):
        c, lab = styles.get(run["mu"], ("k", f"mu = {run['mu']}"))
        s, su = run["series"], run["summary"]
        ls = "-" if run["seed"] % 2 else "--"
        tag = f"{lab}, seed {run['seed']}" + (f" (partial, to {su['end_time']:.2f} s)" if run["partial"] else "")
        ax[0, 0].plot(s["time"], np.abs(s["energy"]) / su["e0"], ls, color=c, lw=0.8, label=tag)
        if not math.isnan(su["tau_r"]):
            ax[0, 0].axvline(su["tau_r"], color=c, ls=ls, lw=0.6)
        with np.errstate(divide="ignore", invalid="ignore"):
            ax[1, 0].plot(s["time"], s["temperature_z"] / s["temperature_x"], ls, color=c, lw=0.6, label=tag)
    ax[0, 0].axhline(1e-5, color="k", ls=":", lw=0.8)
    ax[0, 0].set(yscale="log", ylim=(1e-6, 10), xlabel="t (s)", ylabel="|E(t)|/E0", title="N_L = 10 (4000 spheres, 20 d x 20 d)")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].set(yscale="log", xlabel="t (s)", ylabel="T_z/T_x")
    ax[1, 0].axhline(1, color="k", ls=":", lw=0.8)
    ax[1, 0].legend(fontsize=7)
    nl = np.linspace(1, 10.5, 100)
    for mu, (c, lab) in styles.items():
        if mu in reduced_pts:
            p = np.array(reduced_pts[mu])
            ax[0, 1].errorbar(p[:, 0], p[:, 1], p[:, 2], fmt="o", color=c, mfc="none",
                              label=f"{lab}, 5 d x 5 d (fig7_box3d_points.csv)")
        if mu in fit:
            al, _, ga, _ = fit[mu]
            ax[0, 1].plot(nl, al / nl + ga, "-", color=c, lw=0.8, label=f"{lab}: {al:.2f}/N_L + {ga:.2f} s")
        pts = [r["tau_r_s"] for r in rows if r["mu"] == mu and not math.isnan(r["tau_r_s"])]
        if pts:
            ax[0, 1].plot([10] * len(pts), pts, "*", ms=11, color=c, label=f"{lab}, 20 d x 20 d")
        # A run not at rest yet bounds tau_r from below by the time it has reached.
        low = [r["end_time_s"] for r in rows if r["mu"] == mu and math.isnan(r["tau_r_s"])]
        if low:
            ax[0, 1].plot([r["N_L"] for r in rows if r["mu"] == mu and math.isnan(r["tau_r_s"])], low, "^",
                          ms=9, color=c, mfc="none", label=f"{lab}, 20 d x 20 d: tau_r > (not at rest yet)")
        for key, (v, ve, f1, fe, _) in red_stats.items():
            if key[0] == mu:
                ax[1, 1].errorbar(key[1], v, ve, fmt="o", color=c, mfc="none")
                ax[1, 1].errorbar(key[1], f1, fe, fmt="s", color=c, mfc="none")
        for r in rows:
            if r["mu"] == mu:
                ax[1, 1].plot(r["N_L"], r["v_launch_over_v_peak"], "*", ms=11, color=c)
                ax[1, 1].plot(r["N_L"], r["flight1_s"] / (2 * r["v_peak"] / r["g"]), "P", ms=9, color=c)
    ax[0, 1].set(xscale="log", yscale="log", xlabel="N_L", ylabel="tau_r (s)",
                 title="tau_r: reduced beds, primary fit, full size")
    ax[0, 1].legend(fontsize=7)
    ax[1, 1].set(xscale="log", xlim=(0.8, 13), xlabel="N_L", ylabel="v_launch/v_peak (o, *);  flight/(2 v_peak/g) (s, +)",
                 title="launch speed and first flight (blue mu = 0, red mu = 1)")
    tdplot.save(fig, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="*", help="full-size run files or checkpoints")
    ap.add_argument("--reduced", nargs="*", default=[], help="run files of the reduced beds (launch, flights)")
    ap.add_argument("--points", default=os.path.join(DOCS_FIG, "fig7_box3d_points.csv"))
    ap.add_argument("--fits", default=os.path.join(DOCS_FIG, "fig7_box3d_fits.csv"))
    ap.add_argument("--solid-body", nargs="*", default=[], help="run files of cases/fig5.toml: flights only")
    ap.add_argument("-o", "--output", default=None, help="figure (PNG)")
    ap.add_argument("--csv", default=None, help="prefix: writes PREFIX_runs.csv")
    a = ap.parse_args()
    full = [load(p) for p in a.runs]
    rows = [analyse(r) for r in full]
    red_rows = [analyse(load(p)) for p in a.reduced]
    sb_rows = [analyse(load(p)) for p in a.solid_body]
    pts, fit = read_reduced_points(a.points), read_primary_fit(a.fits)
    red_stats = group_reduced(red_rows)
    for mu in (0.0, 1.0):
        al, ae, ga, ge = fit[mu]
        print(f"reduced beds, mu = {mu:g}: tau_r = {al:.3f}/N_L + {ga:.3f} s (primary fit); at N_L = 10: "
              f"{al / 10 + ga:.3f} +- {math.hypot(ae / 10, ge):.3f} s; without gamma_mu, with the theory's "
              f"2 v_peak/g = 0.769 s: {al / 10 + 0.769:.3f} s")
        a1, b1, e1 = fit_per_mu(pts[mu])
        print(f"reduced beds, mu = {mu:g}: a/N_L + b through its 4 points alone: a = {a1:.3f} s, b = {b1:.3f} s; "
              f"at N_L = 10: {a1 / 10 + b1:.3f} +- {e1:.3f} s")
    for key, (v, ve, f1, fe, n) in red_stats.items():
        print(f"reduced mu = {key[0]:g}, N_L = {key[1]:g}: v_launch/v_peak = {v:.3f} +- {ve:.3f}, "
              f"first flight / (2 v_peak/g) = {f1:.4f} +- {fe:.4f} ({n} runs)")
    for label, rs in (("full", rows), ("reduced", red_rows), ("fig5", sb_rows)):
        for r in rs:
            print(f"{label}: " + ", ".join(f"{k} = {tdplot.fmt_num(v) if isinstance(v, float) else v}"
                                          for k, v in r.items()))
    for p in a.solid_body:
        sl = sphere_landings(p)
        if sl:
            print("fig5 spheres: " + ", ".join(f"{k} = {tdplot.fmt_num(v) if isinstance(v, float) else v}"
                                              for k, v in sl.items()))
    if a.csv:
        allrows = rows + red_rows + sb_rows
        keys = list(dict.fromkeys(k for r in allrows for k in r))
        with open(a.csv + "_runs.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(allrows)
        print(f"wrote {a.csv}_runs.csv")
    if a.output and full:
        plot(full, rows, pts, fit, red_stats, a.output)


if __name__ == "__main__":
    main()
