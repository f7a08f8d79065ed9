#!/usr/bin/python3
"""Fig. 5 (Windows-Yule et al. 2017) from a box3d run: the temperature anisotropy T_z/T_x and the
total granular temperature T_tot = T_x + T_y + T_z against t after one tap.

Reads /series/time, temperature_x, temperature_y, temperature_z of a slot2d or box3d run file
(docs/output.md) and prints, beside the figure, when T_z/T_x first comes within 20 % of 1 after the
bed's first landing, and its median over the rest of the run.

Sample run:
    tapdecay run cases/fig5.toml
    postprocess/plot_fig5.py runs/fig5.h5 -o runs/figures/fig5.png
"""

import argparse

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import tdplot  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="run file (.h5) of a slot2d or box3d case")
    ap.add_argument("-o", "--output", default="fig5.png")
    a = ap.parse_args()
    with h5py.File(a.run, "r") as f:
        s = f["series"]
        if "temperature_x" not in s:
            raise SystemExit(f"{a.run}: no /series/temperature_x (not a slot2d or box3d run?)")
        t = s["time"][:]
        tx, ty, tz = s["temperature_x"][:], s["temperature_y"][:], s["temperature_z"][:]
        case = f.attrs["case"]
        case = case.decode() if isinstance(case, bytes) else case
    ttot = tx + ty + tz
    with np.errstate(divide="ignore", invalid="ignore"):
        aniso = tz / tx
    # The bed's first landing: the first sample after the start where T_tot has risen above 1e-3 of
    # its maximum after having been below it (the flight of a solid body has T ~ 0).
    peak = np.nanmax(ttot)
    flying = np.where(ttot < 1e-3 * peak)[0]
    landed = flying[-1] + 1 if flying.size and flying[-1] + 1 < t.size else 0
    near = np.where((np.abs(aniso - 1) < 0.2) & (np.arange(t.size) >= landed))[0]
    t_iso = t[near[0]] if near.size else float("nan")
    med = np.nanmedian(aniso[landed:]) if landed < t.size else float("nan")
    print(f"{a.run}: T_z/T_x within 20 % of 1 from t = {t_iso:.3f} s; median after the landing "
          f"{med:.3f}")

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(t, aniso, "o", ms=2.5, color="tab:red", mfc="none", label="$T_z/T_x$")
    ax.axhline(1.0, color="tab:red", ls="--", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("$T_z/T_x$", color="tab:red")
    ax.set_yscale("log")
    ax2 = ax.twinx()
    ax2.plot(t, ttot, "-", color="tab:blue", lw=1.0, label="$T_{tot}$")
    ax2.set_ylabel("$T_{tot}$ (m$^2$/s$^2$)", color="tab:blue")
    ax2.set_yscale("log")
    ax.set_title("box3d, " + ", ".join(line.strip() for line in case.splitlines()
                                      if line.startswith(("restitution", "amplitude_over_d",
                                                          "n_particles", "contact_time")))[:90],
                 fontsize=8)
    tdplot.save(fig, a.output)


if __name__ == "__main__":
    main()
