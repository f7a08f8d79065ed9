"""Tests of postprocess/compare.py (the engines' comparison metrics) and postprocess/calibrate.py
(the one-parameter kernel calibration) on synthetic data with known answers (docs/bridge.md).

Run from this folder:  /usr/bin/python3 -m unittest -v test_compare
(ctest runs it as postprocess.compare).
"""

import math
import os
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
POST = os.path.join(os.path.dirname(os.path.dirname(HERE)), "postprocess")
sys.path.insert(0, POST)

import calibrate  # noqa: E402
import compare  # noqa: E402
import tdio  # noqa: E402

THR = 1e-5
F = 30.0
T_TAP = 0.5 / F


def exp_run(k, t_end=None, e0=2.0, dt=1e-3, **summary):
    """A synthetic run: E = E0 exp(-k (t - t_tap)) after the tap (E0 during it), at rest when
    E/E0 reaches THR (tau_r = t_tap + ln(1/THR)/k) unless t_end cuts it short."""
    tau = T_TAP + math.log(1.0 / THR) / k
    end = tau if t_end is None else t_end
    t = np.arange(0.0, end + dt / 2, dt)
    E = e0 * np.exp(-k * np.maximum(t - T_TAP, 0.0))
    at_rest = t_end is None or t_end >= tau
    s = {"e0": e0, "threshold": THR, "tau_r": tau if at_rest else float("nan"), "frequency": F,
         "e_max": e0, "launch_velocity": 1.0, "v_peak": 1.0}
    s.update(summary)
    return {"path": "synthetic", "engine": "x", "t": t, "E": E, "e0": e0, "threshold": THR,
            "tau_r": s["tau_r"], "at_rest": at_rest, "summary": s}


class Metrics(unittest.TestCase):
    def test_clipped_ln_energy(self):
        ln = compare.clipped_ln_energy(np.array([2.0, 1.0, 0.0, -1.0]), 2.0, THR)
        np.testing.assert_allclose(ln, [0.0, math.log(0.5), math.log(THR), math.log(THR)])

    def test_decay_rate_of_an_exponential_is_its_rate(self):
        r = exp_run(3.0)
        t, rate = compare.decay_rate(r["t"], r["E"], r["e0"], THR, 0.05, t_end=2.0)
        sel = t > T_TAP + 0.05
        np.testing.assert_allclose(rate[sel], 3.0, rtol=1e-6)

    def test_decay_rate_is_zero_at_rest_and_needs_a_window(self):
        r = exp_run(3.0, t_end=8.0)
        r["E"][r["t"] > r["tau_r"]] = 0.0
        t, rate = compare.decay_rate(r["t"], r["E"], r["e0"], THR, 0.05)
        self.assertTrue(np.all(np.abs(rate[t > r["tau_r"] + 0.05]) < 1e-9))
        self.assertEqual(compare.decay_rate(r["t"], r["E"], 1.0, THR, 0.0)[0].size, 0)

    def test_rel_l2_of_two_exponentials_is_the_relative_rate_difference(self):
        # ln E_a = -k_a s, ln E_b = -k_b s (s = t - t_tap) on a window where neither is clipped:
        # ||(k_b - k_a) s|| / ||k_a s|| = |k_b - k_a| / k_a exactly.
        a, b = exp_run(2.0), exp_run(2.5)
        window = (T_TAP, T_TAP + 3.0)
        self.assertAlmostEqual(compare.rel_l2_ln_energy(a, b, window), 0.25, places=6)
        self.assertAlmostEqual(compare.rel_l2_ln_energy(a, a), 0.0, places=12)

    def test_common_window_runs_to_the_later_rest_and_holds_the_floor(self):
        a, b = exp_run(1.0), exp_run(4.0)
        t0, T = compare.common_window(a, b)
        self.assertAlmostEqual(t0, T_TAP)
        self.assertAlmostEqual(T, a["tau_r"])
        # b rests early: held at ln(THR) after its end. Analytic: L = ln(1/THR), s in [0, L]
        # (k_a = 1), lb = -4 s up to L/4, then -L. ||lb - la||^2 / ||la||^2 over s in [0, L]:
        L = math.log(1.0 / THR)
        num = (9 * (L / 4) ** 3 / 3) + ((L - L) ** 3 - (L - L / 4) ** 3) / -3
        den = L ** 3 / 3
        self.assertAlmostEqual(compare.rel_l2_ln_energy(a, b), math.sqrt(num / den), places=3)

    def test_a_run_not_at_rest_caps_the_window(self):
        a, b = exp_run(1.0), exp_run(1.0, t_end=2.0)
        self.assertAlmostEqual(compare.common_window(a, b)[1], b["t"][-1])
        self.assertAlmostEqual(compare.rel_l2_ln_energy(a, b), 0.0, places=12)

    def test_difference_table(self):
        a = exp_run(2.0, e_max=6.0, launch_velocity=1.5, v_peak=1.0)
        b = exp_run(2.5, e_max=3.0, launch_velocity=1.2, v_peak=1.0)
        rows = {r[0].split(" on ")[0]: r for r in compare.difference_table(a, b)}
        self.assertAlmostEqual(rows["E_max/E0"][1], 3.0)
        self.assertAlmostEqual(rows["E_max/E0"][4], -0.5)
        self.assertAlmostEqual(rows["launch speed (m/s)"][3], -0.3)
        self.assertAlmostEqual(rows["tau_r (s)"][3], b["tau_r"] - a["tau_r"])
        self.assertGreater(rows["rel. L2 of ln E"][3], 0.1)
        self.assertIn("| tau_r (s) |", compare.table_markdown(compare.difference_table(a, b)))


class Density(unittest.TestCase):
    def test_lagrangian_density_keeps_the_mass_and_is_uniform_inside(self):
        h, m = 2.5e-3, 2e-4
        z = 0.01 + h * (np.arange(8) + 0.5)
        edges = np.linspace(0.0, 0.04, 161)
        rho = compare.lagrangian_density(z, np.full(8, m), edges)
        self.assertAlmostEqual(float(np.sum(rho * np.diff(edges))), 8 * m, places=15)
        mid = 0.5 * (edges[1:] + edges[:-1])
        inside = (mid > z[0]) & (mid < z[-1])
        np.testing.assert_allclose(rho[inside], m / h, rtol=1e-9)
        outside = (mid < 0.01 - 1e-9) | (mid > 0.03 + 1e-9)
        self.assertLess(float(np.max(np.abs(rho[outside]))), 1e-9 * m / h)

    def test_extend_edges_keeps_the_spacing_and_pads_with_zeros(self):
        edges = np.linspace(0.0, 1.0, 11)
        rho = np.ones((3, 10))
        e2, r2 = compare.extend_edges(edges, rho, 1.25)
        np.testing.assert_allclose(e2[-4:], [1.0, 1.1, 1.2, 1.3])
        self.assertEqual(r2.shape, (3, 13))
        self.assertEqual(float(r2[:, 10:].sum()), 0.0)
        self.assertIs(compare.extend_edges(edges, rho, 0.5)[0], edges)

    def test_missing_groups_are_reported(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "empty.h5")
            with h5py.File(path, "w") as f:
                f.create_group("series")
            with self.assertRaises(tdio.TdioError):
                compare.read_cg_density(path)
            with self.assertRaises(tdio.TdioError):
                compare.read_bsr_density(path, np.linspace(0, 1, 5))


class FakeRunner:
    """DEM: E ~ exp(-k_N t), k_N = 2/N + 1. BSR with parameter p: k = (p / P0) k_N, so the
    objective is 0 at p = P0 for every N (the known answer)."""

    P0 = 3.0e-6
    param, target, case, sets = "viscosity", "kernel", "synthetic", []

    def __init__(self):
        self.calls = 0

    def errors(self, n, p):
        self.calls += 1
        k = 2.0 / n + 1.0
        a, b = exp_run(k), exp_run(k * p / self.P0)
        return {"n": n, "param": p, "rel_l2_lnE": compare.rel_l2_ln_energy(a, b),
                "tau_r_dem": a["tau_r"], "tau_r_bsr": b["tau_r"],
                "tau_r_rel_err": b["tau_r"] / a["tau_r"] - 1, "dem_file": "", "bsr_file": ""}


class Calibration(unittest.TestCase):
    def test_fit_scalar_finds_a_known_minimum_in_log_space(self):
        p0 = 4.2e-7
        p, fval, hist = calibrate.fit_scalar(lambda p: (math.log10(p / p0)) ** 2, 1e-9, 1e-4, 6,
                                             xatol=1e-4)
        self.assertAlmostEqual(math.log10(p), math.log10(p0), places=3)
        self.assertLess(len(hist), 40)

    def test_fit_scalar_skips_nan(self):
        p, _, _ = calibrate.fit_scalar(lambda p: float("nan") if p > 1 else (p - 0.3) ** 2,
                                       0.0, 2.0, 9, log=False, xatol=1e-5)
        self.assertAlmostEqual(p, 0.3, places=3)

    def test_calibration_recovers_the_parameter_and_validates(self):
        runner = FakeRunner()
        res = calibrate.calibrate(runner, [2, 4, 6], [3, 5, 8], 1e-8, 1e-4, 5)
        self.assertAlmostEqual(math.log10(res["best"]), math.log10(FakeRunner.P0), delta=0.01)
        self.assertLess(res["train_objective"], 0.03)
        self.assertLess(res["validate_objective"], 0.03)
        self.assertEqual([e["n"] for e in res["validate"]], [3, 5, 8])

    def test_calibration_on_tau_r_recovers_the_parameter(self):
        res = calibrate.calibrate(FakeRunner(), [2, 4], [3], 1e-8, 1e-4, 5, "tau_r")
        self.assertAlmostEqual(math.log10(res["best"]), math.log10(FakeRunner.P0), delta=0.01)
        self.assertEqual(res["objective"], "tau_r")
        stats = calibrate.summary_errors(res)
        self.assertLess(stats["validate_tau"], 0.03)
        self.assertLess(stats["validate_l2"], 0.03)


class CommandLine(unittest.TestCase):
    """compare.py as a subprocess on synthetic run and results files (synthetic.py)."""

    def run_cli(self, *args):
        import subprocess
        return subprocess.run([sys.executable, os.path.join(POST, "compare.py"), *args],
                              capture_output=True, text=True,
                              env=dict(os.environ, MPLBACKEND="Agg"))

    def test_runs_and_sweeps(self):
        sys.path.insert(0, HERE)
        import synthetic
        with tempfile.TemporaryDirectory() as d:
            a, b = os.path.join(d, "a.h5"), os.path.join(d, "b.h5")
            synthetic.write_run(a, n=5)
            synthetic.write_run(b, n=8)
            p = self.run_cli("runs", a, b, "-o", d)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertIn("| tau_r (s) |", p.stdout)
            self.assertGreater(os.path.getsize(os.path.join(d, "compare_energy.png")), 10000)
            with open(os.path.join(d, "compare_table.csv")) as fh:
                self.assertEqual(len(fh.read().strip().splitlines()), 6)
            r = os.path.join(d, "results.h5")
            synthetic.write_results(r)
            p = self.run_cli("sweeps", r, r, "-o", d)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertTrue(os.path.exists(os.path.join(d, "compare_sweeps.png")))
            p = self.run_cli("runs", a, os.path.join(d, "missing.h5"))
            self.assertEqual(p.returncode, 2)
            self.assertIn("no such file", p.stderr)


class Figures(unittest.TestCase):
    def test_plot_runs_writes_a_png(self):
        with tempfile.TemporaryDirectory() as d:
            png = os.path.join(d, "e.png")
            compare.plot_runs([exp_run(2.0), exp_run(3.0)], ["a", "b"], png)
            self.assertGreater(os.path.getsize(png), 1000)


if __name__ == "__main__":
    unittest.main()
