#!/usr/bin/python3
"""Space-time plot of the coarse-grained density rho(z, t) of a tapdecay DEM run.

Reads the group /coarse_grain (docs/output.md, docs/bridge.md) of a run file made with
``coarse_grain.enabled = true`` or of a file written by ``tapdecay cg RUNFILE``. Top panel:
rho(z, t) in units of m/d^D (D = 1 column: per unit length; slot2d D = 2: per unit area of the
x-z plane; box3d D = 3: per unit volume; the slot and box profiles are lateral averages), heights
in particle diameters above z = 0, with the base position z_b(t). Bottom panel (``--field``): the
granular temperature T(z, t) (default), the vertical velocity V_z(z, t) or the kinetic stress
sigma_zz; empty cells (rho below the floor) are blank. A line on stdout reports the largest
relative deviation of the integrated mass from N m.

If the file holds a full grid (/coarse_grain/grid, ``coarse_grain.grid = true`` in slot2d/box3d),
a right-hand panel shows one x-z slice of rho at the snapshot nearest ``--slice-time`` (default:
the one with the highest centre of mass), for box3d at the y node nearest ``--slice-y`` (in d,
default the middle of the box), with the velocity (V_x, V_z) as arrows where the bed is.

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
    build/src/cli/tapdecay run cases/cg_box3d.toml
    postprocess/plot_cg.py runs/cg_box3d.h5 -o docs/figures/cg_box3d.png
"""

import argparse

import h5py
import numpy as np

import tdio
import tdplot
from tdplot import plt

CG_KEYS = ("time", "base", "z_edges", "z", "density", "momentum", "velocity", "kinetic_stress",
           "granular_temperature")
FIELD_LABELS = {
    "granular_temperature": r"$T$ (m$^2$/s$^2$)",
    "velocity": r"$V_z$ (m/s)",
    "kinetic_stress": r"$\sigma_{zz}$",
}
FIELDS = ("density", "momentum", "velocity", "kinetic_stress", "granular_temperature")


def field_shapes(lead, dim):
    """Expected shapes of the five fields for leading axes ``lead`` (docs/output.md): vectors
    carry a trailing D and tensors D, D, except in 1D where they are left out."""
    vec = lead + ((dim,) if dim > 1 else ())
    ten = lead + ((dim, dim) if dim > 1 else ())
    return {"density": lead, "momentum": vec, "velocity": vec, "kinetic_stress": ten,
            "granular_temperature": lead}


def vertical(cg, key):
    """The z (last) component of a field: V_z, sigma_zz; the field itself for scalars and 1D."""
    a = cg[key]
    dim = int(cg["_attrs"].get("dimension", 1))
    if dim == 1 or key in ("density", "granular_temperature"):
        return a
    return a[..., -1] if key in ("momentum", "velocity") else a[..., -1, -1]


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
        out = {k: np.asarray(g[k][()]) for k in g.keys() if isinstance(g[k], h5py.Dataset)}
        out["_attrs"] = tdio.read_attrs(g)
        out["_root"] = tdio.read_attrs(f)
        if "grid" in g:
            gg = g["grid"]
            out["_grid"] = {k: np.asarray(gg[k][()]) for k in gg.keys()}
            out["_grid"]["_attrs"] = tdio.read_attrs(gg)
    nt, nz = out["time"].size, out["z"].size
    dim = int(out["_attrs"].get("dimension", 1))
    if out["z_edges"].size != nz + 1:
        raise tdio.TdioError(f"{path}: /coarse_grain/z_edges should hold {nz + 1} values")
    for k, shape in field_shapes((nt, nz), dim).items():
        if out[k].shape != shape:
            raise tdio.TdioError(
                f"{path}: /coarse_grain/{k} has shape {out[k].shape}, expected {shape}")
    if "_grid" in out:
        grid = out["_grid"]
        axes = ("x", "z") if dim == 2 else ("x", "y", "z")
        missing = [a for a in axes + FIELDS if a not in grid]
        if missing:
            raise tdio.TdioError(
                f"{path}: missing " + ", ".join(f"/coarse_grain/grid/{k}" for k in missing))
        lead = (nt,) + tuple(grid[a].size for a in axes)
        for k, shape in field_shapes(lead, dim).items():
            if grid[k].shape != shape:
                raise tdio.TdioError(f"{path}: /coarse_grain/grid/{k} has shape "
                                     f"{grid[k].shape}, expected {shape}")
    return out


def plot_slice(ax, fig, cg, d, m, slice_time, slice_y):
    """One x-z slice of the full grid's density, with (V_x, V_z) arrows where the bed is."""
    grid, dim = cg["_grid"], int(cg["_attrs"]["dimension"])
    t = cg["time"]
    if slice_time is None:
        # The snapshot with the highest centre of mass of the profile: the bed in flight.
        zc = (cg["density"] * cg["z"][None, :]).sum(axis=1) / cg["density"].sum(axis=1)
        it = int(np.argmax(zc))
    else:
        it = int(np.argmin(np.abs(t - slice_time)))
    rho, vel = grid["density"][it], grid["velocity"][it]
    label = f"t = {t[it]:.3g} s"
    if dim == 3:
        y = grid["y"]
        target = 0.5 * (y[0] + y[-1]) if slice_y is None else slice_y * d
        iy = int(np.argmin(np.abs(y - target)))
        rho, vel = rho[:, iy, :], vel[:, iy, :, :]
        label += f", y = {y[iy] / d:.3g} d"
    x, z = grid["x"], grid["z"]
    hx, hz = grid["_attrs"]["spacing_x"], grid["_attrs"]["spacing_z"]
    xe = np.concatenate((x - 0.5 * hx, [x[-1] + 0.5 * hx])) / d
    ze = np.concatenate((z - 0.5 * hz, [z[-1] + 0.5 * hz])) / d
    ax.grid(False)
    mesh = ax.pcolormesh(xe, ze, (rho * d**dim / m).T, shading="flat", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=rf"$\rho\,d^{dim}/m$")
    # Arrows on every few nodes where the density is above a tenth of its peak.
    step = max(1, int(round(0.5 * d / hx)))
    sub = (slice(None, None, step), slice(None, None, step))
    xs, zs = np.meshgrid(x[sub[0]] / d, z[sub[1]] / d, indexing="ij")
    r = rho[sub]
    show = r > 0.1 * np.max(rho)
    if np.any(show):
        ax.quiver(xs[show], zs[show], vel[sub][..., 0][show], vel[sub][..., dim - 1][show],
                  color="w", width=0.004)
    ax.set_xlabel(r"$x/d$")
    ax.set_ylabel(r"$z/d$")
    ax.set_aspect("equal")
    top = z[np.any(rho > 1e-3 * np.max(rho), axis=0)]
    if top.size:
        ax.set_ylim(ze[0], min(ze[-1], top[-1] / d + 2.0))
    ax.set_title(f"full grid ({grid['_attrs'].get('method', '?')}), {label}")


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
    ap.add_argument("--slice-time", type=float, help="full grid: time of the x-z slice (s)")
    ap.add_argument("--slice-y", type=float, help="box3d full grid: y of the slice, in d")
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
    lower = np.where(cg["density"][keep] >= floor, vertical(cg, args.field)[keep], np.nan)
    dim = int(attrs.get("dimension", 1))

    tdplot.setup()
    if "_grid" in cg:
        fig = plt.figure(figsize=(11, 7))
        spec = fig.add_gridspec(2, 2, width_ratios=(2.4, 1))
        ax0 = fig.add_subplot(spec[0, 0])
        ax1 = fig.add_subplot(spec[1, 0], sharex=ax0)
        plot_slice(fig.add_subplot(spec[:, 1]), fig, cg, d, m, args.slice_time, args.slice_y)
    else:
        fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(7.5, 7), sharex=True)
    ax0.grid(False)
    ax1.grid(False)
    mesh = ax0.pcolormesh(te, edges / d, (rho * d**dim / m).T, shading="flat", cmap="viridis")
    fig.colorbar(mesh, ax=ax0, label=r"$\rho\,d/m$" if dim == 1 else rf"$\rho\,d^{dim}/m$")
    ax0.plot(t, cg["base"][keep] / d, color="w", lw=0.8, label="base $z_b$")
    ax0.set_ylabel(r"$z/d$")
    ax0.legend(loc="upper right")
    scene = {1: "", 2: "slot2d, lateral average; ", 3: "box3d, lateral average; "}.get(dim, "")
    ax0.set_title(f"{scene}{attrs.get('kernel', '?')} kernel, w = "
                  f"{attrs.get('width', np.nan) / d:.3g} d, cells "
                  f"{attrs.get('spacing', np.nan) / d:.3g} d, boundary "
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
