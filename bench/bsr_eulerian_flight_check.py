"""dZ/dt = V through a run's flights (docs/bsr.md, "The window"): from a run file's /series, the
centred difference of z_cm against v_cm and E/E0, by time window (the median ignores the kinks of
the contacts, whose samples straddle a change of v_cm).
    /usr/bin/python3 bench/bsr_eulerian_flight_check.py RUN.h5
"""
import sys

import h5py
import numpy as np

with h5py.File(sys.argv[1]) as f:
    s = f["series"]
    t, z, v, e = (s[k][:] for k in ("time", "z_cm", "v_cm", "energy"))
    e0 = f["summary"].attrs["e0"]
    residual = f["summary"].attrs["energy_budget_residual"]
mismatch = np.gradient(z, t) - v
edges = [0.0, 0.03, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.5, 2.0, 3.0, 1e9]
for a, b in zip(edges[:-1], edges[1:]):
    i = (t >= a) & (t < b)
    if i.sum() > 2:
        print(f"t {a:.2f}-{min(b, t[-1]):.2f} s: median |dz_cm/dt - v_cm| = "
              f"{np.median(np.abs(mismatch[i])):.2e} m/s, E/E0 {e[i].min() / e0:.4f}..{e[i].max() / e0:.4f}")
print(f"Eq. 17 residual {residual:.3e} E0")
