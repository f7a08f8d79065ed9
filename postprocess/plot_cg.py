#!/usr/bin/python3
"""Space-time plot of the coarse-grained density rho(z, t) of a tapdecay DEM run.

Reads the group /coarse_grain (docs/output.md, docs/bridge.md) of a run file made with
``coarse_grain.enabled = true`` or of a file written by ``tapdecay cg RUNFILE``. Top panel:
rho(z, t) in units of the close-packed line density m/d, heights in particle diameters above
z = 0, with the base position z_b(t). Bottom panel (``--field``): the granular temperature T(z, t)
(default), the velocity V(z, t) or the kinetic stress; empty cells (rho below the floor) are
blank. A line on stdout reports the largest relative deviation of the integrated mass from N m.

If the file holds /continuum (``tapdecay cg RUNFILE --continuum KERNEL --from T``), a second
figure FILE_continuum.png sets the continuum started from the coarse-grained state beside the DEM:
rho(z, t) of both, the centre of mass and the kinetic energy of both, and the L1 distance of the
density profiles.

Sample runs:
    build/src/cli/tapdecay run cases/quickstart.toml --set coarse_grain.enabled=true
    postprocess/plot_cg.py runs/quickstart.h5 -o runs/quickstart_cg.png
    build/src/cli/tapdecay cg runs/run.h5 --set coarse_grain.width_over_d=1
    postprocess/plot_cg.py runs/run.cg.h5 --field velocity --tmax 0.5
    build/src/cli/tapdecay cg runs/run.h5 --continuum density_aware --from 0.05 --until 1
    postprocess/plot_cg.py runs/run.cg.h5
"""

import argparse

import numpy as np

import tdio
import tdplot
from tdplot import plt

CG_KEYS = ("time", "base", "z_edges", "z", "density", "momentum", "velocity", "kinetic_stress",
           "granular_temperature")
FIELD_LABELS = {
    "granular_temperature": r"$T$ (m$^2$/s$^2$)",
    "velocity": r"$V$ (m/s)",
    "kinetic_stress": r"$\sigma_{zz}$ (N)",
}


def read_coarse_grain(path):
    """/coarse_grain of ``path`` as a dict of numpy arrays plus ``"_attrs"``.

    2D fields have shape (n_t, n_z). Raises :class:`tdio.TdioError` when the group or a dataset
    is missing or the shapes disagree.
    """
    with tdio.open_h5(path) as f:
        if "coarse_grain" not in f:
            raise tdio.TdioError(
                f"{path}: missing group /coarse_grain (run with coarse_grain.enabled = true, "
                "or make one with `tapdecay cg`)")
        g = f["coarse_grain"]
        missing = [k for k in CG_KEYS if k not in g]
        if missing:
            raise tdio.TdioError(
                f"{path}: missing " + ", ".join(f"/coarse_grain/{k}" for k in missing))
        out = {k: np.asarray(g[k][()]) for k in g.keys()}
        out["_attrs"] = tdio.read_attrs(g)
        out["_root"] = tdio.read_attrs(f)
    nt, nz = out["time"].size, out["z"].size
    if out["z_edges"].size != nz + 1:
        raise tdio.TdioError(f"{path}: /coarse_grain/z_edges should hold {nz + 1} values")
    for k in ("density", "momentum", "velocity", "kinetic_stress", "granular_temperature"):
        if out[k].shape != (nt, nz):
            raise tdio.TdioError(
                f"{path}: /coarse_grain/{k} has shape {out[k].shape}, expected {(nt, nz)}")
    return out


CONTINUUM_KEYS = ("time", "dem_z_cm", "bsr_z_cm", "dem_kinetic", "bsr_kinetic", "bsr_mass",
                  "density_l1", "bsr_density", "z_edges")


def read_continuum(path):
    """/continuum of ``path`` as a dict of arrays plus ``"_attrs"``, or None if absent."""
    with tdio.open_h5(path) as f:
        if "continuum" not in f:
            return None
        g = f["continuum"]
        missing = [k for k in CONTINUUM_KEYS if k not in g]
        if missing:
            raise tdio.TdioError(
                f"{path}: missing " + ", ".join(f"/continuum/{k}" for k in missing))
        out = {k: np.asarray(g[k][()]) for k in g.keys()}
        out["_attrs"] = tdio.read_attrs(g)
    if out["bsr_density"].shape != (out["time"].size, out["z_edges"].size - 1):
        raise tdio.TdioError(f"{path}: /continuum/bsr_density does not match time and z_edges")
    return out


def plot_continuum(cg, co, d, m, out):
    """DEM (coarse-grained) and continuum side by side from the continuum's start on."""
    t = co["time"]
    sel = np.isin(cg["time"], t)
    te = np.concatenate(([t[0]], 0.5 * (t[1:] + t[:-1]), [t[-1]]))
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    ztop = max(cg["z_edges"][-1], co["z_edges"][-1]) / d
    vmax = max(np.max(cg["density"][sel]), np.max(co["bsr_density"])) * d / m
    for ax, edges, rho, title in (
            (axes[0, 0], cg["z_edges"], cg["density"][sel], "DEM, coarse-grained"),
            (axes[0, 1], co["z_edges"], co["bsr_density"],
             f"continuum ({co['_attrs'].get('kernel', '?')}, Eulerian)")):
        ax.grid(False)
        mesh = ax.pcolormesh(te, edges / d, (rho * d / m).T, shading="flat", cmap="viridis",
                             vmin=0.0, vmax=vmax)
        ax.set_ylim(0, ztop)
        ax.set_title(title)
        ax.set_xlabel(r"$t$ (s)")
        ax.set_ylabel(r"$z/d$")
    fig.colorbar(mesh, ax=axes[0, :].tolist(), label=r"$\rho\,d/m$")
    ax = axes[1, 0]
    ax.plot(t, co["dem_z_cm"] / d, color=tdplot.colour(0), label="DEM")
    ax.plot(t, co["bsr_z_cm"] / d, color=tdplot.colour(1), ls="--", label="continuum")
    ax.set_xlabel(r"$t$ (s)")
    ax.set_ylabel(r"$z_{cm}/d$")
    ax.legend()
    ax = axes[1, 1]
    for y, i, label, ls in ((co["dem_kinetic"], 0, "DEM kinetic", "-"),
                            (co["bsr_kinetic"], 1, "continuum kinetic", "--")):
        ok = y > 0
        ax.semilogy(t[ok], y[ok], color=tdplot.colour(i), ls=ls, label=label)
    ax.set_xlabel(r"$t$ (s)")
    ax.set_ylabel("J")
    ax2 = ax.twinx()
    ax2.plot(t, co["density_l1"], color=tdplot.colour(2), lw=0.8, label=r"L1($\rho$)/(N m)")
    ax2.set_ylabel(r"$\int|\rho_{BSR}-\rho_{CG}|\,dz/(Nm)$")
    ax2.grid(False)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="lower left")
    fig.savefig(out)
    print(f"wrote {out}")


def diameter_of(cg):
    """d from the stored case (a cg file or run file root attribute), else from the width."""
    text = cg["_root"].get("case", "")
    if isinstance(text, str):
        section = None
        for line in text.splitlines():
            line = line.strip()
            if line.startswith("["):
                section = line.strip("[]")
            elif section == "particles" and line.startswith("diameter"):
                try:
                    return float(line.split("=", 1)[1].split("#")[0])
                except ValueError:
                    break
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("file", help="run file or `tapdecay cg` output with /coarse_grain")
    ap.add_argument("-o", "--output", help="PNG to write (default: FILE with _cg.png)")
    ap.add_argument("--field", default="granular_temperature", choices=sorted(FIELD_LABELS),
                    help="field of the lower panel")
    ap.add_argument("--tmax", type=float, help="last time shown (s)")
    args = ap.parse_args(argv)

    cg = read_coarse_grain(args.file)
    attrs = cg["_attrs"]
    m = float(attrs.get("particle_mass", np.nan))
    d = diameter_of(cg) or 2.0 * float(attrs.get("width", np.nan))
    t, edges, rho = cg["time"], cg["z_edges"], cg["density"]
    n_particles = float(attrs.get("n_particles", np.nan))
    if "total_mass" in cg and np.isfinite(n_particles) and m > 0:
        mass = n_particles * m
        dev = np.max(np.abs(cg["total_mass"] - mass)) / mass
        print(f"{args.file}: {t.size} snapshots x {rho.shape[1]} cells; "
              f"max |integral rho dz - N m| / (N m) = {dev:.2e}")
    keep = t <= args.tmax if args.tmax is not None else np.ones(t.size, bool)
    if keep.sum() < 2:
        raise tdio.TdioError(f"{args.file}: fewer than 2 snapshots to plot")
    t, rho = t[keep], rho[keep]
    # Time edges for pcolormesh: midpoints between snapshots.
    te = np.concatenate(([t[0]], 0.5 * (t[1:] + t[:-1]), [t[-1]]))
    floor = float(attrs.get("density_floor", 0.0))
    lower = np.where(cg["density"][keep] >= floor, cg[args.field][keep], np.nan)

    tdplot.setup()
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(7.5, 7), sharex=True)
    ax0.grid(False)
    ax1.grid(False)
    mesh = ax0.pcolormesh(te, edges / d, (rho * d / m).T, shading="flat", cmap="viridis")
    fig.colorbar(mesh, ax=ax0, label=r"$\rho\,d/m$")
    ax0.plot(t, cg["base"][keep] / d, color="w", lw=0.8, label="base $z_b$")
    ax0.set_ylabel(r"$z/d$")
    ax0.legend(loc="upper right")
    ax0.set_title(f"{attrs.get('kernel', '?')} kernel, w = {attrs.get('width', np.nan) / d:.3g} d, "
                  f"cells {attrs.get('spacing', np.nan) / d:.3g} d, boundary "
                  f"{attrs.get('boundary', '?')}")
    mesh1 = ax1.pcolormesh(te, edges / d, lower.T, shading="flat", cmap="magma")
    fig.colorbar(mesh1, ax=ax1, label=FIELD_LABELS[args.field])
    ax1.set_ylabel(r"$z/d$")
    ax1.set_xlabel(r"$t$ (s)")
    out = args.output or (args.file.rsplit(".h5", 1)[0] + "_cg.png")
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")
    co = read_continuum(args.file)
    if co is not None:
        plot_continuum(cg, co, d, m, out.rsplit(".png", 1)[0] + "_continuum.png")
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
