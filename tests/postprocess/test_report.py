"""Tests of postprocess/report.py (docs/bridge.md, "The verdict report"): the verdict rule, the eps^D fit and the
ensemble bootstrap on synthetic data with known answers, and the whole report on the synthetic
sweeps of synthetic.py (no 2D/3D data: the eps^D section must say "not available").

Run from this folder:  /usr/bin/python3 -m unittest -v test_report
(ctest runs it as postprocess.report).
"""

import math
import os
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
POST = os.path.join(os.path.dirname(os.path.dirname(HERE)), "postprocess")
sys.path.insert(0, POST)
sys.path.insert(0, HERE)

import report  # noqa: E402
import synthetic  # noqa: E402
import tdio  # noqa: E402


class Verdict(unittest.TestCase):
    def test_rules(self):
        self.assertEqual(report.verdict(0.99, 0.01, 1.0)[0], "holds")
        self.assertEqual(report.verdict(0.93, 0.01, 1.0)[0], "holds approximately")
        self.assertEqual(report.verdict(0.75, 0.01, 1.0)[0], "fails")
        v, z = report.verdict(0.82, 0.01, 0.84, 0.01)
        self.assertEqual(v, "holds")
        self.assertAlmostEqual(z, -0.02 / math.sqrt(2e-4))
        self.assertEqual(report.verdict(0.41, 0.24, 0.84, 0.01)[0], "inconclusive")
        self.assertEqual(report.verdict(float("nan"), 0.1, 1.0)[0], "not available")


class Dimension(unittest.TestCase):
    def test_sweeps_of_keys_outside_eq21_are_not_eps_d_data(self):
        self.assertEqual(report.unmodelled_keys(["contact.restitution"]), [])
        self.assertEqual(report.unmodelled_keys(["scene.n_particles", "walls.restitution"]),
                         ["walls.restitution"])

    def test_fit_dimension_recovers_a_known_d_with_perfect_collapse(self):
        rng = np.random.default_rng(3)
        eps = np.repeat([0.9, 0.95, 0.98], 6)
        v = np.full(eps.size, 0.3)
        n_l = np.tile([1, 2, 4, 8, 16, 32], 3).astype(float)
        # Eq. 21 written out here (independent of tapdecay): alpha of Eq. 15 with eps -> eps^D and
        # the self-consistent n_r = ln(threshold) / (2 ln eps^D), gamma = 2 v / g.
        g, e = 9.81, eps ** 2.7
        n_r = np.log(1e-5) / (2 * np.log(e))
        tau = (2 * 0.3 / g) * e * (1 - e ** n_r) / (1 - e) / n_l + 2 * 0.3 / g
        fit = report.fit_dimension(eps, v, g, 1e-5, n_l, tau, 1e-3 * tau)
        self.assertAlmostEqual(fit["D"], 2.7, places=4)
        self.assertLess(fit["spread"], 1e-6)
        noisy = tau * (1 + 0.02 * rng.standard_normal(tau.size))
        fit = report.fit_dimension(eps, v, g, 1e-5, n_l, noisy, 0.02 * noisy)
        self.assertLess(abs(fit["D"] - 2.7), 4 * fit["D_err"])
        self.assertGreater(fit["spread"], 0.005)

    def test_lateral_columns_from_the_case_or_the_points(self):
        pts = {"_n": 2, "scene.width_x_over_d": np.array([10.0, 20.0])}
        case = '[scene]\ntype = "box3d"\nwidth_y_over_d = 5\n'
        nc, why = report.lateral_columns(case, pts, "box3d")
        np.testing.assert_allclose(nc, [50.0, 100.0])
        nc, why = report.lateral_columns(case, pts, "slot2d")  # L2 = d: width_y not used
        np.testing.assert_allclose(nc, [10.0, 20.0])
        nc, why = report.lateral_columns('[scene]\ntype = "box3d"\n', {"_n": 1}, "box3d")
        self.assertIsNone(nc)
        self.assertIn("no lateral size", why)


class Bootstrap(unittest.TestCase):
    def test_bootstrap_spread_follows_the_ensemble_noise(self):
        with tempfile.TemporaryDirectory() as d:
            quiet = os.path.join(d, "quiet.h5")
            noisy = os.path.join(d, "noisy.h5")
            synthetic.write_results(quiet, noise=0.002, seed=5)
            synthetic.write_results(noisy, noise=0.05, seed=5)
            s_q = report.bootstrap_betas(tdio.read_results(quiet, runs=(), fits=()), 40)[0]
            s_n = report.bootstrap_betas(tdio.read_results(noisy, runs=(), fits=()), 40)[0]
            self.assertTrue(s_q and set(s_q) == set(s_n))
            for s in s_q:
                self.assertLess(s_q[s], s_n[s])


class WholeReport(unittest.TestCase):
    def test_report_from_synthetic_sweeps(self):
        with tempfile.TemporaryDirectory() as d:
            os.makedirs(os.path.join(d, "runs", "fig2a"))
            res = os.path.join(d, "runs", "fig2a", "results.h5")
            synthetic.write_results(res)
            out = os.path.join(d, "out")
            report.main(["--out", out, "--runs-dir", os.path.join(d, "runs"),
                         "--bootstrap", "10"])
            with open(os.path.join(out, "report.md")) as fh:
                text = fh.read()
            self.assertIn(res, text)
            # the synthetic sweep has beta = 0.84 built in
            self.assertIn("| paper's beta = 0.84 +- 0.01 (DEM) | **holds** |", text)
            self.assertIn("slot2d: not available", text)
            self.assertIn("box3d: not available", text)
            self.assertIn("| 1/N law, beta = 1 (BSR) | **not available** |", text)
            self.assertTrue(os.path.exists(os.path.join(out, "beta_dem.png")))


if __name__ == "__main__":
    unittest.main()
