"""Tests of postprocess/plot_fig6.py (Fig. 6): the collapse-quality metric and the
Eq. 5 fit in N_L on synthetic data with known answers, and the whole script on synthetic box3d
sweeps (two sizes on one master curve, one shifted off it; one artefact run to be left out).

Run from this folder:  /usr/bin/python3 -m unittest -v test_fig6
(ctest runs it as postprocess.fig6).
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

import plot_fig6  # noqa: E402

ALPHA, BETA, GAMMA = 1.3, 1.5, 2.0


class Metric(unittest.TestCase):
    def test_perfect_collapse_has_zero_spread(self):
        n_l = np.array([1.0, 2.0, 4.0, 8.0])
        tau = plot_fig6.eq5(n_l, ALPHA, BETA, GAMMA)
        self.assertLess(plot_fig6.collapse_spread(n_l, tau, ALPHA, BETA, GAMMA), 1e-12)

    def test_spread_is_the_rms_deviation_in_units_of_y(self):
        n_l = np.array([1.0, 2.0, 4.0, 8.0])
        shift = np.array([0.05, -0.05, 0.05, -0.05])  # in units of y: tau shifted by shift*alpha
        tau = plot_fig6.eq5(n_l, ALPHA, BETA, GAMMA) + shift * ALPHA
        np.testing.assert_allclose(plot_fig6.collapse_residuals(n_l, tau, ALPHA, BETA, GAMMA),
                                   shift, atol=1e-12)
        self.assertAlmostEqual(plot_fig6.collapse_spread(n_l, tau, ALPHA, BETA, GAMMA), 0.05)

    def test_wrong_beta_is_seen(self):
        n_l = np.array([1.0, 2.0, 4.0, 8.0])
        tau = plot_fig6.eq5(n_l, ALPHA, 1.0, GAMMA)
        self.assertGreater(plot_fig6.collapse_spread(n_l, tau, ALPHA, BETA, GAMMA), 0.05)

    def test_departs(self):
        self.assertTrue(plot_fig6.departs(0.3, 0.1))
        self.assertFalse(plot_fig6.departs(0.1, 0.1))

    def test_fit_recovers_eq5(self):
        n_l = np.array([1.0, 2.0, 3.0, 4.0, 8.0])
        tau = plot_fig6.eq5(n_l, ALPHA, BETA, GAMMA)
        p, err, red = plot_fig6.fit_eq5(n_l, tau, 1e-3 * tau)
        np.testing.assert_allclose(p, (ALPHA, BETA, GAMMA), rtol=1e-5)


CASE = """[scene]
type = "box3d"
width_x_over_d = {L}
width_y_over_d = {L}
"""


def write_sweep(path, L, n_ls, offset=0.0, artefact=False):
    """A results.h5 with /runs (two members per N) on Eq. 5 in N_L, tau shifted by offset*alpha."""
    ns, tau, status = [], [], []
    for k, nl in enumerate(n_ls):
        for m in range(2):
            ns.append(nl * L * L)
            t = plot_fig6.eq5(nl, ALPHA, BETA, GAMMA) + offset * ALPHA + (m - 0.5) * 2e-3
            tau.append(2e-6 if (artefact and k == 0 and m == 1) else t)
            status.append("at_rest")
    with h5py.File(path, "w") as f:
        f.attrs["case"] = CASE.format(L=float(L))
        p = f.create_group("points")
        p.create_dataset("n_particles", data=np.array(sorted(set(ns)), dtype=float))
        r = f.create_group("runs")
        r.create_dataset("point", data=np.repeat(np.arange(len(n_ls)), 2))
        r.create_dataset("n_particles", data=np.array(ns, dtype=float))
        r.create_dataset("tau_r", data=np.array(tau))
        r.create_dataset("frequency", data=np.full(len(ns), 30.0))
        r.create_dataset("status", data=np.array(status, dtype=object),
                         dtype=h5py.string_dtype(encoding="utf-8"))


class Script(unittest.TestCase):
    def test_collapse_and_departure(self):
        with tempfile.TemporaryDirectory() as d:
            files = []
            for L, off, art in ((5, 0.3, False), (10, 0.0, True), (20, 0.0, False)):
                files.append(os.path.join(d, f"L{L}.h5"))
                write_sweep(files[-1], L, [1, 2, 4, 8], off, art)
            png = os.path.join(d, "fig6.png")
            self.assertEqual(plot_fig6.main(files + ["-o", png]), 0)
            self.assertTrue(os.path.getsize(png) > 0)
            with open(os.path.join(d, "fig6_fits.csv")) as fh:
                rows = {r["fit"]: r for r in csv.DictReader(fh)}
            ref = rows["joint L/d>=10"]
            self.assertAlmostEqual(float(ref["beta"]), BETA, delta=0.02)
            self.assertLess(float(ref["rms_residual"]), 0.01)
            self.assertEqual(rows["L/d=5"]["departs"], "True")
            self.assertEqual(rows["L/d=10"]["departs"], "False")
            self.assertEqual(rows["L/d=20"]["departs"], "False")
            with open(os.path.join(d, "fig6_points.csv")) as fh:
                pts = list(csv.DictReader(fh))
            first = [p for p in pts if p["L_over_d"] == "10.0" and p["N"] == "100"][0]
            self.assertEqual(first["n_members"], "1")  # the 2e-6 s artefact is left out


if __name__ == "__main__":
    unittest.main()
