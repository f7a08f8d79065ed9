"""Tests of postprocess/report.py (docs/bridge.md, "The verdict report"): the verdict rules (z
against 2 and 3 combined sigma; when an Eq. 5 fit counts, on synthetic sweeps with a known law),
the eps^D fit and the ensemble bootstrap on synthetic data with known answers, and the whole report on the synthetic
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
        # 7 sigma, 7 % off: fails, whatever the relative size (no "holds approximately")
        v, z = report.verdict(0.93, 0.01, 1.0)
        self.assertEqual(v, "fails")
        self.assertAlmostEqual(z, -7.0)
        self.assertEqual(report.verdict(0.75, 0.01, 1.0)[0], "fails")
        v, z = report.verdict(0.82, 0.01, 0.84, 0.01)
        self.assertEqual(v, "holds")
        self.assertAlmostEqual(z, -0.02 / math.sqrt(2e-4))
        # between 2 and 3 combined sigma: marginal, with its z; sqrt(0.006^2 + 0.008^2) = 0.01
        self.assertEqual(report.verdict(0.816, 0.006, 0.84, 0.008)[0], "marginal (2.4 sigma)")
        self.assertEqual(report.verdict(0.8699, 0.006, 0.84, 0.008)[0], "marginal (3.0 sigma)")
        self.assertEqual(report.verdict(0.8705, 0.006, 0.84, 0.008)[0], "fails")
        self.assertEqual(report.verdict(0.41, 0.24, 0.84, 0.01)[0], "inconclusive")
        self.assertEqual(report.verdict(float("nan"), 0.1, 1.0)[0], "not available")
        self.assertEqual(report.verdict(0.9, float("nan"), 1.0)[0], "not available")

    def test_evidence_prints_the_numbers(self):
        v, z = report.verdict(0.7585, 0.0054, 0.84, 0.01)
        text = report.evidence("beta", 0.7585, 0.0054, 0.84, 0.01, z)
        self.assertEqual(v, "fails")
        self.assertIn("0.7585 +- 0.0054 against 0.84 +- 0.01", text)
        self.assertIn("-7.2 sigma", text)
        self.assertIn(f"combined sigma {math.hypot(0.0054, 0.01):.4g}", text)


def one_set_sweep(path, tau_of, ns=(1, 2, 3, 4, 6, 8, 12, 16, 20), noise=0.01, seed=11,
                  sets=((0.95, 2.0), (0.97, 2.0), (0.98, 2.0))):
    """A synthetic sweep fitted by tapdecay's own Eq. 5 fitter; no failed members."""
    synthetic.write_results(path, sets=sets, ns=ns, members=5, noise=noise, seed=seed,
                            tau_of=tau_of, fitter="tapdecay", failures=False)
    return tdio.read_results(path, points=("n_particles", "tau_r_mean"), runs=(), fits=())


def genuine(n, al, gl):
    return 0.6 * al / n ** 0.84 + gl


class EnergyDistance(unittest.TestCase):
    """The E(t) verdict of one engines' comparison: rel. L2 of ln E <= 0.3 holds, above fails,
    read from compare.py's compare_table.csv; no table, no verdict."""

    def write_table(self, d, l2):
        with open(os.path.join(d, "compare_table.csv"), "w") as fh:
            fh.write("quantity,a,b,b_minus_a,relative\n"
                     "tau_r (s),1.5,1.45,-0.05,-0.033\n"
                     f"\"rel. L2 of ln E on [0.0167, 1.5] s\",nan,nan,{l2!r},nan\n")

    def test_bound(self):
        with tempfile.TemporaryDirectory() as d:
            self.assertEqual(report.energy_distance_verdict(d), [])
            for l2, v in ((0.25, "holds"), (0.3, "holds"), (0.31, "fails"), (4.98, "fails")):
                self.write_table(d, l2)
                (claim, got, ev), = report.energy_distance_verdict(d)
                self.assertEqual(got, v, l2)
                self.assertIn(f"{l2:.4f}", ev)


class FitGate(unittest.TestCase):
    """Each synthetic sweep gets the verdict of the rules (report.RULES), for the right reason."""

    def gate(self, res):
        est = report.beta_estimate([res], ["s"], 0)
        return est, [r["reasons"] for r in est["rows"]]

    def run_case(self, tau_of, **kw):
        with tempfile.TemporaryDirectory() as d:
            return self.gate(one_set_sweep(os.path.join(d, "r.h5"), tau_of, **kw))

    def test_genuine_1_over_n_law_counts_and_holds(self):
        est, reasons = self.run_case(genuine)
        self.assertEqual(reasons, [[], [], []])
        self.assertEqual(est["n_sets"], 3)
        rows = report.beta_verdicts("DEM", est, ["r.h5"])
        self.assertEqual(rows[1][1], "holds", rows[1][2])   # paper's 0.84
        self.assertEqual(rows[0][1], "fails", rows[0][2])   # beta = 1
        self.assertIn("sigma", rows[1][2])

    def test_rising_tau_is_no_law(self):
        est, reasons = self.run_case(lambda n, al, gl: gl * (1 + 0.05 * n))
        self.assertEqual(est["n_sets"], 0)
        for r in reasons:
            self.assertTrue(any("rises with N" in x for x in r), r)
        rows = report.beta_verdicts("BSR", est, ["r.h5"])
        self.assertEqual([v for _, v, _ in rows], [report.NO_LAW] * 2)
        self.assertIn("rises with N", rows[0][2])

    def test_negative_alpha_is_no_law_even_with_beta_at_the_papers_value(self):
        # tau_r = gamma - a/N^0.84, a > 0: the fit finds beta = 0.84 with alpha < 0 (as the
        # density_aware continuum sweep did, once judged "holds")
        est, reasons = self.run_case(lambda n, al, gl: 2 * gl - 0.3 * gl / n ** 0.84, noise=0.002)
        for row, r in zip(est["rows"], reasons):
            self.assertLess(row["alpha"], 0)
            self.assertAlmostEqual(row["beta"], 0.84, delta=0.1)
            self.assertTrue(any(x.startswith("alpha = -") for x in r), r)
        self.assertEqual(report.beta_verdicts("BSR", est, [])[1][1], report.NO_LAW)

    def test_seven_sigma_offset_fails(self):
        # beta = 0.78 built in (fitted ~0.76, within 10 % of 0.84), many sigma: fails (was "holds
        # approximately")
        est, reasons = self.run_case(lambda n, al, gl: 0.6 * al / n ** 0.78 + gl, noise=0.003)
        self.assertEqual(reasons, [[], [], []])
        c, v, ev = report.beta_verdicts("DEM", est, [])[1]
        z = (est["mean"] - 0.84) / math.hypot(est["total"], 0.01)
        self.assertLess(z, -3)
        self.assertLess(abs(est["mean"] - 0.84), 0.1 * 0.84)
        self.assertEqual(v, "fails", ev)
        self.assertIn(f"{z:+.1f} sigma", ev)

    def test_too_few_n_values_is_no_law(self):
        est, reasons = self.run_case(genuine, ns=(1, 2, 4, 8, 16))
        for r in reasons:
            self.assertIn("5 N values (< 8)", r)
        self.assertEqual(report.beta_verdicts("DEM", est, [])[0][1], report.NO_LAW)

    def test_chi2_too_large_is_no_law(self):
        # a 5 % wiggle common to all members of a point: far outside the ensemble sem
        est, reasons = self.run_case(lambda n, al, gl: genuine(n, al, gl) * (1 + 0.05 * math.sin(n)),
                                     noise=0.002)
        for row, r in zip(est["rows"], reasons):
            self.assertGreater(row["chi2"], 5)
            self.assertTrue(any(x.startswith("reduced chi^2") for x in r), r)
        self.assertEqual(report.beta_verdicts("DEM", est, [])[1][1], report.NO_LAW)

    def test_a_set_that_does_not_count_is_left_out_of_the_mean(self):
        with tempfile.TemporaryDirectory() as d:
            good = one_set_sweep(os.path.join(d, "a.h5"), genuine, sets=((0.95, 2.0),))
            bad = one_set_sweep(os.path.join(d, "b.h5"), lambda n, al, gl: gl * (1 + 0.05 * n),
                                sets=((0.97, 2.0),))
            est = report.beta_estimate([good, bad], ["a", "b"], 0)
        self.assertEqual(est["n_sets"], 1)
        self.assertAlmostEqual(est["mean"], est["rows"][0]["beta"])
        self.assertIn("1 set(s) left out", report.beta_verdicts("DEM", est, [])[1][2])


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
            self.assertIn("## The verdict rules", text)
            self.assertNotIn("approximately", text)
            self.assertIn("slot2d: not available", text)
            self.assertIn("box3d: not available", text)
            self.assertIn("| 1/N law, beta = 1 (BSR) | **not available** |", text)
            self.assertTrue(os.path.exists(os.path.join(out, "beta_dem.png")))

    def test_a_rising_continuum_sweep_gets_no_law_in_the_report(self):
        # tau_r = 2 gamma - 0.3 gamma/N^0.84: rising with N, fitted with beta ~ 0.84 and alpha < 0
        # (a continuum sweep like this was once judged "paper's beta = 0.84: holds")
        with tempfile.TemporaryDirectory() as d:
            dem, bsr = os.path.join(d, "dem.h5"), os.path.join(d, "bsr.h5")
            synthetic.write_results(dem)
            one_set_sweep(bsr, lambda n, al, gl: 2 * gl - 0.3 * gl / n ** 0.84, noise=0.002)
            out = os.path.join(d, "out")
            report.main(["--out", out, "--runs-dir", d, "--dem", dem, "--bsr", bsr,
                         "--eps-d", "--bootstrap", "5"])
            with open(os.path.join(out, "report.md")) as fh:
                text = fh.read()
        row = next(line for line in text.splitlines()
                   if line.startswith("| paper's beta = 0.84 +- 0.01 (BSR"))
        self.assertIn(f"**{report.NO_LAW}**", row)
        self.assertIn("rises with N", row)
        self.assertIn("alpha = -", row)
        self.assertIn("| paper's beta = 0.84 +- 0.01 (DEM) | **holds** |", text)


if __name__ == "__main__":
    unittest.main()
