"""tdplot -- shared look of the tapdecay figures.

matplotlib with the Agg backend: the scripts only write PNGs.
"""

import os
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402

# Colours (colour-blind friendly, Okabe-Ito order) and open-symbol markers, one per data set.
COLOURS = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
           "#882255", "#44AA99", "#999933", "#AA4499", "#332288"]
MARKERS = ["o", "s", "^", "D", "v", "p", "h", "<", ">", "*", "P", "X"]

RC = {
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "font.size": 10,
    "axes.labelsize": 11,
    "axes.titlesize": 11,
    "legend.fontsize": 9,
    "legend.framealpha": 0.9,
    "axes.grid": True,
    "grid.alpha": 0.25,
    "grid.linewidth": 0.6,
    "axes.spines.top": True,
    "axes.spines.right": True,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "mathtext.fontset": "dejavusans",
}


def setup():
    """Apply the common rcParams."""
    plt.rcParams.update(RC)


def save(fig, path, dpi=130):
    """tight_layout, create the folder, write the figure, close it and say so."""
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    print(f"wrote {path}")


def colour(i):
    return COLOURS[i % len(COLOURS)]


def marker(i):
    return MARKERS[i % len(MARKERS)]


# The short names the C++ side uses in set labels, and how the paper writes them.
_LABEL_SYMBOLS = [
    (r"\beps_?w\s*=", r"$\\varepsilon_w$ = "),
    (r"\beps\s*=", r"$\\varepsilon$ = "),
    (r"\bA/d\s*=", r"$A/d$ = "),
    (r"\bmu\s*=", r"$\\mu$ = "),
    (r"\bt_c\s*=", r"$t_c$ = "),
    (r"\bL/d\s*=", r"$L/d$ = "),
    (r"\bf\s*=", r"$f$ = "),
    (r"\bN\s*=", r"$N$ = "),
    (r"\bg\s*=", r"$g$ = "),
]


def pretty_label(label):
    """Turn a label such as ``"eps=0.98, A/d=2"`` into mathtext in the paper's notation."""
    out = str(label)
    for pattern, repl in _LABEL_SYMBOLS:
        out = re.sub(pattern, repl, out)
    return out


# Columns of /points that a swept case key maps to, with the paper's symbol and a unit.
KEY_COLUMNS = {
    "restitution": (r"$\varepsilon$", ""),
    "amplitude_over_d": (r"$A/d$", ""),
    "frequency": (r"$f$", " Hz"),
    "diameter": (r"$d$", " m"),
    "gravity": (r"$g$", r" m/s$^2$"),
    "threshold": (r"$E_r/E_0$", ""),
}


def fmt_num(x):
    """Compact number: 0.98, 2, 0.2, 1e-05."""
    x = float(x)
    if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        return f"{x:.3g}"
    return f"{x:.6g}"


def note(ax, text, loc="lower left", **kw):
    """A small grey note in a corner of ``ax``."""
    xs = {"left": (0.02, "left"), "right": (0.98, "right")}
    ys = {"lower": (0.02, "bottom"), "upper": (0.98, "top")}
    vy, hx = loc.split()
    x, ha = xs[hx]
    y, va = ys[vy]
    ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, fontsize=8, color="0.3",
            bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.8", alpha=0.9), **kw)


def log_limits(values, pad=1.6):
    """(lo, hi) for a log axis covering the positive finite ``values`` with a margin."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        return None
    return v.min() / pad, v.max() * pad


def fmt_pow10(x):
    """1e-05 -> '$10^{-5}$'; other numbers as mathtext mantissa x 10^k."""
    x = float(x)
    if x <= 0 or not np.isfinite(x):
        return fmt_num(x)
    k = int(np.floor(np.log10(x) + 1e-12))
    mant = x / 10.0 ** k
    if abs(mant - 1.0) < 1e-9:
        return rf"$10^{{{k}}}$"
    return rf"${mant:.3g} \times 10^{{{k}}}$"
