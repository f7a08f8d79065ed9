"""Synthetic tapdecay HDF5 files that follow the documented schema (see postprocess/README.md).

Run file: a bed launched at about (1 + eps) v_peak that bounces with an effective restitution
eps_eff = eps**(N**beta), so E(t) decays geometrically, flight after flight; E = 0 in the first
sample and a little noise about 0 once the bed has settled.

Results file: data sets (eps, A/d) over N, tau_r = a * alpha_launch / N**beta + gamma_launch with
a few per cent of noise per ensemble member, aggregated to /points and fitted with Eq. 5
(alpha/N**beta + gamma) into /fits, as the C++ sweep does.

    /usr/bin/python3 tests/postprocess/synthetic.py OUTDIR    # writes demo files to look at
"""

import math
import os
import sys

import h5py
import numpy as np
from scipy.optimize import curve_fit, least_squares

G = 9.81
D = 5e-3
RHO = 7850.0
MASS = RHO * math.pi * D ** 3 / 6.0
FREQ = 30.0
TC = 1e-4
THRESHOLD = 1e-5
CASE_TOML = """[scene]
kind = "column1d"
n_particles = 5
[contact]
restitution = 0.98
[tap]
frequency = 30.0
amplitude_over_d = 2.0
"""


# ------------------------------------------------------------------ theory

def theory(eps, v0, n, threshold=THRESHOLD, printed=False):
    """alpha, gamma, tau_r of Eq. 5/7/15 for launch speed v0; printed=True drops the 2 in Eq. 12."""
    gamma = 2.0 * v0 / G
    n_r = math.log(threshold) / ((1.0 if printed else 2.0) * math.log(eps))
    alpha = gamma * eps * (1.0 - eps ** n_r) / (1.0 - eps)
    return alpha, gamma, alpha / n + gamma


def _vlen(f_or_grp, name, values):
    f_or_grp.create_dataset(name, data=np.array(values, dtype=object),
                            dtype=h5py.string_dtype(encoding="utf-8"))


def _drop(f, drop):
    for name in drop or ():
        if name.startswith("@"):  # "@/summary:e0" removes an attribute
            grp, attr = name[1:].split(":")
            del f[grp].attrs[attr]
        else:
            del f[name]


# ------------------------------------------------------------------ run file

def write_run(path, n=5, eps=0.98, ad=2.0, beta=0.84, at_rest=True, drop=None, sample_dt=None,
              seed=1):
    """Write a run file; returns its summary dict. ``drop``: paths of datasets/groups to delete."""
    rng = np.random.default_rng(seed)
    amp = ad * D
    v_peak = 2 * math.pi * FREQ * amp
    v_launch = (1 + eps) * v_peak * (1 - 0.03 / n)
    m_tot = n * MASS
    e0 = 0.5 * m_tot * v_peak ** 2
    e_max = 0.5 * m_tot * v_launch ** 2
    e_eff = eps ** (n ** beta)
    # flights until the energy is far below the threshold
    flights = []
    t, v = 0.0, v_launch
    while 0.5 * m_tot * v ** 2 > 1e-9 * e0:
        flights.append((t, v))
        t += 2 * v / G
        v *= e_eff
    t_settle = t
    tau_r = math.nan
    for t_k, v_k in flights:
        if 0.5 * m_tot * v_k ** 2 <= THRESHOLD * e0:
            tau_r = t_k
            break
    t_end = t_settle * 1.12 if at_rest else 0.6 * tau_r
    if sample_dt is None:
        sample_dt = t_end / 12000.0
    time = np.arange(0.0, t_end, sample_dt)
    starts = np.array([f[0] for f in flights])
    speeds = np.array([f[1] for f in flights])
    k = np.clip(np.searchsorted(starts, time, side="right") - 1, 0, len(flights) - 1)
    tau = time - starts[k]
    flying = time < t_settle
    z = np.where(flying, speeds[k] * tau - 0.5 * G * tau ** 2, 0.0)
    z = np.maximum(z, 0.0)
    vz = np.where(flying, speeds[k] - G * tau, 0.0)
    kinetic = 0.5 * m_tot * vz ** 2
    grav = m_tot * G * z
    elastic = np.where(flying, 0.0, 0.0) + 1e-7 * e0 * np.exp(-time / max(t_end, 1e-9))
    noise = 2e-9 * e0 * rng.standard_normal(time.size)
    energy = kinetic + grav + np.where(flying, 0.0, noise)
    energy[0] = 0.0
    kinetic[0] = grav[0] = 0.0
    if at_rest:
        idx = np.flatnonzero(energy <= THRESHOLD * e0)
        idx = idx[idx > 0]
        tau_r = float(time[idx[0]]) if idx.size else math.nan
    else:
        tau_r = math.nan
    z_rest = (np.arange(n) + 0.5) * D
    th = theory(eps, v_peak, n)
    thp = theory(eps, v_peak, n, printed=True)
    thl = theory(eps, v_launch, n)
    summary = dict(
        tau_r=tau_r, e0=e0, e_max=e_max, t_e_max=float(time[1]), v_peak=v_peak,
        launch_velocity=v_launch, launch_time=1e-3, n_particles=np.int64(n), restitution=eps,
        wall_restitution=eps, frequency=FREQ, amplitude=amp, diameter=D, mass=MASS, gravity=G,
        contact_time=TC, dt=TC / 50, threshold=THRESHOLD, collisions_pp=np.int64(1234 * n),
        collisions_pw=np.int64(456), steps_taken=np.int64(10 ** 6), steps_plain=np.int64(10 ** 8),
        wall_time_s=0.5, theory_tau_r=th[2], theory_tau_r_printed=thp[2],
        theory_tau_r_launch=thl[2],
        # written by the C++ side beyond the documented schema
        amplitude_over_d=ad, contact_steps=np.int64(10 ** 5), relax_steps=np.int64(10 ** 4))
    with h5py.File(path, "w") as f:
        f.attrs["tapdecay_version"] = "0.1.0-synthetic"
        f.attrs["case"] = CASE_TOML
        f.attrs["status"] = "at_rest" if at_rest else "not_at_rest"
        f.attrs["created_utc"] = "2024-01-01T00:00:00Z"
        s = f.create_group("summary")
        for key, val in summary.items():
            s.attrs[key] = val
        ser = f.create_group("series")
        ser["time"] = time
        ser["energy"] = energy + elastic
        ser["kinetic"] = kinetic
        ser["gravitational"] = grav
        ser["elastic"] = elastic
        ser["z_cm"] = float(np.mean(z_rest)) + z
        ser["v_cm"] = vz
        ser["contacts"] = np.where(flying, 0, n).astype(np.int32)
        f["rest_state/z"] = z_rest
        f["final_state/z"] = z_rest
        f["final_state/v"] = np.zeros(n)
        _drop(f, drop)
    return summary


# ------------------------------------------------------------------ results file

DEFAULT_SETS = ((0.98, 2.0), (0.98, 0.5), (0.95, 2.0))
DEFAULT_NS = (1, 2, 3, 4, 6, 8, 12, 16, 20)


def _tau_model(n, a, b, c):
    return a / n ** b + c


def write_results(path, sets=DEFAULT_SETS, ns=DEFAULT_NS, members=3, beta=0.84, noise=0.015,
                  gamma_factor=0.97, all_failed=True,
                  fits=True, drop=None, seed=7, swept="scene.n_particles,contact.restitution,"
                                                   "tap.amplitude_over_d",
                  tau_of=None, fitter="scipy", failures=True):
    """Write a results.h5; returns the per-set fit rows (dicts). ``drop`` deletes paths.
    ``tau_of(n, alpha_launch, gamma_launch)``: the noise-free tau_r of a member (default: the
    Eq. 5 law above with ``beta``); ``fitter="tapdecay"`` fits Eq. 5 with tapdecay's own fitter
    (postprocess/tdtheory.py, as the C++ sweep does: errors scaled by the reduced chi^2) instead
    of scipy; ``failures=False`` leaves out the failed and not-at-rest members."""
    if tau_of is None:
        def tau_of(n, al, gl):
            return 0.6 * al / n ** beta + gamma_factor * gl
    rng = np.random.default_rng(seed)
    runs = {k: [] for k in ("point", "member", "status", "message", "file", "n_particles",
                            "restitution", "amplitude_over_d", "frequency", "diameter",
                            "gravity", "threshold", "v_peak", "tau_r", "launch_velocity", "e0",
                            "e_max", "wall_time_s", "collisions_pp", "collisions_pw",
                            "steps_taken", "steps_plain", "scene.n_particles",
                            "contact.restitution", "tap.amplitude_over_d")}
    pts = {k: [] for k in ("point", "set", "n_members", "n_at_rest", "n_particles", "restitution",
                           "amplitude_over_d", "frequency", "diameter", "gravity", "threshold",
                           "v_peak", "tau_r_mean", "tau_r_std", "tau_r_sem",
                           "launch_velocity_mean", "launch_velocity_std", "e_max_over_e0_mean",
                           "theory_alpha", "theory_gamma", "theory_tau_r",
                           "theory_tau_r_printed", "theory_alpha_launch",
                           "theory_gamma_launch", "theory_tau_r_launch",
                           # the C++ side also writes each swept key (other than N) as a column
                           "contact.restitution", "tap.amplitude_over_d")}
    point = 0
    for s, (eps, ad) in enumerate(sets):
        amp = ad * D
        v_peak = 2 * math.pi * FREQ * amp
        for n in ns:
            taus, launches, emax = [], [], []
            n_rest = 0
            for m in range(members):
                vl = (1 + eps) * v_peak * (1 - 0.03 / n) * (1 + 0.002 * rng.standard_normal())
                al, gl, _ = theory(eps, vl, n)
                tau = tau_of(n, al, gl)
                tau *= 1 + noise * rng.standard_normal()
                status, msg = "at_rest", ""
                if failures and s == 0 and n == ns[-1] and m == members - 1:
                    status, msg, tau = "not_at_rest", "t_max reached", math.nan
                if failures and s == 1 and n == ns[0] and m == 0:
                    status, msg, tau = "failed", "synthetic failure", math.nan
                if failures and all_failed and s == 2 and n == ns[1]:
                    status, msg, tau = "failed", "synthetic failure of a whole point", math.nan
                e0 = 0.5 * n * MASS * v_peak ** 2
                e_max = 0.5 * n * MASS * vl ** 2
                runs["scene.n_particles"].append(n)
                runs["contact.restitution"].append(eps)
                runs["tap.amplitude_over_d"].append(ad)
                runs["point"].append(point)
                runs["member"].append(m)
                runs["status"].append(status)
                runs["message"].append(msg)
                runs["file"].append(f"runs/p{point:03d}_m{m}.h5")
                for key, val in (("n_particles", n), ("restitution", eps),
                                 ("amplitude_over_d", ad), ("frequency", FREQ), ("diameter", D),
                                 ("gravity", G), ("threshold", THRESHOLD), ("v_peak", v_peak),
                                 ("tau_r", tau), ("launch_velocity", vl), ("e0", e0),
                                 ("e_max", e_max), ("wall_time_s", 0.1),
                                 ("collisions_pp", 100 * n), ("collisions_pw", 50),
                                 ("steps_taken", 10 ** 5), ("steps_plain", 10 ** 7)):
                    runs[key].append(val)
                if status == "at_rest":
                    n_rest += 1
                    taus.append(tau)
                if status != "failed":
                    launches.append(vl)
                    emax.append(e_max / e0)
            taus = np.array(taus)
            # as the C++ sweep aggregates: std NaN without at-rest members, 0 with one
            tmean = taus.mean() if taus.size else math.nan
            tstd = taus.std(ddof=1) if taus.size > 1 else (0.0 if taus.size else math.nan)
            vmean = float(np.mean(launches)) if launches else math.nan
            th = theory(eps, v_peak, n)
            thp = theory(eps, v_peak, n, printed=True)
            thl = theory(eps, vmean, n)
            n_col, eps_col, ad_col = n, eps, ad
            if not launches:  # every member failed: the C++ side knows no parameters
                th = thp = thl = (math.nan,) * 3
                n_col = eps_col = ad_col = math.nan
            pts["contact.restitution"].append(eps)
            pts["tap.amplitude_over_d"].append(ad)
            for key, val in (("point", point), ("set", s), ("n_members", members),
                             ("n_at_rest", n_rest), ("n_particles", n_col),
                             ("restitution", eps_col), ("amplitude_over_d", ad_col),
                             ("frequency", FREQ), ("diameter", D),
                             ("gravity", G), ("threshold", THRESHOLD), ("v_peak", v_peak),
                             ("tau_r_mean", tmean), ("tau_r_std", tstd),
                             ("tau_r_sem",
                              tstd / math.sqrt(taus.size) if taus.size else math.nan),
                             ("launch_velocity_mean", vmean),
                             ("launch_velocity_std", float(np.std(launches, ddof=1))
                              if len(launches) > 1 else 0.0),
                             ("e_max_over_e0_mean", float(np.mean(emax)) if emax else math.nan),
                             ("theory_alpha", th[0]), ("theory_gamma", th[1]),
                             ("theory_tau_r", th[2]), ("theory_tau_r_printed", thp[2]),
                             ("theory_alpha_launch", thl[0]), ("theory_gamma_launch", thl[1]),
                             ("theory_tau_r_launch", thl[2])):
                pts[key].append(val)
            point += 1

    # Eq. 5 fits per set, and a joint fit with one shared beta
    P = {k: np.array(v) for k, v in pts.items()}
    fit_rows = []
    joint_data = []
    for s, (eps, ad) in enumerate(sets):
        sel = (P["set"] == s) & np.isfinite(P["tau_r_mean"])
        n = P["n_particles"][sel]
        y = P["tau_r_mean"][sel]
        sem = np.nan_to_num(P["tau_r_sem"][sel])
        sig = np.hypot(sem, 0.005 * y)
        if fitter == "tapdecay":
            import tdtheory  # postprocess/ on sys.path, as the tests set it
            f = tdtheory.fit_rest_time([(n, y, sig)])[0]
            popt = np.array([f["alpha"], f["beta"], f["gamma"]])
            err = np.array([f["alpha_err"], f["beta_err"], f["gamma_err"]])
            chi2, conv = f["reduced_chi2"], int(f["converged"])
        else:
            conv = 1
            p0 = (y[0] - y[-1], 1.0, y[-1])
            popt, pcov = curve_fit(_tau_model, n, y, p0=p0, sigma=sig, absolute_sigma=True,
                                   maxfev=20000)
            err = np.sqrt(np.diag(pcov))
            chi2 = float(np.sum(((y - _tau_model(n, *popt)) / sig) ** 2)) / max(len(y) - 3, 1)
        fit_rows.append(dict(set=s, n_points=int(sel.sum()), converged=conv,
                             label=f"eps={eps:g}, A/d={ad:g}", restitution=eps,
                             amplitude_over_d=ad, alpha=popt[0], alpha_err=err[0], beta=popt[1],
                             beta_err=err[1], gamma=popt[2], gamma_err=err[2],
                             reduced_chi2=chi2))
        joint_data.append((n, y, sig, popt))

    def resid(p):
        b = p[0]
        out = []
        for i, (n, y, sig, _) in enumerate(joint_data):
            a, c = p[1 + 2 * i], p[2 + 2 * i]
            out.append((y - _tau_model(n, a, b, c)) / sig)
        return np.concatenate(out)

    x0 = [1.0] + [v if math.isfinite(v) else 1.0 for (_, _, _, po) in joint_data
                  for v in (po[0], po[2])]
    js = least_squares(resid, x0)
    jac = js.jac
    cov = np.linalg.pinv(jac.T @ jac)
    beta_joint, beta_joint_err = float(js.x[0]), float(math.sqrt(cov[0, 0]))
    betas = np.array([r["beta"] for r in fit_rows])

    with h5py.File(path, "w") as f:
        f.attrs["case"] = CASE_TOML
        f.attrs["swept_keys"] = swept
        f.attrs["tapdecay_version"] = "0.1.0-synthetic"
        g = f.create_group("runs")
        for key, vals in runs.items():
            if key in ("status", "message", "file"):
                _vlen(g, key, vals)
            elif key in ("point", "member", "collisions_pp", "collisions_pw", "steps_taken",
                         "steps_plain"):
                g[key] = np.array(vals, dtype=np.int64)
            else:
                g[key] = np.array(vals, dtype=np.float64)
        g = f.create_group("points")
        for key, vals in pts.items():
            if key in ("point", "set", "n_members", "n_at_rest"):
                g[key] = np.array(vals, dtype=np.int64)
            else:
                g[key] = np.array(vals, dtype=np.float64)
        if fits:
            g = f.create_group("fits")
            for key in fit_rows[0]:
                vals = [r[key] for r in fit_rows]
                if key == "label":
                    _vlen(g, key, vals)
                elif key in ("set", "n_points", "converged"):
                    g[key] = np.array(vals, dtype=np.int64)
                else:
                    g[key] = np.array(vals, dtype=np.float64)
            g.attrs["beta_mean"] = float(betas.mean())
            g.attrs["beta_sem"] = (float(betas.std(ddof=1) / math.sqrt(betas.size))
                                   if betas.size > 1 else math.nan)
            g.attrs["beta_joint"] = beta_joint
            g.attrs["beta_joint_err"] = beta_joint_err
            g.attrs["paper_beta"] = 0.84
            g.attrs["paper_beta_err"] = 0.01
            g.attrs["n_sets"] = np.int64(len(fit_rows))
        _drop(f, drop)
    return fit_rows


def write_demo(outdir):
    """The files a person would look at: two runs and the paper's two Fig. 2 sweeps."""
    os.makedirs(outdir, exist_ok=True)
    write_run(os.path.join(outdir, "run_n5.h5"), n=5)
    write_run(os.path.join(outdir, "run_n1.h5"), n=1, eps=0.95, ad=1.0)
    write_run(os.path.join(outdir, "run_notrest.h5"), n=3, at_rest=False)
    for name, sets, seed in (("fig2a", ((0.98, 0.5), (0.98, 1.0), (0.98, 2.0), (0.98, 5.0),
                                        (0.98, 10.0)), 3),
                             ("fig2b", ((0.88, 2.0), (0.92, 2.0), (0.95, 2.0), (0.98, 2.0),
                                        (0.99, 2.0)), 4)):
        os.makedirs(os.path.join(outdir, name), exist_ok=True)
        write_results(os.path.join(outdir, name, "results.h5"), sets=sets, seed=seed)


if __name__ == "__main__":
    write_demo(sys.argv[1] if len(sys.argv) > 1 else "synthetic_demo")
