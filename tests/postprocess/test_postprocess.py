"""Tests of the postprocess/ scripts on synthetic HDF5 files that follow the documented schema.

Run from this folder:  /usr/bin/python3 -m unittest -v test_postprocess
(ctest runs it as postprocess.unittest). Each script runs as a subprocess with /usr/bin/python3.
"""

import importlib
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
POST = os.path.join(REPO, "postprocess")
PYTHON = "/usr/bin/python3"
sys.path.insert(0, HERE)
sys.path.insert(0, POST)

import numpy as np  # noqa: E402

import synthetic  # noqa: E402

MIN_PNG_BYTES = 10_000


def run_script(name, *args, timeout=180):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([PYTHON, os.path.join(POST, name), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=env)


class ScriptTestCase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="tapdecay_post_")
        cls.tmp = cls._tmp.name

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def path(self, *parts):
        p = os.path.join(self.tmp, *parts)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        return p

    def assertOk(self, proc):
        self.assertEqual(proc.returncode, 0,
                         f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")

    def assertDataError(self, proc, *names):
        self.assertEqual(proc.returncode, 2,
                         f"expected exit 2, got {proc.returncode}\nstderr:\n{proc.stderr}")
        for name in names:
            self.assertIn(name, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)

    def assertPng(self, path):
        self.assertTrue(os.path.isfile(path), f"{path} was not written")
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG")
        self.assertGreater(os.path.getsize(path), MIN_PNG_BYTES, f"{path} is nearly empty")


class TestSchema(unittest.TestCase):
    """tdio reads the run record by the code's field table (tdschema.py)."""

    def test_required_summary_keys_are_record_fields(self):
        import tdio
        missing = [k for k in tdio.RUN_SUMMARY_KEYS if k not in tdio.RUN_FIELD_TYPES]
        self.assertEqual(missing, [])

    def test_summary_is_typed_by_the_table(self):
        import tdio
        typed = tdio.typed_summary({"n_particles": np.float64(10.0), "tau_r": np.float64(1.5),
                                    "status": b"at_rest".decode(), "unknown": 3})
        self.assertIsInstance(typed["n_particles"], int)
        self.assertIsInstance(typed["tau_r"], float)
        self.assertEqual(typed["status"], "at_rest")
        self.assertEqual(typed["unknown"], 3)


class TestHelp(ScriptTestCase):
    def test_help_of_each_script(self):
        for script in ("plot_run.py", "plot_sweep.py", "beta_table.py"):
            with self.subTest(script=script):
                proc = run_script(script, "--help")
                self.assertOk(proc)
                self.assertIn("usage:", proc.stdout)

    def test_shebang_and_executable(self):
        for script in ("plot_run.py", "plot_sweep.py", "beta_table.py"):
            with self.subTest(script=script):
                path = os.path.join(POST, script)
                with open(path) as f:
                    self.assertEqual(f.readline().strip(), "#!/usr/bin/python3")
                self.assertTrue(os.access(path, os.X_OK), f"{script} is not executable")


class TestPlotRun(ScriptTestCase):
    def test_at_rest_run(self):
        run = self.path("run", "run.h5")
        summary = synthetic.write_run(run, n=5)
        self.assertTrue(math.isfinite(summary["tau_r"]))
        out = self.path("run", "energy.png")
        proc = run_script("plot_run.py", run, "-o", out)
        self.assertOk(proc)
        self.assertPng(out)

    def test_default_output_beside_the_run(self):
        run = self.path("run_default", "tap.h5")
        synthetic.write_run(run, n=1, eps=0.95, ad=1.0)
        proc = run_script("plot_run.py", run)
        self.assertOk(proc)
        self.assertPng(self.path("run_default", "tap.png"))

    def test_not_at_rest_run(self):
        run = self.path("run_nr", "run.h5")
        summary = synthetic.write_run(run, n=3, at_rest=False)
        self.assertTrue(math.isnan(summary["tau_r"]))
        out = self.path("run_nr", "energy.png")
        self.assertOk(run_script("plot_run.py", run, "-o", out))
        self.assertPng(out)

    def test_without_optional_series(self):
        run = self.path("run_min", "run.h5")
        synthetic.write_run(run, n=2, drop=["/series/z_cm", "/rest_state", "/final_state"])
        out = self.path("run_min", "energy.png")
        self.assertOk(run_script("plot_run.py", run, "-o", out))
        self.assertPng(out)

    def test_missing_energy_dataset(self):
        run = self.path("run_bad", "run.h5")
        synthetic.write_run(run, n=2, drop=["/series/energy"])
        proc = run_script("plot_run.py", run, "-o", self.path("run_bad", "x.png"))
        self.assertDataError(proc, "/series/energy", run)
        self.assertFalse(os.path.exists(self.path("run_bad", "x.png")))

    def test_missing_summary_attribute(self):
        run = self.path("run_bad2", "run.h5")
        synthetic.write_run(run, n=2, drop=["@/summary:theory_tau_r_launch"])
        proc = run_script("plot_run.py", run, "-o", self.path("run_bad2", "x.png"))
        self.assertDataError(proc, "/summary", "theory_tau_r_launch")

    def test_missing_file(self):
        missing = self.path("nowhere", "absent.h5")
        self.assertDataError(run_script("plot_run.py", missing), missing)

    def test_not_an_hdf5_file(self):
        bad = self.path("junk", "junk.h5")
        with open(bad, "w") as f:
            f.write("not hdf5\n")
        self.assertDataError(run_script("plot_run.py", bad), bad, "HDF5")


class TestPlotSweep(ScriptTestCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.res_a = os.path.join(cls.tmp, "fig2a", "results.h5")
        cls.res_b = os.path.join(cls.tmp, "fig2b", "results.h5")
        os.makedirs(os.path.dirname(cls.res_a))
        os.makedirs(os.path.dirname(cls.res_b))
        synthetic.write_results(cls.res_a, sets=((0.98, 0.5), (0.98, 2.0), (0.98, 5.0)), seed=1)
        synthetic.write_results(cls.res_b, sets=((0.90, 2.0), (0.95, 2.0), (0.99, 2.0)),
                                ns=(1, 2, 4, 8, 16), members=1, seed=2)

    def test_all_figures(self):
        out = self.path("figs_all", "x")[:-2]
        proc = run_script("plot_sweep.py", self.res_a, self.res_b, "-o", out)
        self.assertOk(proc)
        for name in ("fig2a_fig2.png", "fig2b_fig2.png", "fig3.png", "fig4.png"):
            self.assertPng(os.path.join(out, name))
        self.assertEqual(sorted(os.listdir(out)),
                         ["fig2a_fig2.png", "fig2b_fig2.png", "fig3.png", "fig4.png"])

    def test_subset_and_new_outdir(self):
        out = os.path.join(self.tmp, "figs_subset", "deeper")
        proc = run_script("plot_sweep.py", self.res_a, "-o", out, "--figures", "fig2,fig4")
        self.assertOk(proc)
        self.assertEqual(sorted(os.listdir(out)), ["fig2a_fig2.png", "fig4.png"])

    def test_unknown_figure(self):
        proc = run_script("plot_sweep.py", self.res_a, "-o", self.tmp, "--figures", "fig9")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("fig9", proc.stderr)

    def test_missing_points_dataset(self):
        res = self.path("bad_points", "results.h5")
        synthetic.write_results(res, drop=["/points/theory_gamma_launch"])
        proc = run_script("plot_sweep.py", res, "-o", self.path("bad_points_out", "x")[:-2])
        self.assertDataError(proc, "/points/theory_gamma_launch", res)

    def test_missing_points_group(self):
        res = self.path("bad_group", "results.h5")
        synthetic.write_results(res, drop=["/points"])
        proc = run_script("plot_sweep.py", res, "-o", self.tmp)
        self.assertDataError(proc, "/points")

    def test_without_fits(self):
        res = self.path("nofits", "results.h5")
        synthetic.write_results(res, fits=False, swept="scene.n_particles,tap.amplitude_over_d")
        out = self.path("nofits_out", "x")[:-2]
        self.assertOk(run_script("plot_sweep.py", res, "-o", out, "--figures", "fig2,fig3"))
        self.assertPng(os.path.join(out, "nofits_fig2.png"))
        self.assertPng(os.path.join(out, "fig3.png"))
        proc = run_script("plot_sweep.py", res, "-o", out, "--figures", "fig4")
        self.assertDataError(proc, "--beta", "/fits")
        self.assertOk(run_script("plot_sweep.py", res, "-o", out, "--figures", "fig4",
                                 "--beta", "0.9"))
        self.assertPng(os.path.join(out, "fig4.png"))

    def test_same_folder_names_do_not_clash(self):
        r1 = self.path("one", "sweep", "results.h5")
        r2 = self.path("two", "sweep", "results.h5")
        synthetic.write_results(r1, sets=((0.98, 2.0),), seed=3)
        synthetic.write_results(r2, sets=((0.95, 2.0),), seed=4)
        out = self.path("clash_out", "x")[:-2]
        self.assertOk(run_script("plot_sweep.py", r1, r2, "-o", out, "--figures", "fig2"))
        self.assertEqual(sorted(os.listdir(out)), ["sweep-1_fig2.png", "sweep-2_fig2.png"])


class TestBetaTable(ScriptTestCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.res_a = os.path.join(cls.tmp, "fig2a", "results.h5")
        cls.res_b = os.path.join(cls.tmp, "fig2b", "results.h5")
        os.makedirs(os.path.dirname(cls.res_a))
        os.makedirs(os.path.dirname(cls.res_b))
        cls.fits_a = synthetic.write_results(cls.res_a, sets=((0.98, 1.0), (0.98, 2.0)), seed=5)
        cls.fits_b = synthetic.write_results(cls.res_b, sets=((0.92, 2.0), (0.96, 2.0)), seed=6)
        cls.bt = importlib.import_module("beta_table")

    def test_plain_table(self):
        proc = run_script("beta_table.py", self.res_a, self.res_b)
        self.assertOk(proc)
        lines = proc.stdout.splitlines()
        for tag, fits in (("fig2a", self.fits_a), ("fig2b", self.fits_b)):
            for row in fits:
                expect = self.bt.fmt_pm(row["beta"], row["beta_err"])
                hits = [l for l in lines if row["label"] in l and l.startswith(tag)]
                self.assertEqual(len(hits), 1, f"no single row for {tag} {row['label']}")
                self.assertIn(expect, hits[0])
        betas = np.array([r["beta"] for r in self.fits_a + self.fits_b])
        mean = self.bt.fmt_pm(betas.mean(), betas.std(ddof=1) / math.sqrt(betas.size))
        self.assertIn(mean, proc.stdout)
        self.assertIn("0.840 +- 0.010", proc.stdout)
        self.assertRegex(proc.stdout, r"difference from the paper's 0\.840 \+- 0\.010\s+[+-]\d")
        self.assertIn("joint fit of fig2a", proc.stdout)
        self.assertIn("joint fit of fig2b", proc.stdout)

    def test_markdown_table(self):
        proc = run_script("beta_table.py", self.res_a, "--markdown")
        self.assertOk(proc)
        table = [l for l in proc.stdout.splitlines() if l.startswith("|")]
        self.assertEqual(len(table), 2 + len(self.fits_a))
        self.assertRegex(table[1], r"^\|(-+:?\|)+$")
        for row in self.fits_a:
            self.assertTrue(any(self.bt.fmt_pm(row["beta"], row["beta_err"], " ± ") in l
                                for l in table))
        self.assertIn("0.840 ± 0.010", proc.stdout)

    def test_theory_columns_match_points(self):
        proc = run_script("beta_table.py", self.res_a)
        self.assertOk(proc)
        eps, ad = 0.98, 2.0
        v_peak = 2 * math.pi * synthetic.FREQ * ad * synthetic.D
        alpha, gamma, _ = synthetic.theory(eps, v_peak, 1)
        line = next(l for l in proc.stdout.splitlines() if "A/d=2" in l)
        self.assertIn(f"{alpha:.4g}", line)
        self.assertIn(f"{gamma:.4g}", line)

    def test_missing_fits(self):
        res = self.path("nofits", "results.h5")
        synthetic.write_results(res, fits=False)
        self.assertDataError(run_script("beta_table.py", res), "/fits", res)

    def test_missing_fit_column(self):
        res = self.path("nobetaerr", "results.h5")
        synthetic.write_results(res, drop=["/fits/beta_err"])
        self.assertDataError(run_script("beta_table.py", res), "/fits/beta_err")


class TestLibrary(unittest.TestCase):
    """The loader and the analysis helpers, in-process."""

    @classmethod
    def setUpClass(cls):
        cls._tmp = tempfile.TemporaryDirectory(prefix="tapdecay_lib_")
        cls.res = os.path.join(cls._tmp.name, "results.h5")
        cls.fits = synthetic.write_results(cls.res)
        cls.run_path = os.path.join(cls._tmp.name, "run.h5")
        synthetic.write_run(cls.run_path, n=4)
        cls.tdio = importlib.import_module("tdio")
        cls.ps = importlib.import_module("plot_sweep")

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def test_read_results(self):
        res = self.tdio.read_results(self.res, points=("set",), runs=("status",), fits=("beta",))
        runs = res["runs"]
        self.assertIsInstance(runs["status"][0], str)
        self.assertEqual(set(runs["status"]), {"at_rest", "not_at_rest", "failed"})
        self.assertEqual(runs["_n"], len(runs["tau_r"]))
        self.assertEqual(res["fits"]["_attrs"]["paper_beta"], 0.84)
        self.assertEqual(self.tdio.swept_keys(res)[0], "scene.n_particles")
        self.assertEqual([r["label"] for r in self.tdio.fit_rows(res)],
                         [r["label"] for r in self.fits])

    def test_read_run(self):
        run = self.tdio.read_run(self.run_path, states=True)
        self.assertEqual(run["attrs"]["status"], "at_rest")
        self.assertEqual(run["summary"]["n_particles"], 4)
        self.assertEqual(run["series"]["contacts"].dtype, np.int32)
        self.assertEqual(len(run["rest_state"]["z"]), 4)

    def test_missing_column_message(self):
        with self.assertRaises(self.tdio.TdioError) as ctx:
            self.tdio.read_results(self.res, points=("set", "no_such_column"))
        self.assertIn("/points/no_such_column", str(ctx.exception))

    def test_combine_betas(self):
        res = self.tdio.read_results(self.res, fits=())
        comb = self.tdio.combine_betas([res, res])
        betas = np.array([r["beta"] for r in self.fits] * 2)
        self.assertAlmostEqual(comb["mean"], betas.mean())
        self.assertAlmostEqual(comb["sem"], betas.std(ddof=1) / math.sqrt(betas.size))
        self.assertEqual(comb["n"], betas.size)

    def test_points_at_or_below_gamma_are_counted(self):
        rows = {"n_particles": np.array([1.0, 2.0, 4.0, 8.0]),
                "tau_r_mean": np.array([3.0, 2.0, 1.0, np.nan]),
                "tau_r_sem": np.array([0.1, 0.1, 0.1, 0.1]),
                "n_at_rest": np.array([1, 1, 1, 0]), "n_members": np.array([1, 1, 1, 1]),
                "theory_alpha": np.full(4, 2.0), "theory_gamma": np.full(4, 1.5)}
        ds = self.ps.DataSet(0, "t", 0, "x", rows, 0)
        n, y, yerr, pos, dropped, no_rest = self.ps.rescaled(ds, "theory_alpha", "theory_gamma")
        self.assertEqual(list(pos), [True, True, False, False])
        self.assertEqual(dropped, 1)
        self.assertEqual(no_rest, 1)
        np.testing.assert_allclose(y[:2], [0.75, 0.25])
        np.testing.assert_allclose(yerr[:2], [0.05, 0.05])

    def test_collapse_panels_show_every_point(self):
        # Both panels share one y axis: its range must hold the points of both (regression: the
        # second panel's range used to replace the first's).
        res = self.tdio.read_results(self.res, points=(), fits=())
        sets = self.ps.build_sets([res], ["r"])
        beta = dict(self.tdio.combine_betas([res]), source="fits")
        out = os.path.join(self._tmp.name, "fig4.png")
        lo, hi = self.ps.fig4(sets, beta, out)
        for ak, gk in (("theory_alpha", "theory_gamma"),
                       ("theory_alpha_launch", "theory_gamma_launch")):
            for ds in sets:
                _, y, _, pos, _, _ = self.ps.rescaled(ds, ak, gk, 1.0 / beta["mean"])
                self.assertTrue(np.all((y[pos] > lo) & (y[pos] < hi)), f"{ak}: {y[pos]}")

    def test_fmt_pm(self):
        bt = importlib.import_module("beta_table")
        self.assertEqual(bt.fmt_pm(0.8437, 0.0123), "0.844 +- 0.012")
        self.assertEqual(bt.fmt_pm(21.95, 0.19), "21.95 +- 0.19")
        self.assertEqual(bt.fmt_pm(107.2, 12.0), "107 +- 12")
        self.assertEqual(bt.fmt_pm(0.5, float("nan")), "0.5")
        self.assertTrue(re.match(r"[+-]1\.0 sigma", bt.fmt_sigma(bt.sigma_diff(0.83, 0.0, 0.84,
                                                                               0.01))))


if __name__ == "__main__":
    unittest.main()
