"""Tests of postprocess/tdtheory.py, the bridge to tapdecay's C++ theory: the formulas evaluated
through `tapdecay theory --eval` against closed forms written out here, the Eq. 5 fit through
`tapdecay fit` on data of known parameters, and `tapdecay theory --json` for each waveform (the
theory's v_peak follows tap.waveform).

Run from this folder:  /usr/bin/python3 -m unittest -v test_tdtheory
(ctest runs it as postprocess.tdtheory; TAPDECAY names the binary).
"""

import math
import os
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
POST = os.path.join(os.path.dirname(os.path.dirname(HERE)), "postprocess")
sys.path.insert(0, POST)

import tdtheory  # noqa: E402

G, F, A = 9.81, 30.0, 0.01  # the quickstart tap: f = 30 Hz, A = 2 d = 0.01 m


def closed_alpha(eps, v0, g, threshold):
    """Eq. 15 with n_r = ln(threshold)/(2 ln eps) (Eq. 11), written out independently."""
    n_r = math.log(threshold) / (2 * math.log(eps))
    return (2 * v0 / g) * eps * (1 - eps ** n_r) / (1 - eps)


class Formulas(unittest.TestCase):
    def test_against_closed_forms(self):
        eps = np.array([0.5, 0.9, 0.98])
        got = tdtheory.alpha_self_consistent(eps, 1.2, G, 1e-5)
        want = [closed_alpha(e, 1.2, G, 1e-5) for e in eps]
        np.testing.assert_allclose(got, want, rtol=1e-13)
        self.assertEqual(got.shape, (3,))
        self.assertAlmostEqual(tdtheory.gamma_launch(4.905, G), 1.0, places=15)
        np.testing.assert_allclose(tdtheory.rest_time_model([1.0, 4.0], 2.0, 0.5, 0.25),
                                   [2.25, 1.25], rtol=1e-15)
        x = 0.05 * 0.001 ** (1 / 3)
        self.assertAlmostEqual(tdtheory.friction_factor(0.001, 1 / 3, 1 / 20), (1 - x) / (1 + x),
                               places=14)
        r = tdtheory.wall_collision_ratio(1.0, 10.0, 0.6)  # Eq. 26: 1/(3 sqrt 2 * 10 * 0.6)
        self.assertAlmostEqual(r, 1 / (3 * math.sqrt(2) * 6.0), places=15)
        self.assertAlmostEqual(tdtheory.restitution_with_walls(0.9, 0.5, r),
                               (0.9 + r * 0.5) / (1 + r), places=15)

    def test_out_of_range_is_nan_and_many_values_pass(self):
        self.assertTrue(math.isnan(tdtheory.alpha(1.5, 1.0, G, 2.0)))
        eps = np.linspace(0.5, 0.99, 2500)  # more than one round trip
        np.testing.assert_allclose(tdtheory.alpha_self_consistent(eps, 1.0, G, 1e-5),
                                   [closed_alpha(e, 1.0, G, 1e-5) for e in eps], rtol=1e-12)
        with self.assertRaises(ValueError):
            tdtheory.evaluate("no_such_formula", 1.0)


class Fit(unittest.TestCase):
    def test_recovers_known_parameters(self):
        n = np.array([1.0, 2, 3, 5, 8, 13, 20])
        sets = [(n, 2.0 / n ** 0.84 + 0.4, 1e-3), (n, 5.0 / n + 1.0, 1e-3)]
        f = tdtheory.fit_rest_time(sets)
        for fit, truth in zip(f, ((2.0, 0.84, 0.4), (5.0, 1.0, 1.0))):
            self.assertTrue(fit["converged"], fit["message"])
            np.testing.assert_allclose([fit["alpha"], fit["beta"], fit["gamma"]], truth, rtol=1e-6)
            self.assertEqual(fit["dof"], 4)

    def test_too_few_points_give_nan(self):
        f = tdtheory.fit_rest_time([([1.0, 2.0, 3.0], [3.0, 2.0, 1.5], [0.1, 0.1, 0.1])])[0]
        self.assertFalse(f["converged"])
        self.assertTrue(math.isnan(f["beta"]))


class Predictions(unittest.TestCase):
    def test_v_peak_and_rest_time_follow_the_waveform(self):
        # quickstart: N = 10, eps = 0.98; v_peak = 2 pi f A (half-sine, launch), pi f A (raised cos.)
        for waveform, v in (("half_sine", 2 * math.pi * F * A), ("raised_cosine", math.pi * F * A),
                            ("launch_velocity", 2 * math.pi * F * A)):
            p = tdtheory.predictions(sets=[f"tap.waveform={waveform}", "scene.n_particles=10"],
                                     n=[1, 10])
            self.assertEqual(p["waveform"], waveform)
            self.assertAlmostEqual(p["v_peak"], v, places=14)
            self.assertAlmostEqual(p["gamma"], 2 * v / G, places=14)
            tau = closed_alpha(0.98, v, G, 1e-5) / 10 + 2 * v / G
            self.assertAlmostEqual(p["rest_times"][1]["tau_r"], tau, places=12)
            self.assertEqual(p["walls"]["collision_ratio"], None)
        rc = tdtheory.predictions(sets=["tap.waveform=raised_cosine"], n=[10])
        self.assertAlmostEqual(rc["rest_times"][0]["tau_r"], 1.130686, places=6)


if __name__ == "__main__":
    unittest.main()
