#!/usr/bin/python3
"""Every number under a folder of run files, one per line, sorted (scripts/numbers.sh).

HDF5 files: each attribute and dataset as `file:path = repr(values)`; CSV tables as their rows;
the terminal output (*.txt) as its lines. Left out: what changes from run to run on its own
(wall times, creation dates, the version string, the run folder's path) and the folder's absolute
path. Attribute and dataset order does not matter, their names and values do.
"""
import csv
import hashlib
import pathlib
import re
import sys

import h5py
import numpy as np

VOLATILE = {"wall_time_s", "created_utc", "tapdecay_version", "wall_time"}


def clean(text, root):
    text = text.replace(str(root), "<OUT>")
    text = re.sub(r"wall time [0-9.e+-]+ ?s", "wall time <T>", text)
    return text


def dump_h5(path, rel, root, out):
    def value(v):
        if isinstance(v, bytes):
            v = v.decode()
        if isinstance(v, str):
            return clean(v, root)
        a = np.asarray(v)
        if a.dtype.kind in "SO":
            return repr([x.decode() if isinstance(x, bytes) else x for x in a.ravel()])
        if a.size > 16:  # long arrays by their bytes' digest: still bit for bit
            return f"{a.dtype}{a.shape} sha256 {hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()}"
        if a.dtype.kind == "f":
            return f"{a.dtype}{a.shape} " + " ".join(float(x).hex() for x in a.ravel())
        return f"{a.dtype}{a.shape} " + " ".join(str(x) for x in a.ravel())

    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for k, v in obj.attrs.items():
                if k not in VOLATILE:
                    out.append(f"{rel}:{name}@{k} = {value(v)}")
            if isinstance(obj, h5py.Dataset) and name.split("/")[-1] not in VOLATILE:
                out.append(f"{rel}:{name} = {value(obj[()])}")
        visit("/", f)
        f.visititems(visit)


def dump_csv(path, rel, root, out):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        return
    keep = [i for i, h in enumerate(rows[0]) if h not in VOLATILE]
    for n, row in enumerate(rows):
        out.append(f"{rel}:{n} = " + ",".join(clean(row[i], root) for i in keep if i < len(row)))


def main():
    root = pathlib.Path(sys.argv[1]).resolve()
    out = []
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        if p.suffix == ".h5":
            dump_h5(p, rel, root, out)
        elif p.suffix == ".csv":
            dump_csv(p, rel, root, out)
        elif p.suffix == ".txt" and p.name != "numbers.txt":
            out.extend(f"{rel}:{n} = {clean(l, root)}" for n, l in enumerate(p.read_text().splitlines()))
        elif p.suffix == ".json":
            out.extend(f"{rel}:{n} = {clean(l, root)}" for n, l in enumerate(p.read_text().splitlines())
                       if "wall_time" not in l)
    print("\n".join(sorted(out)))


if __name__ == "__main__":
    main()
