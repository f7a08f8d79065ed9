"""Tests of postprocess/plot_fig7.py (Figs. 7-8): f(mu), the fit of k1 and k2 on
synthetic data generated from known k1, k2 (the fit recovers them), the collapse metrics, and the
whole script on a synthetic box3d sweep in contact.friction x scene.n_particles (one artefact run
to be left out).

Run from this folder:  /usr/bin/python3 -m unittest -v test_fig7
(ctest runs it as postprocess.fig7).
"""

import csv
import os
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
POST = os.path.join(os.path.dirname(os.path.dirname(HERE)), "postprocess")
sys.path.insert(0, POST)

import plot_fig7  # noqa: E402

K1, K2, GAMMA, C = 0.4, 0.08, 1.7, 1.3
EPS, V_PEAK, GRAV, THR = 0.99, 3.7699111843077517, 9.81, 1e-5
MUS = (0.0, 0.01, 0.03, 0.1, 0.3, 1.0)
NLS = (1.0, 2.0, 4.0)


def synthetic_points(k1=K1, k2=K2, gamma=GAMMA, c=C, noise=0.0, seed=3):
    rng = np.random.default_rng(seed)
    pts = []
    for mu in MUS:
        for nl in NLS:
            tau = float(plot_fig7.model(mu, nl, EPS, V_PEAK, GRAV, THR, k1, k2, gamma, c))
            pts.append({"mu": mu, "N_L": nl, "eps": EPS, "v_peak": V_PEAK, "gravity": GRAV,
                        "threshold": THR,
                        "tau": tau * (1.0 + noise * rng.standard_normal()),
                        "sigma": max(noise, 1e-3) * tau})
    return pts


class FrictionFactor(unittest.TestCase):
    def test_values(self):
        self.assertEqual(float(plot_fig7.friction_factor(0.0, 1 / 3, 1 / 20)), 1.0)
        self.assertAlmostEqual(float(plot_fig7.friction_factor(1.0, 1 / 3, 1 / 20)),
                               0.95 / 1.05, places=12)
        x = 0.05 * 0.001 ** (1 / 3)
        self.assertAlmostEqual(float(plot_fig7.friction_factor(0.001, 1 / 3, 1 / 20)),
                               (1 - x) / (1 + x), places=12)


class Fit(unittest.TestCase):
    def test_recovers_k1_k2_gamma_c(self):
        r = plot_fig7.fit_friction(synthetic_points(), plot_fig7.FITS[2])
        self.assertAlmostEqual(r["k1"], K1, delta=1e-3 * K1)
        self.assertAlmostEqual(r["k2"], K2, delta=1e-3 * K2)
        self.assertAlmostEqual(r["gamma"], GAMMA, delta=1e-3 * GAMMA)
        self.assertAlmostEqual(r["c"], C, delta=1e-3 * C)
        self.assertFalse(r["at_bound"])

    def test_recovers_k1_k2_c_and_gamma_per_mu(self):
        gam = {mu: GAMMA + 0.5 * i for i, mu in enumerate(MUS)}
        pts = []
        for mu in MUS:
            pts += [dict(q, tau=float(plot_fig7.model(mu, q["N_L"], EPS, V_PEAK, GRAV, THR, K1, K2,
                                                      gam[mu], C)))
                    for q in synthetic_points() if q["mu"] == mu]
        for q in pts:
            q["sigma"] = 1e-3 * q["tau"]
        r = plot_fig7.fit_friction(pts, plot_fig7.FITS[3])
        self.assertAlmostEqual(r["k1"], K1, delta=1e-3 * K1)
        self.assertAlmostEqual(r["k2"], K2, delta=1e-3 * K2)
        self.assertAlmostEqual(r["c"], C, delta=1e-3 * C)
        for mu in MUS:
            self.assertAlmostEqual(r["gamma"][mu], gam[mu], delta=1e-3 * gam[mu])
            self.assertAlmostEqual(plot_fig7.gamma_of(r, mu), gam[mu], delta=1e-3 * gam[mu])

    def test_recovers_the_papers_values_with_gamma_fixed(self):
        gamma0 = 2.0 * V_PEAK / GRAV  # Eq. 7
        pts = synthetic_points(1 / 3, 1 / 20, gamma0, 1.0)
        r = plot_fig7.fit_friction(pts, plot_fig7.FITS[0])
        self.assertAlmostEqual(r["k1"], 1 / 3, delta=1e-3)
        self.assertAlmostEqual(r["k2"], 1 / 20, delta=1e-4)
        self.assertTrue(np.isnan(r["gamma_err"]))

    def test_errors_cover_the_truth_with_noise(self):
        # 1 % noise: the fitted values lie within 3 of their standard errors of the truth
        r = plot_fig7.fit_friction(synthetic_points(noise=0.01), plot_fig7.FITS[2])
        for name, truth in (("k1", K1), ("k2", K2), ("gamma", GAMMA), ("c", C)):
            self.assertTrue(np.isfinite(r[name + "_err"]) and r[name + "_err"] > 0, name)
            self.assertLess(abs(r[name] - truth), 3.0 * r[name + "_err"], name)


class Collapse(unittest.TestCase):
    def test_fitted_f_collapses_and_f_equal_1_does_not(self):
        pts = synthetic_points()
        fit = {"k1": K1, "k2": K2, "gamma": GAMMA, "c": C}
        nl = np.array([q["N_L"] for q in pts])
        y1, _ = plot_fig7.rescaled(pts, fit, corrected=True)
        y0, _ = plot_fig7.rescaled(pts, fit, corrected=False)
        np.testing.assert_allclose(y1, 1.0 / nl, rtol=1e-10)
        self.assertLess(plot_fig7.collapse_spread(nl, y1), 1e-10)
        self.assertLess(plot_fig7.mu_spread(nl, y1), 1e-10)
        self.assertGreater(plot_fig7.collapse_spread(nl, y0), 0.1)
        self.assertGreater(plot_fig7.mu_spread(nl, y0), 0.1)

    def test_per_mu_factor_inverts_alpha(self):
        pts = synthetic_points()
        fit = {"k1": K1, "k2": K2, "gamma": GAMMA, "c": C}
        for r in plot_fig7.per_mu_factor(pts, fit):
            self.assertAlmostEqual(r["f"], float(plot_fig7.friction_factor(r["mu"], K1, K2)),
                                   places=6)


CASE = """[scene]
type = "box3d"
width_x_over_d = 5.0
width_y_over_d = 5.0
"""


def write_sweep(path):
    """results.h5 with /runs: two members per (mu, N), tau on the model, +-0.2 % between members;
    one member of (mu = 0.1, N = 25) an artefact (tau_r = one step) to be left out."""
    cols = {k: [] for k in ("mu", "n", "tau", "status")}
    for mu in MUS:
        for nl in NLS:
            for m in range(2):
                t = float(plot_fig7.model(mu, nl, EPS, V_PEAK, GRAV, THR, K1, K2, GAMMA, C))
                t *= 1.0 + (m - 0.5) * 4e-3
                if mu == 0.1 and nl == 1.0 and m == 1:
                    t = 2e-6
                cols["mu"].append(mu)
                cols["n"].append(25.0 * nl)
                cols["tau"].append(t)
                cols["status"].append("at_rest")
    n = len(cols["tau"])
    with h5py.File(path, "w") as f:
        f.attrs["case"] = CASE
        f.create_group("points")
        r = f.create_group("runs")
        r.create_dataset("point", data=np.repeat(np.arange(n // 2), 2))
        r.create_dataset("contact.friction", data=np.array(cols["mu"]))
        r.create_dataset("n_particles", data=np.array(cols["n"]))
        r.create_dataset("tau_r", data=np.array(cols["tau"]))
        r.create_dataset("frequency", data=np.full(n, 30.0))
        r.create_dataset("v_peak", data=np.full(n, V_PEAK))
        r.create_dataset("gravity", data=np.full(n, GRAV))
        r.create_dataset("threshold", data=np.full(n, THR))
        r.create_dataset("restitution", data=np.full(n, EPS))
        r.create_dataset("wall_time_s", data=np.full(n, 1.0))
        r.create_dataset("status", data=np.array(cols["status"], dtype=object),
                         dtype=h5py.string_dtype(encoding="utf-8"))


def write_run(path, mu, n, tau, status, tc=1e-5):
    """A run file with what --tc-check reads: the case, /summary and a 2D /series dataset (as a
    box's packing profile)."""
    with h5py.File(path, "w") as f:
        f.attrs["case"] = CASE + f"[contact]\nfriction = {mu}\ncontact_time = {tc}\n"
        f.attrs["status"] = status
        g = f.create_group("summary")
        for k, v in (("tau_r", tau), ("n_particles", n), ("contact_time", tc),
                     ("frequency", 30.0)):
            g.attrs[k] = v
        g.attrs["status"] = status
        f.create_group("series").create_dataset("packing_profile", data=np.zeros((3, 2)))


class Script(unittest.TestCase):
    def test_figures_and_csv(self):
        with tempfile.TemporaryDirectory() as d:
            h5 = os.path.join(d, "results.h5")
            write_sweep(h5)
            ref = float(plot_fig7.model(0.1, 2.0, EPS, V_PEAK, GRAV, THR, K1, K2, GAMMA, C))
            runs = []
            for k, (tau, st) in enumerate(((1.1 * ref, "at_rest"), (1.3 * ref, "at_rest"),
                                           (ref, "not_at_rest"))):
                runs.append(os.path.join(d, f"tc{k}.h5"))
                write_run(runs[-1], 0.1, 50, tau, st)
            png7, png8 = os.path.join(d, "fig7_x.png"), os.path.join(d, "fig8_x.png")
            self.assertEqual(plot_fig7.main([h5, "-o", png7, "--fig8", png8, "--tc-check"]
                                            + runs), 0)
            with open(os.path.join(d, "fig7_x_tc_check.csv")) as fh:
                tc = list(csv.DictReader(fh))
            self.assertEqual(len(tc), 1)
            self.assertEqual(tc[0]["n_members"], "2")  # the run not at rest is left out
            self.assertAlmostEqual(float(tc[0]["difference"]), 0.2, delta=0.01)
            self.assertTrue(os.path.getsize(png7) > 0 and os.path.getsize(png8) > 0)
            with open(os.path.join(d, "fig7_x_fits.csv")) as fh:
                rows = list(csv.reader(fh))
            head = rows[0]
            fits = {r[0]: dict(zip(head, r)) for r in rows[1:5]}
            p = fits[plot_fig7.FITS[3]]
            self.assertEqual(p["primary"], "True")
            self.assertAlmostEqual(float(p["k1"]), K1, delta=0.05 * K1)
            self.assertAlmostEqual(float(p["k2"]), K2, delta=0.05 * K2)
            coll = {r[0]: r for r in rows if r and r[0].startswith(("before", "after"))}
            self.assertLess(float(coll["after (fitted f)"][1]), 0.01)
            self.assertGreater(float(coll["before (f = 1)"][1]), 0.1)
            with open(os.path.join(d, "fig7_x_points.csv")) as fh:
                pts = list(csv.DictReader(fh))
            self.assertEqual(len(pts), len(MUS) * len(NLS))
            art = [q for q in pts if q["mu"] == "0.1" and q["N"] == "25"][0]
            self.assertEqual(art["n_members"], "1")  # the one-step artefact is left out


if __name__ == "__main__":
    unittest.main()
