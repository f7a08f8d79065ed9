"""tdio -- load tapdecay HDF5 outputs into plain dicts of numpy arrays.

Two kinds of file (schema: postprocess/README.md):

* a DEM run file ``<name>.h5``: root attributes, ``/summary`` attributes, the time series in
  ``/series``, and the per-particle states ``/rest_state``, ``/final_state``;
* a sweep's ``results.h5``: root attributes and the tables ``/runs``, ``/points`` and (when
  ``scene.n_particles`` was swept) ``/fits``, each a group of equal-length 1D datasets.

Every reader checks that what the caller needs is there and raises :class:`TdioError` naming
the file and the missing object otherwise; :func:`run_cli` turns that into a one-line message
on stderr and exit code 2, the same code argparse uses for a bad command line.

Variable-length strings come back as ``str`` (in numpy object arrays for datasets), whatever
way h5py stored them.
"""

import os
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter
    sys.stderr.write("tdio: h5py is missing; run the scripts with Debian's /usr/bin/python3\n")
    raise

EXIT_DATA_ERROR = 2

# What the scripts of this folder need from a run file (read_run checks these by default).
RUN_SUMMARY_KEYS = (
    "tau_r", "e0", "e_max", "v_peak", "launch_velocity", "n_particles", "restitution",
    "amplitude", "diameter", "contact_time", "threshold", "theory_tau_r",
    "theory_tau_r_printed", "theory_tau_r_launch",
)
RUN_SERIES_KEYS = ("time", "energy")


class TdioError(Exception):
    """A file, group, dataset or attribute that a script needs is missing or malformed."""


# --------------------------------------------------------------------------- small helpers

def to_str(value):
    """Decode an HDF5 string value (bytes, numpy bytes, 0-d array) to ``str``."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8", errors="replace")
    return value if isinstance(value, str) else str(value)


def _scalar(value):
    """Attribute value as a Python scalar where it is one (0-d or 1-element arrays included)."""
    if isinstance(value, (bytes, np.bytes_, str)):
        return to_str(value)
    arr = np.asarray(value)
    if arr.dtype.kind in "SUO":
        if arr.size == 1:
            return to_str(arr.reshape(-1)[0])
        return np.array([to_str(v) for v in arr.reshape(-1)], dtype=object)
    if arr.size == 1:
        item = arr.reshape(-1)[0].item()
        return item
    return arr


def read_attrs(obj):
    """All attributes of an h5py object as a dict of Python scalars / str / arrays."""
    return {key: _scalar(obj.attrs[key]) for key in obj.attrs.keys()}


def _read_dataset(ds):
    """A whole dataset as a numpy array; strings as an object array of ``str``."""
    if h5py.check_string_dtype(ds.dtype) is not None:
        data = ds.asstr()[()]
        return np.asarray(data, dtype=object)
    data = ds[()]
    if isinstance(data, np.ndarray) and data.dtype.kind == "S":
        return np.array([to_str(v) for v in data.reshape(-1)], dtype=object).reshape(data.shape)
    return np.asarray(data)


def open_h5(path):
    """Open ``path`` read-only, with a clear error if it is absent or not HDF5."""
    if not os.path.exists(path):
        raise TdioError(f"{path}: no such file")
    if os.path.isdir(path):
        raise TdioError(f"{path}: is a directory, expected an HDF5 file")
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise TdioError(f"{path}: cannot open as HDF5 ({exc})") from None


def _group(f, name, path):
    if name not in f:
        raise TdioError(f"{path}: missing group /{name}")
    obj = f[name]
    if not isinstance(obj, h5py.Group):
        raise TdioError(f"{path}: /{name} is not a group")
    return obj


def read_table(f, name, path, required=(), optional_group=False):
    """Read every 1D dataset of group ``/name`` into a dict, checking ``required`` columns.

    Returns ``None`` when the group is absent and ``optional_group`` is true. All columns must
    have the same length; the dict gets the extra keys ``"_attrs"`` (the group's attributes) and
    ``"_n"`` (the row count).
    """
    if name not in f:
        if optional_group:
            return None
        raise TdioError(f"{path}: missing group /{name}")
    grp = _group(f, name, path)
    table = {}
    for key in grp.keys():
        obj = grp[key]
        if isinstance(obj, h5py.Dataset):
            table[key] = _read_dataset(obj)
    missing = [key for key in required if key not in table]
    if missing:
        names = ", ".join(f"/{name}/{key}" for key in missing)
        raise TdioError(f"{path}: missing dataset{'s' if len(missing) > 1 else ''} {names}")
    lengths = {}
    for key, arr in table.items():
        if arr.ndim != 1:
            raise TdioError(f"{path}: /{name}/{key} should be 1D, has shape {arr.shape}")
        lengths[key] = arr.shape[0]
    if len(set(lengths.values())) > 1:
        detail = ", ".join(f"{k}={v}" for k, v in sorted(lengths.items()))
        raise TdioError(f"{path}: datasets of /{name} differ in length ({detail})")
    table["_attrs"] = read_attrs(grp)
    table["_n"] = next(iter(lengths.values())) if lengths else 0
    return table


def require_attrs(attrs, keys, where, path):
    """Raise :class:`TdioError` if any of ``keys`` is not an attribute in ``attrs``."""
    missing = [key for key in keys if key not in attrs]
    if missing:
        names = ", ".join(missing)
        raise TdioError(f"{path}: {where} lacks attribute{'s' if len(missing) > 1 else ''} {names}")


def require_columns(table, keys, where, path):
    """Raise :class:`TdioError` if any of ``keys`` is not a column of ``table`` (group
    ``where``)."""
    missing = [key for key in keys if key not in table]
    if missing:
        names = ", ".join(f"{where}/{key}" for key in missing)
        raise TdioError(f"{path}: missing dataset{'s' if len(missing) > 1 else ''} {names}")


# --------------------------------------------------------------------------- run files

def read_run(path, summary=RUN_SUMMARY_KEYS, series=RUN_SERIES_KEYS, states=False):
    """Read a DEM run file.

    Returns ``{"path", "attrs", "summary", "series", "rest_state", "final_state"}``: root
    attributes, ``/summary`` attributes, every dataset of ``/series`` (``summary`` and
    ``series`` name what must be present), and the ``/rest_state`` and ``/final_state``
    datasets (required only if ``states``; otherwise read when present, else ``None``).
    """
    with open_h5(path) as f:
        attrs = read_attrs(f)
        summ = read_attrs(_group(f, "summary", path))
        require_attrs(summ, summary, "/summary", path)
        ser = read_table(f, "series", path, required=series)
        if ser["_n"] == 0:
            raise TdioError(f"{path}: /series is empty")
        out = {"path": path, "attrs": attrs, "summary": summ, "series": ser}
        for name, keys in (("rest_state", ("z",)), ("final_state", ("z", "v"))):
            if name in f or states:
                grp = _group(f, name, path)
                state = {}
                for key in keys:
                    if key not in grp:
                        raise TdioError(f"{path}: missing dataset /{name}/{key}")
                    state[key] = _read_dataset(grp[key])
                out[name] = state
            else:
                out[name] = None
    return out


# --------------------------------------------------------------------------- results files

def read_results(path, points=(), runs=None, fits=None, root=()):
    """Read a sweep's ``results.h5``.

    ``points``, ``runs`` and ``fits`` name the columns the caller needs from each table; ``None``
    means the table is optional (read when present, else ``None`` in the result) and a sequence
    (even empty) means the group must exist. ``root`` names required root attributes.
    Returns ``{"path", "attrs", "runs", "points", "fits"}``; tables are dicts as from
    :func:`read_table`, ``fits["_attrs"]`` holds the attributes of ``/fits`` (beta_mean, ...).
    """
    with open_h5(path) as f:
        attrs = read_attrs(f)
        require_attrs(attrs, root, "the root group", path)
        out = {"path": path, "attrs": attrs}
        for name, need in (("points", points), ("runs", runs), ("fits", fits)):
            out[name] = read_table(f, name, path, required=need or (),
                                   optional_group=need is None)
    return out


def box3d_case(results, path):
    """The case of a box3d sweep's results and its lateral sizes: (case dict, L1/d, L2/d); exits
    with a message naming the file for any other scene type."""
    import tomllib
    case = tomllib.loads(to_str(results["attrs"].get("case", "")))
    scene = case.get("scene", {})
    if scene.get("type") != "box3d":
        raise SystemExit(f"{path}: scene.type is {scene.get('type')!r}, not box3d")
    return case, float(scene["width_x_over_d"]), float(scene["width_y_over_d"])


def load_sweeps(paths, load):
    """Points of several sweeps by ``load(path) -> (points, left_out)``; prints what was left out."""
    pts, dropped = [], []
    for p in paths:
        o, d = load(p)
        pts += o
        dropped += d
    for d in dropped:
        print("left out:", d)
    return pts


def swept_keys(results):
    """The swept case keys of a results dict, as a list (``[]`` if the attribute is absent)."""
    raw = results["attrs"].get("swept_keys", "")
    return [k.strip() for k in to_str(raw).split(",") if k.strip()]


def results_tag(path):
    """A short name for a results file: its folder's name for ``results.h5``, else its stem."""
    path = os.path.abspath(path)
    base = os.path.basename(path)
    stem = os.path.splitext(base)[0]
    if stem == "results":
        folder = os.path.basename(os.path.dirname(path))
        return folder or stem
    return stem


def unique_tags(paths):
    """:func:`results_tag` for each path, made unique by a numeric suffix where they clash."""
    tags = [results_tag(p) for p in paths]
    seen = {}
    out = []
    for tag in tags:
        if tags.count(tag) > 1:
            seen[tag] = seen.get(tag, 0) + 1
            out.append(f"{tag}-{seen[tag]}")
        else:
            out.append(tag)
    return out


def fit_rows(results):
    """The rows of /fits as a list of dicts (``[]`` when the file has no /fits)."""
    fits = results.get("fits")
    if fits is None:
        return []
    cols = [k for k in fits if not k.startswith("_")]
    return [{k: _scalar(fits[k][i]) for k in cols} for i in range(fits["_n"])]


def usable_beta(row):
    """True if a /fits row has a finite beta and did not fail to converge."""
    beta = row.get("beta", float("nan"))
    conv = row.get("converged", 1)
    try:
        return bool(conv) and np.isfinite(float(beta))
    except (TypeError, ValueError):
        return False


def combine_betas(results_list):
    """The paper's estimate over all data sets of all files: mean of the per-set betas and its
    standard error (sample std / sqrt(n); for a single set, that set's fit error beta_err).
    Non-converged fits are left out.
    Returns ``{"mean", "sem", "n", "betas", "n_skipped", "sem_is_fit_error"}``."""
    betas, errs, skipped = [], [], 0
    for res in results_list:
        for row in fit_rows(res):
            if usable_beta(row):
                betas.append(float(row["beta"]))
                errs.append(float(row.get("beta_err", float("nan"))))
            else:
                skipped += 1
    arr = np.asarray(betas, dtype=float)
    n = arr.size
    mean = float(arr.mean()) if n else float("nan")
    if n > 1:
        sem = float(arr.std(ddof=1) / np.sqrt(n))
    else:
        sem = errs[0] if n == 1 else float("nan")
    return {"mean": mean, "sem": sem, "n": n, "betas": arr, "n_skipped": skipped,
            "sem_is_fit_error": n == 1}


# --------------------------------------------------------------------------- CLI wrapper

def run_cli(main, argv=None):
    """Call ``main(argv)``; on :class:`TdioError` print ``prog: error: ...`` and exit 2."""
    prog = os.path.basename(sys.argv[0]) or "tapdecay"
    try:
        code = main(argv)
    except TdioError as exc:
        sys.stderr.write(f"{prog}: error: {exc}\n")
        sys.exit(EXIT_DATA_ERROR)
    sys.exit(code or 0)
