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


def box_with_grid(path, bad_shape=False):
    """A box3d-like /coarse_grain: laterally averaged profiles (D = 3, per unit volume) and a full
    grid [n_t, n_x, n_y, n_z] of one Gaussian blob rising at 1 m/s in a 4 d x 3 d box."""
    t = np.linspace(0.0, 0.05, 6)
    lx, ly, w = 4 * D, 3 * D, D / 2
    edges = np.arange(0, 81) * D / 4
    z = 0.5 * (edges[1:] + edges[:-1])
    zc = 5 * D + 1.0 * t
    rho_z = N * M * np.exp(-(z[None, :] - zc[:, None])**2 / (2 * w * w)) / (
        np.sqrt(2 * np.pi) * w * lx * ly)
    x, y = (np.arange(16) + 0.5) * D / 4, (np.arange(12) + 0.5) * D / 4
    r2 = ((x[None, :, None, None] - lx / 2)**2 + (y[None, None, :, None] - ly / 2)**2 +
          (z[None, None, None, :] - zc[:, None, None, None])**2)
    rho = N * M * np.exp(-r2 / (2 * w * w)) / (2 * np.pi * w * w)**1.5
    vel = np.zeros(rho.shape + (3,))
    vel[..., 2] = 1.0
    with h5py.File(path, "w") as f:
        f.attrs["case"] = "[particles]\ndiameter = 0.005\n"
        g = f.create_group("coarse_grain")
        g.attrs["kernel"], g.attrs["boundary"] = "gaussian", "mirror_base"
        g.attrs["dimension"], g.attrs["n_particles"] = 3, N
        g.attrs["width"], g.attrs["spacing"], g.attrs["particle_mass"] = w, D / 4, M
        g.attrs["density_floor"], g.attrs["lateral_area"] = 1e-9, lx * ly
        g["time"], g["base"], g["z_edges"], g["z"] = t, np.zeros_like(t), edges, z
        g["density"] = rho_z
        v = np.zeros(rho_z.shape + (3,))
        v[..., 2] = 1.0
        g["momentum"], g["velocity"] = rho_z[..., None] * v, v
        g["kinetic_stress"] = np.zeros(rho_z.shape + (3, 3))
        g["granular_temperature"] = np.zeros_like(rho_z)
        g["total_mass"] = rho_z.sum(axis=1) * D / 4 * lx * ly
        gg = g.create_group("grid")
        gg.attrs["method"] = "direct"
        for a in ("x", "y", "z"):
            gg.attrs["spacing_" + a] = D / 4
        gg["x"], gg["y"], gg["z"] = x, y, z
        gg["density"] = rho[..., :-1] if bad_shape else rho
        gg["momentum"], gg["velocity"] = rho[..., None] * vel, vel
        gg["kinetic_stress"] = np.zeros(rho.shape + (3, 3))
        gg["granular_temperature"] = np.zeros_like(rho)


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

    def test_box_profiles_and_grid_slice(self):
        path = os.path.join(self.tmp, "box.h5")
        box_with_grid(path)
        cg = plot_cg.read_coarse_grain(path)
        self.assertEqual(cg["velocity"].shape, (6, 80, 3))
        self.assertEqual(cg["_grid"]["density"].shape, (6, 16, 12, 80))
        # The lower panel's V_z is the last component (1 m/s here, 0 for V_x and V_y).
        self.assertTrue(np.all(plot_cg.vertical(cg, "velocity") == 1.0))
        out = os.path.join(self.tmp, "box.png")
        r = self.run_script(path, "-o", out, "--field", "velocity", "--slice-time", "0.02")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(out), 10_000)
        dev = float(r.stdout.split("(N m) = ")[1].split()[0])
        self.assertLess(dev, 1e-6)

    def test_grid_of_the_wrong_shape_is_a_data_error(self):
        path = os.path.join(self.tmp, "bad.h5")
        box_with_grid(path, bad_shape=True)
        with self.assertRaises(tdio.TdioError) as e:
            plot_cg.read_coarse_grain(path)
        self.assertIn("/coarse_grain/grid/density", str(e.exception))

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
