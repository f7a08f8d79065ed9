"""Tests of postprocess/plot_cg.py on a synthetic /coarse_grain group (docs/output.md).

Run from this folder:  /usr/bin/python3 -m unittest -v test_plot_cg
(ctest runs it as postprocess.plot_cg).
"""

import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
POST = os.path.join(os.path.dirname(os.path.dirname(HERE)), "postprocess")
sys.path.insert(0, POST)

import plot_cg  # noqa: E402
import tdio  # noqa: E402

M, D, N = 5.1e-4, 0.005, 3


def add_continuum(path):
    """A /continuum group: the same flight for both engines, on a grid twice as high."""
    with h5py.File(path, "a") as f:
        cg = f["coarse_grain"]
        t = cg["time"][10:]
        nz = cg["z"].size
        g = f.create_group("continuum")
        g.attrs["kernel"] = "density_aware"
        g["time"] = t
        zc = 3 * D + 2.0 * t - 0.5 * 9.81 * t**2
        g["dem_z_cm"], g["bsr_z_cm"] = zc, zc
        g["dem_kinetic"] = g["bsr_kinetic"] = 0.5 * N * M * (2.0 - 9.81 * t)**2
        g["bsr_mass"] = np.full(t.size, N * M)
        g["density_l1"] = np.zeros(t.size)
        g["z_edges"] = np.arange(2 * nz + 1) * D / 4
        rho = np.zeros((t.size, 2 * nz))
        rho[:, :nz] = cg["density"][10:]
        g["bsr_density"] = rho


def gaussian_column(path, with_group=True):
    """Three particles in free flight smeared by a Gaussian of width d/2 on cells of d/4."""
    t = np.linspace(0.0, 0.3, 31)
    edges = np.arange(0, 241) * D / 4  # up to 60 d: the particles stay 3 w inside
    z = 0.5 * (edges[1:] + edges[:-1])
    w = D / 2
    rho = np.zeros((t.size, z.size))
    for k in range(N):
        zk = (k + 2) * D + 2.0 * t - 0.5 * 9.81 * t**2
        rho += M * np.exp(-(z[None, :] - zk[:, None])**2 / (2 * w * w)) / (np.sqrt(2 * np.pi) * w)
    with h5py.File(path, "w") as f:
        f.attrs["case"] = "[particles]\ndiameter = 0.005\ndensity = 7850.0\n"
        if not with_group:
            return
        g = f.create_group("coarse_grain")
        for key, val in {"kernel": "gaussian", "boundary": "mirror_base"}.items():
            g.attrs[key] = val
        g.attrs["width"], g.attrs["spacing"], g.attrs["particle_mass"] = w, D / 4, M
        g.attrs["density_floor"] = 1e-12
        g.attrs["n_particles"] = N
        g["time"], g["base"], g["z_edges"], g["z"] = t, np.zeros_like(t), edges, z
        g["density"] = rho
        g["momentum"] = rho * 2.0
        g["velocity"] = np.full_like(rho, 2.0)
        g["kinetic_stress"] = np.zeros_like(rho)
        g["granular_temperature"] = np.zeros_like(rho)
        g["total_mass"] = rho.sum(axis=1) * D / 4


class PlotCg(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="tapdecay_cg_")
        self.tmp = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()

    def run_script(self, *args):
        env = dict(os.environ, MPLBACKEND="Agg")
        return subprocess.run(["/usr/bin/python3", os.path.join(POST, "plot_cg.py"), *args],
                              capture_output=True, text=True, timeout=120, env=env)

    def test_reader_shapes_and_diameter(self):
        path = os.path.join(self.tmp, "a.h5")
        gaussian_column(path)
        cg = plot_cg.read_coarse_grain(path)
        self.assertEqual(cg["density"].shape, (cg["time"].size, cg["z"].size))
        self.assertAlmostEqual(plot_cg.diameter_of(cg), D)

    def test_plot_writes_png_and_reports_mass(self):
        path = os.path.join(self.tmp, "a.h5")
        gaussian_column(path)
        out = os.path.join(self.tmp, "a.png")
        r = self.run_script(path, "-o", out, "--field", "velocity")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(out), 10_000)
        # The synthetic (untruncated) Gaussians lose their tail below z = 0, 4 w under the lowest
        # particle: ~3e-5 of its mass.
        dev = float(r.stdout.split("(N m) = ")[1].split()[0])
        self.assertLess(dev, 1e-4)
        self.assertGreater(dev, 1e-7)  # the script does measure the deviation

    def test_continuum_figure(self):
        path = os.path.join(self.tmp, "c.h5")
        gaussian_column(path)
        add_continuum(path)
        out = os.path.join(self.tmp, "c.png")
        r = self.run_script(path, "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(os.path.join(self.tmp, "c_continuum.png")), 10_000)
        co = plot_cg.read_continuum(path)
        self.assertEqual(co["bsr_density"].shape[1], co["z_edges"].size - 1)

    def test_missing_group_is_a_data_error(self):
        path = os.path.join(self.tmp, "b.h5")
        gaussian_column(path, with_group=False)
        r = self.run_script(path)
        self.assertEqual(r.returncode, tdio.EXIT_DATA_ERROR)
        self.assertIn("/coarse_grain", r.stderr)
        with self.assertRaises(tdio.TdioError):
            plot_cg.read_coarse_grain(path)


if __name__ == "__main__":
    unittest.main()
