"""The rest-time theory and the Eq. 5 fit, from tapdecay's C++ (src/theory/): nothing here computes
an equation itself.

Three ways in, all through the tapdecay binary (build/src/cli/tapdecay, or $TAPDECAY, or the one
on PATH):
- formulas, element-wise over numpy arrays (broadcast): one long-lived ``tapdecay theory --eval``
  process answers a line per value (src/theory/commands.hpp lists the names);
- fit_rest_time: ``tapdecay fit`` on a CSV of (set, n, tau, sigma), the one Eq. 5 fitter;
- predictions: ``tapdecay theory CASE --json`` (v_peak from the case's tap.waveform).
A value out of a formula's range comes back as nan, as numpy would give.
"""

import atexit
import csv
import io
import json
import os
import shutil
import subprocess
import threading

import numpy as np

import tdio

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_TAPDECAY = os.path.join(HERE, "..", "build", "src", "cli", "tapdecay")
CHUNK = 1000  # lines a round trip: far below a pipe's buffer, so neither side blocks


def find_tapdecay(explicit=None):
    for cand in (explicit, os.environ.get("TAPDECAY"), DEFAULT_TAPDECAY, shutil.which("tapdecay")):
        if cand and os.path.isfile(cand) and os.access(cand, os.X_OK):
            return os.path.abspath(cand)
    raise tdio.TdioError("no tapdecay binary: build it (scripts/build.sh) or pass --tapdecay")


class _Evaluator:
    """``tapdecay theory --eval`` kept open for the life of the interpreter."""

    def __init__(self):
        self.proc = None
        self.lock = threading.Lock()

    def _start(self):
        self.proc = subprocess.Popen([find_tapdecay(), "theory", "--eval"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        atexit.register(self.close)

    def close(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)

    def lines(self, requests):
        out = []
        with self.lock:
            if self.proc is None or self.proc.poll() is not None:
                self._start()
            for k in range(0, len(requests), CHUNK):
                part = requests[k:k + CHUNK]
                self.proc.stdin.write("".join(r + "\n" for r in part))
                self.proc.stdin.flush()
                out += [self.proc.stdout.readline().strip() for _ in part]
        return out


_EVALUATOR = _Evaluator()


def evaluate(name, *args):
    """Formula `name` of src/theory/commands.hpp element-wise over the broadcast args."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    shape = arrays[0].shape
    flat = [a.ravel() for a in arrays]
    requests = [" ".join([name] + [repr(float(a[i])) for a in flat]) for i in range(flat[0].size)]
    answers = _EVALUATOR.lines(requests)
    bad = [a for a in answers if a.startswith("error")]
    if bad:
        raise ValueError(f"tapdecay theory --eval {name}: {bad[0]}")
    values = np.array([float(a) for a in answers], dtype=float).reshape(shape)
    return values if shape else float(values)


# --------------------------------------------------------------------------- formulas

def rest_collisions(eps, threshold, energy_ratio=1.0):
    """n_r, collisions until E/E0 = threshold, self-consistent (Eq. 11)."""
    return evaluate("rest_collisions", eps, threshold, energy_ratio)


def alpha(eps, v0, gravity, n_r):
    """Eq. 15: (2 v0/g) sum_{i=1}^{n_r} eps^i."""
    return evaluate("alpha", eps, v0, gravity, n_r)


def alpha_self_consistent(eps, v0, gravity, threshold):
    """Eq. 15 with the self-consistent n_r of Eq. 11 for a launch at v0 = v_peak (E_launch = E0):
    the alpha of Eq. 21 with eps -> eps^D when eps is given as eps^D."""
    return alpha(eps, v0, gravity, rest_collisions(eps, threshold))


def gamma_launch(v0, gravity):
    """Eq. 7 / 9: the flight time 2 v0/g."""
    return evaluate("gamma_launch", v0, gravity)


def rest_time_model(n, alpha_, beta, gamma):
    """Eq. 5: alpha/N^beta + gamma."""
    return evaluate("rest_time_model", n, alpha_, beta, gamma)


def friction_factor(mu, k1, k2):
    """f(mu) = (1 - k2 mu^k1)/(1 + k2 mu^k1) (Sec. IV C 1)."""
    return evaluate("friction_factor", mu, k1, k2)


def wall_collision_ratio(d, L, eta):
    """Eq. 26: Z_pw/Z_pp = d/(3 sqrt(2) L <eta>)."""
    return evaluate("wall_collision_ratio", d, L, eta)


def restitution_with_walls(eps_pp, eps_pw, ratio):
    """Eq. 22: (eps_pp + r eps_pw)/(1 + r)."""
    return evaluate("restitution_with_walls", eps_pp, eps_pw, ratio)


# --------------------------------------------------------------------------- fits, predictions

FIT_KEYS = ("alpha", "beta", "gamma", "alpha_err", "beta_err", "gamma_err", "chi2", "dof",
            "reduced_chi2")


def fit_rest_time(sets, absolute_sigma=False):
    """Eq. 5 fitted by ``tapdecay fit`` to each (n, tau, sigma) of sets (sigma may be None:
    unweighted). Returns one dict per set, in order: FIT_KEYS (nan where the fit failed),
    converged, message. absolute_sigma: errors from (J^T W J)^-1 as they are; else scaled by
    chi2/dof (sigma as relative weights, scipy's curve_fit default)."""
    sets = list(sets)
    weighted = all(s[2] is not None for s in sets)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["set", "n", "tau"] + (["sigma"] if weighted else []))
    for k, (n, tau, sigma) in enumerate(sets):
        cols = [np.asarray(n, dtype=float), np.asarray(tau, dtype=float)]
        if weighted:
            cols.append(np.broadcast_to(np.asarray(sigma, dtype=float), cols[0].shape))
        for row in zip(*cols):
            w.writerow([k] + [repr(float(x)) for x in row])
    cmd = [find_tapdecay(), "fit", "-"] + (["--absolute-sigma"] if absolute_sigma else [])
    proc = subprocess.run(cmd, input=buf.getvalue(), capture_output=True, text=True)
    if proc.returncode != 0:
        raise tdio.TdioError(f"tapdecay fit: {proc.stderr.strip() or proc.stdout.strip()}")
    by_set = {int(r["set"]): r for r in json.loads(proc.stdout)}
    out = []
    for k in range(len(sets)):
        r = by_set.get(k, {"converged": False, "message": "no points"})
        d = {key: (float(r[key]) if r.get(key) is not None else float("nan")) for key in FIT_KEYS}
        d["converged"], d["message"] = bool(r.get("converged")), r.get("message", "")
        out.append(d)
    return out


def predictions(case=None, sets=(), n=None, packing_fraction=None, tapdecay=None):
    """``tapdecay theory [CASE] --json``: the case's predictions (keys in docs/model.md)."""
    cmd = [find_tapdecay(tapdecay), "theory"] + ([case] if case else []) + ["--json"]
    for s in sets:
        cmd += ["--set", s]
    if n is not None:
        cmd += ["--n", n if isinstance(n, str) else ",".join(str(int(x)) for x in n)]
    if packing_fraction is not None:
        cmd += ["--packing-fraction", repr(float(packing_fraction))]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise tdio.TdioError(f"tapdecay theory: {proc.stderr.strip()}")
    return json.loads(proc.stdout)
