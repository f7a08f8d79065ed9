#!/usr/bin/python3
"""Hostile input against the tapdecay CLI (docs/cases.md, "Bad input").

Every entry is one command line run in a fresh folder (the case file two folders deep, so that a
name escaping its folder is seen). A *refusal* must exit 2, say what is wrong (the strings listed,
usually the key and the bound) and write nothing anywhere under the folder. A *survivor* may run or
fail (exit 0, 1, 3) but must not die of a signal, must not take longer than the time limit, and
every run file it leaves under its final name must open as HDF5 with a /summary.

Usage: hostile.py --tapdecay PATH [--only SUBSTRING] [--list] [--timeout S]
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

BASE = """[scene]
type = "column1d"
n_particles = 3
[contact]
restitution = 0.9
contact_time = 1e-4
[protocol]
max_time = 5.0
[output]
directory = "out"
sample_interval = 0.01
"""


class Entry:
    def __init__(self, name, args, case=None, files=None, mention=(), refuse=True, codes=(0, 1, 3),
                 file_limit_kib=0):
        self.name, self.args, self.case, self.files = name, args, case, files or {}
        self.mention, self.refuse, self.codes = list(mention), refuse, codes
        self.file_limit_kib = file_limit_kib  # a full disk: `ulimit -f` for the command


def refuse(name, case=None, args=None, mention=(), files=None):
    return Entry(name, args or ["check", "case.toml"], case, files, mention, True)


def survive(name, case=None, args=None, codes=(0, 1, 3), files=None, file_limit_kib=0,
            mention=()):
    return Entry(name, args or ["run", "-q", "case.toml"], case, files, mention, False, codes,
                 file_limit_kib)


def set_key(text, key, value):
    """BASE with `key = value` added to its table (the table is created if absent)."""
    table, leaf = key.rsplit(".", 1)
    header = "[" + table + "]\n"
    if header not in text:
        return text + header + leaf + " = " + value + "\n"
    head, rest = text.split(header, 1)
    body, sep, tail = rest.partition("\n[")
    lines = [ln for ln in body.split("\n") if not ln.startswith(leaf + " = ")]
    return head + header + leaf + " = " + value + "\n" + "\n".join(lines).lstrip("\n") + sep + tail


def schema(tapdecay):
    """The case keys from `tapdecay schema`: (path, type, allowed)."""
    out = subprocess.run([tapdecay, "schema"], capture_output=True, text=True, check=True).stdout
    keys = []
    for line in out.splitlines():
        m = re.match(r"^(\S+)\s+(string|integer|real number|boolean)\s+default (.*?)\s+allowed (.*)$",
                     line)
        if m:
            keys.append((m.group(1), m.group(2), m.group(4)))
    return keys


def range_entries(keys):
    """Each numeric key just outside its range, non-finite, and of the wrong type; each choice key
    with a name it does not have."""
    out = []
    for path, typ, allowed in keys:
        if path.startswith("sweep."):
            where = "[sweep]\n" + path.split(".", 1)[1] + " = {v}\n[sweep.vary]\n\"scene.n_particles\" = [1, 2]\n"
            make = lambda v, w=where: BASE + w.format(v=v)
        else:
            make = lambda v, p=path: set_key(BASE, p, v)
        m = re.match(r"^([\[(])(\S+), (\S+)([\])])", allowed)
        if typ in ("real number", "integer") and m:
            lo, hi = float(m.group(2)), float(m.group(3))
            below = lo if m.group(1) == "(" else (lo - max(1.0, abs(lo)) if typ == "integer" else
                                                  lo - max(1e-3, abs(lo) * 1e-3))
            above = hi if m.group(4) == ")" else (hi + max(1.0, abs(hi)) if typ == "integer" else
                                                  hi * (1 + 1e-3) + 1e-3)
            fmt = (lambda x: str(int(x))) if typ == "integer" else repr
            if lo != float("-inf"):
                out.append(refuse(f"{path} below its range", make(fmt(below)), mention=[path]))
            if hi != float("inf"):
                out.append(refuse(f"{path} above its range", make(fmt(above)), mention=[path]))
            if typ == "real number":
                for v in ("nan", "inf", "-inf"):
                    out.append(refuse(f"{path} = {v}", make(v), mention=[path]))
            out.append(refuse(f"{path} as a string", make('"1"'), mention=[path]))
        elif typ == "boolean":
            out.append(refuse(f"{path} as an integer", make("1"), mention=[path]))
        elif typ == "string" and allowed.startswith("one of"):
            out.append(refuse(f"{path} not a choice", make('"no_such_choice"'), mention=[path]))
            out.append(refuse(f"{path} as a number", make("3"), mention=[path]))
        out.append(refuse(f"{path} as an array", make("[1, 2]"), mention=[path]))
        out.append(refuse(f"{path} via --set out of type",
                          BASE, ["check", "case.toml", "--set", path + "=[[1]]"], mention=[path]))
    return out


def syntax_entries():
    bad = {
        "unterminated string": 'output.name = "abc\n',
        "unterminated multi-line string": 'output.name = """abc\n',
        "unterminated literal string": "output.name = 'abc\n",
        "bad escape": 'output.name = "a\\qb"\n',
        "duplicate key": "[scene]\nn_particles = 3\nn_particles = 4\n",
        "duplicate table": "[scene]\n[scene]\n",
        "missing value": "[scene]\nn_particles =\n",
        "missing equals": "[scene]\nn_particles 3\n",
        "unclosed table header": "[scene\n",
        "unclosed array": "[sweep.vary]\n\"scene.n_particles\" = [1, 2\n",
        "bad number": "[scene]\nn_particles = 3x\n",
        "leading zero": "[scene]\nn_particles = 03\n",
        "bad float": "[contact]\nrestitution = .9\n",
        "integer overflow": "[scene]\nn_particles = 99999999999999999999999\n",
        "inline table unclosed": "scene = {type = \"column1d\"\n",
        "key with space": "[scene]\nn particles = 3\n",
        "bare text": "hello world\n",
        "lone bracket": "]\n",
        "array of tables where a table is": "[[scene]]\ntype = \"column1d\"\n",
        "control character in string": 'output.name = "a\x01b"\n',
        "nul byte in file": "[scene]\nn_particles = 3\x00\n",
        "invalid utf-8": b"[output]\nname = \"\xff\xfe\"\n",
        "only a BOM and garbage": b"\xef\xbb\xbf=\n",
        "date where a number is": "[contact]\nrestitution = 1979-05-27\n",
        "value after value": "[scene]\nn_particles = 3 4\n",
    }
    out = []
    for name, text in bad.items():
        case = text if isinstance(text, bytes) else text
        out.append(refuse("syntax: " + name, case))
    return out


def structure_entries():
    e = [
        refuse("scalar where a table is", "scene = 5\n", mention=["scene"]),
        refuse("string where a table is", 'contact = "hard"\n', mention=["contact"]),
        refuse("unknown top-level table", BASE + "[scenery]\ntype = 1\n", mention=["scenery"]),
        refuse("unknown key with suggestion", set_key(BASE, "contact.restitutoin", "0.9"),
               mention=["restitutoin"]),
        refuse("unknown deep key", BASE + "[scene.sub.deeper]\nx = 1\n", mention=["scene.sub"]),
        refuse("sweep.vary not a table", BASE + "[sweep]\nvary = 3\n", mention=["sweep.vary"]),
        refuse("sweep.vary empty list", BASE + '[sweep.vary]\n"scene.n_particles" = []\n',
               mention=["scene.n_particles"]),
        refuse("sweep.vary unknown key", BASE + '[sweep.vary]\n"scene.nparticles" = [1, 2]\n',
               mention=["scene.nparticles"]),
        refuse("sweep.vary of a sweep key", BASE + '[sweep.vary]\n"sweep.jobs" = [1, 2]\n',
               mention=["sweep.jobs"]),
        refuse("sweep.vary out of range", BASE + '[sweep.vary]\n"contact.restitution" = [0.5, 2.0]\n',
               mention=["contact.restitution"]),
        refuse("sweep.vary wrong type", BASE + '[sweep.vary]\n"scene.n_particles" = ["a"]\n',
               mention=["scene.n_particles"]),
        refuse("sweep.vary nested arrays", BASE + '[sweep.vary]\n"scene.n_particles" = [[1], [2]]\n',
               mention=["scene.n_particles"]),
        refuse("sweep without vary", BASE, ["sweep", "case.toml"], mention=["sweep.vary"]),
    ]
    return e


def limit_entries():
    deep_arrays = "x = " + "[" * 100000 + "]" * 100000 + "\n"
    deep_tables = "x = " + "{a = " * 100000 + "1" + "}" * 100000 + "\n"
    e = [
        refuse("arrays nested 100000 deep", deep_arrays, mention=["nested"]),
        refuse("inline tables nested 100000 deep", deep_tables, mention=["nested"]),
        refuse("arrays nested 7000 deep", "x = " + "[" * 7000 + "]" * 7000 + "\n", mention=["nested"]),
        refuse("inline tables nested 5000 deep", "x = " + "{a = " * 5000 + "1" + "}" * 5000 + "\n",
               mention=["nested"]),
        refuse("a 10 MB case file", BASE + "# " + "x" * (10 << 20) + "\n", mention=["case.toml"]),
        refuse("the case file is /dev/zero", None, ["check", "/dev/zero"], mention=["/dev/zero"]),
        refuse("run /dev/zero", None, ["run", "/dev/zero"], mention=["/dev/zero"]),
        refuse("the case file is /proc/self/mem", None, ["run", "/proc/self/mem"],
               mention=["/proc/self/mem"]),
        refuse("the case file is a folder", None, ["check", "."]),
        refuse("the case file does not exist", None, ["check", "nope.toml"], mention=["nope.toml"]),
        refuse("samples without end", set_key(set_key(BASE, "output.sample_interval", "1e-12"),
                                               "protocol.max_time", "1000.0"),
               ["run", "-q", "case.toml"], mention=["output.sample_interval"]),
        refuse("samples without end, check", set_key(set_key(BASE, "output.sample_interval",
                                                             "1e-12"), "protocol.max_time", "1000.0"),
               mention=["output.sample_interval"]),
        refuse("a sweep of 2^20 points",
               BASE + "[sweep.vary]\n" + "\n".join(
                   f'"{k}" = [{", ".join(v for v in vals)}]' for k, vals in [
                       ("contact.restitution", [f"0.{50 + i}" for i in range(32)]),
                       ("tap.amplitude_over_d", [f"{1 + i}.0" for i in range(32)]),
                       ("tap.frequency", [f"{10 + i}.0" for i in range(32)]),
                       ("scene.n_particles", [str(1 + i) for i in range(32)])]) + "\n",
               ["sweep", "-q", "case.toml"], mention=["sweep"]),
        refuse("a sweep of 2^20 points, check",
               BASE + "[sweep]\nensemble = 1000\n[sweep.vary]\n"
               + '"scene.n_particles" = [' + ", ".join(str(i) for i in range(1, 1001)) + "]\n",
               mention=["sweep"]),
    ]
    return e


def name_entries():
    names = {
        "parent folder": '"../x"', "grandparent": '"../../x"', "down and up": '"s/../../y"',
        "absolute": '"/tmp/tapdecay_hostile_abs"', "slash": '"a/b"', "newline": '"a\\nb"',
        "nul": '"a\\u0000b"', "tab": '"a\\tb"', "hidden": '".x"', "dot": '"."', "dotdot": '".."',
        "too long": '"' + "a" * 300 + '"', "backslash": '"a\\\\b"', "space only": '" "',
        "quote": '"a\\"b"', "star": '"a*b"', "unicode slash": '"a\\u2215b"',
    }
    e = []
    for what, v in names.items():
        e.append(refuse("output.name " + what, set_key(BASE, "output.name", v),
                        ["run", "-q", "case.toml"], mention=["output.name"]))
    for what, v in {"nul": '"a\\u0000b"', "newline": '"out\\nx"'}.items():
        e.append(refuse("output.directory " + what, set_key(BASE, "output.directory", v),
                        ["run", "-q", "case.toml"], mention=["output.directory"]))
    e.append(refuse("output.name via --set traversal", BASE,
                    ["run", "-q", "case.toml", "--set", 'output.name="../../z"'],
                    mention=["output.name"]))
    e.append(refuse("unsafe case file stem", BASE, ["run", "-q", "we ird\nname.toml"],
                    files={"we ird\nname.toml": BASE}, mention=["output.name"]))
    return e


def set_entries():
    sets = {
        "no equals": ["scene.n_particles"], "empty key": ["=3"], "unterminated quote": ['output.name="a'],
        "text after value": ["scene.n_particles=1 2"], "two lines": ["scene.n_particles=1\nfoo=2"],
        "unknown key": ["scene.nparticles=3"], "out of range": ["contact.restitution=2"],
        "array for scalar": ["scene.n_particles=[1,2]"], "table for scalar": ["scene.n_particles={a=1}"],
        "empty value": ["scene.n_particles="], "sweep empty": ["sweep.vary.scene.n_particles=[]"],
        "sweep bad value": ["sweep.vary.contact.restitution=[0.5, 7]"],
        "nan": ["contact.restitution=nan"], "bare word for a number": ["scene.n_particles=three"],
        "a table key": ["scene=3"],
    }
    e = []
    for what, s in sets.items():
        args = ["check", "case.toml"]
        for x in s:
            args += ["--set", x]
        mention = ["--set"]
        e.append(refuse("--set " + what, BASE, args, mention=mention))
    return e


def cross_entries():
    return [
        refuse("friction in column1d", set_key(BASE, "contact.friction", "0.5"),
               mention=["contact.friction"]),
        refuse("periodic sides in column1d", set_key(BASE, "scene.lateral_boundary", '"periodic"'),
               mention=["scene.lateral_boundary"]),
        refuse("bsr with box3d", set_key(set_key(BASE, "scene.engine", '"bsr"'), "scene.type",
                                         '"box3d"').replace('type = "column1d"\n', ""),
               mention=["scene"]),
        refuse("bsr wall contact_distance = 0", set_key(set_key(BASE, "scene.engine", '"bsr"'),
                                                        "bsr.wall_parameters",
                                                        '"contact_distance = 0"'),
               mention=["bsr.wall_parameters"]),
        refuse("bsr wall parameters garbage", set_key(set_key(BASE, "scene.engine", '"bsr"'),
                                                      "bsr.wall_parameters", '"= = ="'),
               mention=["bsr.wall_parameters"]),
        refuse("bsr kernel parameters unknown", set_key(set_key(BASE, "scene.engine", '"bsr"'),
                                                        "bsr.kernel_parameters", '"no_such = 1"'),
               mention=["bsr.kernel_parameters"]),
        refuse("bsr kernel parameter nan", set_key(set_key(BASE, "scene.engine", '"bsr"'),
                                                   "bsr.kernel_parameters", '"stiffness = nan"'),
               mention=["bsr.kernel_parameters"]),
        refuse("contact_time 5e-324", set_key(BASE, "contact.contact_time", "5e-324"),
               ["run", "-q", "case.toml"], mention=["contact.contact_time"]),
        refuse("diameter 1e-300", set_key(BASE, "particles.diameter", "1e-300"),
               ["run", "-q", "case.toml"], mention=["particles.diameter"]),
        refuse("density 1e-300", set_key(BASE, "particles.density", "1e-300"),
               ["run", "-q", "case.toml"], mention=["particles.density"]),
        refuse("frequency 5e-324", set_key(BASE, "tap.frequency", "5e-324"),
               ["run", "-q", "case.toml"], mention=["tap.frequency"]),
        refuse("frequency 1e-300", set_key(BASE, "tap.frequency", "1e-300"),
               ["run", "-q", "case.toml"], mention=["tap.frequency"]),
        refuse("gravity 1e-300", set_key(BASE, "scene.gravity", "1e-300"),
               ["run", "-q", "case.toml"], mention=["scene.gravity"]),
        refuse("amplitude 1e-300", set_key(BASE, "tap.amplitude_over_d", "1e-300"),
               ["run", "-q", "case.toml"], mention=["tap.amplitude_over_d"]),
    ]


def hdf5_bytes():
    return b"\x89HDF\r\n\x1a\n" + b"\x00" * 200


def cg_entries():
    return [
        refuse("cg of a text file", None, ["cg", "r.h5"], files={"r.h5": "not hdf5\n"},
               mention=["r.h5"]),
        refuse("cg of a truncated HDF5 file", None, ["cg", "r.h5"], files={"r.h5": hdf5_bytes()},
               mention=["r.h5"]),
        refuse("cg of a missing file", None, ["cg", "nope.h5"], mention=["nope.h5"]),
        refuse("cg of an empty file", None, ["cg", "r.h5"], files={"r.h5": ""}, mention=["r.h5"]),
        refuse("cg of a folder", None, ["cg", "."]),
        refuse("fit of a missing table", None, ["fit", "nope.csv"], mention=["nope.csv"]),
        refuse("fit of garbage", None, ["fit", "t.csv"], files={"t.csv": "a,b\nx,y\n"}),
        survive("fit of nan rows", None, ["fit", "t.csv"],
                files={"t.csv": "n,tau\n1,nan\n2,nan\n3,nan\n"}, codes=(0,),
                mention=["non-finite"]),
        refuse("theory with a bad --n", BASE, ["theory", "case.toml", "--n", "a:b"], mention=["--n"]),
        refuse("theory with N = 0", BASE, ["theory", "case.toml", "--n", "0"], mention=["--n"]),
        refuse("theory with a huge range", BASE, ["theory", "case.toml", "--n", "1:99999999999"],
               mention=["--n"]),
        refuse("unknown subcommand", None, ["frobnicate"]),
        refuse("run without a case", None, ["run"]),
        refuse("sweep with negative jobs", BASE, ["sweep", "case.toml", "--jobs", "-1"]),
    ]


def import_entries():
    """`tapdecay import mercury` of malformed MercuryDPM files (docs/import.md): exit 2 naming the
    file and line, nothing written."""
    def particle(z):
        return f"0 0 {z} 0 0 0 0.0025 0 0 0 0 0 0 0\n"
    bed = particle(0.0025) + particle(0.0075) + particle(0.0125)
    step0, step1 = "3 0 0 0 0 1 1 1\n" + bed, "3 0.001 0 0 0 1 1 1\n" + bed
    ene = "time gravitEnergy traKineticEnergy rotKineticEnergy elasticEnergy\n"
    args = ["import", "mercury", "case.toml", "m"]

    def bad(name, data, mention, ene_text=ene):
        files = {"m.data": data}
        if ene_text is not None:
            files["m.ene"] = ene_text
        return refuse("import: " + name, BASE, args, files=files, mention=mention)
    return [
        bad("truncated time step", step0 + "3 0.001 0 0 0 1 1 1\n" + particle(0.0025),
            ["m.data:6:", "truncated"]),
        bad("N above the lines", step0.replace("3 0 ", "4 0 ", 1) + step1, ["m.data:1:"]),
        bad("N below the lines", step0.replace("3 0 ", "2 0 ", 1) + step1, ["m.data:"]),
        bad("non-numeric value", step0.replace("0.0075", "x0.0075") + step1, ["m.data:3:"]),
        bad("infinite value", step0.replace("0.0075", "inf") + step1, ["m.data:3:", "finite"]),
        bad("empty .data", "", ["m.data"]),
        bad("missing .ene", step0 + step1, ["m.ene"], ene_text=None),
        bad("garbage .ene", step0 + step1, ["m.ene:2:"], ene_text=ene + "0 1 2 zz 4\n"),
        bad("particle count other than the case's",
            "2 0 0 0 0 1 1 1\n" + particle(0.0025) + particle(0.0075), ["scene.n_particles"]),
        refuse("import: no .data", BASE, args, mention=["m.data"]),
        survive("import: a valid MercuryDPM run", BASE, args + ["-o", "m.h5"],
                files={"m.data": step0 + step1, "m.ene": ene}, codes=(0, 3)),
    ]


def survivor_entries():
    bsr = set_key(BASE, "scene.engine", '"bsr"')
    return [
        survive("bsr: max_time inside the tap", set_key(bsr, "tap.frequency", "0.5")
                .replace("max_time = 5.0", "max_time = 0.3"), codes=(3,)),
        survive("dem: max_time inside the tap", set_key(BASE, "tap.frequency", "0.5")
                .replace("max_time = 5.0", "max_time = 0.3"), codes=(3,)),
        survive("bsr eulerian: max_time inside the tap",
                set_key(set_key(set_key(bsr, "bsr.discretisation", '"eulerian"'), "tap.frequency",
                                "0.5"), "bsr.energy_budget", "false")
                .replace("max_time = 5.0", "max_time = 0.3"), codes=(3,)),
        survive("unstable dt stops", set_key(set_key(set_key(set_key(
            BASE, "integrator.dt_over_tc", "0.5"), "integrator.allow_unstable", "true"),
            "scene.n_particles", "10"), "contact.restitution", "0.98")
            .replace("contact_time = 1e-4", "contact_time = 1e-5"), codes=(1,)),
        survive("CRLF line endings", BASE.replace("\n", "\r\n"), codes=(0,)),
        survive("a BOM", "\ufeff" + BASE, codes=(0, 2)),
        survive("comments everywhere", BASE.replace("\n", "  # c\n"), codes=(0,)),
        survive("a normal run", BASE, codes=(0,)),
        survive("a normal bsr run", bsr, codes=(0, 3)),
        survive("no file written", set_key(BASE, "output.write_file", "false"), codes=(0,)),
        survive("tiny sweep", BASE + '[sweep.vary]\n"scene.n_particles" = [1, 2]\n',
                ["sweep", "-q", "case.toml"], codes=(0,)),
    ]


def full_disk_entries():
    """Writes that fail part-way (a file-size limit stands in for a full disk): exit 1 with the
    reason, no run file under its final name that does not open, no .part left."""
    big = set_key(set_key(BASE, "output.trajectories", "true"), "output.sample_interval", "1e-4")
    sweep = big + '[sweep.vary]\n"scene.n_particles" = [2, 3, 4, 5]\n'
    e = []
    for kib in (1, 8, 64):
        e.append(survive(f"full disk at {kib} KiB: run", big, codes=(1,), file_limit_kib=kib,
                         mention=["File too large"]))
        e.append(survive(f"full disk at {kib} KiB: sweep", sweep, ["sweep", "-q", "case.toml"],
                         codes=(1,), file_limit_kib=kib))
    return e


def all_entries(tapdecay):
    return (syntax_entries() + structure_entries() + range_entries(schema(tapdecay)) +
            limit_entries() + name_entries() + set_entries() + cross_entries() + cg_entries() +
            import_entries() + survivor_entries() + full_disk_entries())


def files_under(root):
    out = set()
    for d, _, fs in os.walk(root):
        for f in fs:
            out.add(os.path.relpath(os.path.join(d, f), root))
    return out


def opens_as_run_file(path):
    try:
        import h5py
        with h5py.File(path, "r") as f:
            return "summary" in f
    except Exception:  # noqa: BLE001 (any failure to open is the finding)
        return False


def check_entry(tapdecay, entry, timeout):
    root = tempfile.mkdtemp(prefix="tdhostile_")
    work = os.path.join(root, "a", "b")
    os.makedirs(work)
    try:
        if entry.case is not None:
            data = entry.case if isinstance(entry.case, bytes) else entry.case.encode()
            with open(os.path.join(work, "case.toml"), "wb") as fh:
                fh.write(data)
        for name, text in entry.files.items():
            data = text if isinstance(text, bytes) else text.encode()
            with open(os.path.join(work, name), "wb") as fh:
                fh.write(data)
        before = files_under(root)
        abs_probe = "/tmp/tapdecay_hostile_abs.h5"
        if os.path.exists(abs_probe):
            os.remove(abs_probe)
        t0 = time.monotonic()
        cmd = [tapdecay] + entry.args
        if entry.file_limit_kib:
            cmd = ["bash", "-c", f'ulimit -f {entry.file_limit_kib}; exec "$@"', "bash"] + cmd
        try:
            p = subprocess.run(cmd, cwd=work, capture_output=True, timeout=timeout,
                               start_new_session=True)
        except subprocess.TimeoutExpired:
            return f"no answer within {timeout} s"
        wall = time.monotonic() - t0
        err = p.stderr.decode(errors="replace") + p.stdout.decode(errors="replace")
        if p.returncode < 0:
            return f"killed by signal {signal.Signals(-p.returncode).name}: {err[-300:]}"
        new = files_under(root) - before
        if os.path.exists(abs_probe):
            new.add(abs_probe)
            os.remove(abs_probe)
        if entry.refuse:
            problems = []
            if p.returncode != 2:
                problems.append(f"exit {p.returncode}, not 2")
            missing = [m for m in entry.mention if m.lower() not in err.lower()]
            if missing:
                problems.append(f"message does not name {missing}")
            if new:
                problems.append(f"wrote {sorted(new)[:5]}")
            if problems:
                return "; ".join(problems) + f" [{err.strip()[:240]!r}]"
            return None
        problems = []
        if p.returncode not in entry.codes:
            problems.append(f"exit {p.returncode}, expected one of {entry.codes}")
        missing = [m for m in entry.mention if m.lower() not in err.lower()]
        if missing:
            problems.append(f"message does not name {missing}")
        for f in new:
            if (f.endswith(".h5") and not f.endswith(("results.h5", ".cg.h5")) and
                    not opens_as_run_file(os.path.join(root, f))):
                problems.append(f"{f} does not open as a run file")
            if f.endswith(".part") or ".part." in f:
                problems.append(f"left {f}")
        if problems:
            return "; ".join(problems) + f" [{err.strip()[:240]!r}] ({wall:.1f} s)"
        return None
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tapdecay", required=True)
    ap.add_argument("--only", default="")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--timeout", type=float, default=10.0)
    a = ap.parse_args()
    tapdecay = os.path.abspath(a.tapdecay)
    entries = [e for e in all_entries(tapdecay) if a.only in e.name]
    if a.list:
        for e in entries:
            print(("refuse  " if e.refuse else "survive ") + e.name)
        print(f"{len(entries)} entries")
        return 0
    failed = 0
    for e in entries:
        why = check_entry(tapdecay, e, a.timeout)
        if why:
            failed += 1
            print(f"FAIL {e.name}: {why}")
    print(f"{len(entries) - failed} of {len(entries)} hostile inputs handled "
          f"({sum(e.refuse for e in entries)} refusals, {sum(not e.refuse for e in entries)} survivors)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
