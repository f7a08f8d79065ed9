#!/usr/bin/python3
"""Table of the Eq. (5) fits tau_r = alpha/N^beta + gamma of tapdecay sweeps, against the paper.

For each data set of each results file (the rows of /fits): beta, alpha and gamma with their
errors, the reduced chi^2, and the theory's alpha and gamma at that (epsilon, A/d) (from the
/points rows of the set: theory_alpha, theory_gamma, launch at v_peak). Then the mean of beta over
the data sets of all files with its standard error (the paper's method), the joint beta of each
file (one beta shared by its sets), and the paper's beta = 0.84 +- 0.01, each difference in units
of the combined uncertainty sqrt(err_1^2 + err_2^2). Fits that did not converge are listed but
left out of the mean.

Sample runs:
    postprocess/beta_table.py runs/fig2a/results.h5 runs/fig2b/results.h5
    postprocess/beta_table.py runs/fig2a/results.h5 --markdown >> report.md
"""

import argparse
import math
import sys

import numpy as np

import tdio

FIT_COLS = ("set", "label", "n_points", "converged", "alpha", "alpha_err", "beta", "beta_err",
            "gamma", "gamma_err", "reduced_chi2")
POINT_COLS = ("set", "theory_alpha", "theory_gamma")
FIT_ATTRS = ("beta_joint", "beta_joint_err")
PAPER_BETA, PAPER_BETA_ERR = 0.84, 0.01  # the paper's value, used if /fits lacks the attributes


def _finite(x):
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def fmt_pm(value, err, pm=" +- "):
    """'0.843 +- 0.012': the error to two significant digits, the value to the same decimal."""
    if not _finite(value):
        return "nan"
    value = float(value)
    if not _finite(err) or float(err) <= 0:
        return f"{value:.4g}"
    err = float(err)
    dec = max(0, 1 - int(math.floor(math.log10(err))))
    if dec > 8 or abs(value) >= 1e6:
        return f"{value:.3e}{pm}{err:.2g}"
    return f"{value:.{dec}f}{pm}{err:.{dec}f}"


def fmt_num(value, sig=4):
    return f"{float(value):.{sig}g}" if _finite(value) else "nan"


def sigma_diff(a, ea, b, eb):
    """(a - b) / sqrt(ea^2 + eb^2), NaN where it is undefined."""
    errs = [e for e in (ea, eb) if _finite(e)]
    comb = math.sqrt(sum(float(e) ** 2 for e in errs)) if errs else float("nan")
    if not (_finite(a) and _finite(b) and _finite(comb) and comb > 0):
        return float("nan")
    return (float(a) - float(b)) / comb


def fmt_sigma(z):
    return f"{z:+.1f} sigma" if _finite(z) else "n/a"


def theory_at_set(points, sid):
    """Theory alpha and gamma of a set, and whether they are the same for all its points."""
    sel = np.asarray(points["set"], dtype=np.int64) == sid
    out = []
    for key in ("theory_alpha", "theory_gamma"):
        vals = np.asarray(points[key], dtype=float)[sel]
        vals = vals[np.isfinite(vals)]
        if vals.size == 0:
            out.append((float("nan"), True))
        else:
            out.append((float(vals.mean()), bool(np.allclose(vals, vals[0], rtol=1e-9))))
    return out


def collect(results_list, tags):
    rows = []
    for res, tag in zip(results_list, tags):
        for fr in tdio.fit_rows(res):
            (ta, a_const), (tg, g_const) = theory_at_set(res["points"], int(fr["set"]))
            rows.append(dict(fr, file=tag, theory_alpha=ta, theory_gamma=tg,
                             theory_const=a_const and g_const, usable=tdio.usable_beta(fr)))
    return rows


def table_cells(rows, multi, pm):
    header = (["file"] if multi else []) + [
        "data set", "points", "beta", "alpha (s)", "gamma (s)", "chi2_red",
        "theory alpha (s)", "theory gamma (s)"]
    body = []
    for r in rows:
        mark = "" if r["usable"] else " (not converged)"
        tmark = "" if r["theory_const"] else "~"
        body.append(([r["file"]] if multi else []) + [
            str(r["label"]) + mark, str(int(r["n_points"])),
            fmt_pm(r["beta"], r["beta_err"], pm), fmt_pm(r["alpha"], r["alpha_err"], pm),
            fmt_pm(r["gamma"], r["gamma_err"], pm), fmt_num(r["reduced_chi2"], 3),
            tmark + fmt_num(r["theory_alpha"]), tmark + fmt_num(r["theory_gamma"])])
    return header, body


def summary_lines(results_list, tags, comb):
    """(text, value) pairs of the comparison block."""
    paper_b, paper_e = PAPER_BETA, PAPER_BETA_ERR
    for res in results_list:
        attrs = res["fits"]["_attrs"]
        if _finite(attrs.get("paper_beta")):
            paper_b = float(attrs["paper_beta"])
            paper_e = float(attrs.get("paper_beta_err", paper_e))
            break
    lines = []
    mean, sem, n = comb["mean"], comb["sem"], comb["n"]
    skipped = f", {comb['n_skipped']} not converged left out" if comb["n_skipped"] else ""
    lines.append((f"beta, mean over {n} data set(s) of {len(results_list)} file(s){skipped}",
                  fmt_pm(mean, sem) + (" (fit error of the one set)" if comb["sem_is_fit_error"]
                                       else " (sem)")))
    lines.append((f"  difference from the paper's {fmt_pm(paper_b, paper_e)}",
                  fmt_sigma(sigma_diff(mean, sem, paper_b, paper_e))))
    lines.append(("  difference from the theory's beta = 1",
                  fmt_sigma(sigma_diff(mean, sem, 1.0, None))))
    for res, tag in zip(results_list, tags):
        attrs = res["fits"]["_attrs"]
        bj, ej = attrs.get("beta_joint"), attrs.get("beta_joint_err")
        lines.append((f"beta, joint fit of {tag} (one beta, per-set alpha, gamma)",
                      f"{fmt_pm(bj, ej)}   vs paper: "
                      f"{fmt_sigma(sigma_diff(bj, ej, paper_b, paper_e))}"))
        if "beta_mean" in attrs:
            lines.append((f"beta, mean over the sets of {tag} as recorded in the file",
                          fmt_pm(attrs.get("beta_mean"), attrs.get("beta_sem"))))
    # Fits with gamma held fixed (alpha, beta free): at the theory's 4 pi f A/g (Eq. 7), as the
    # paper's model defines gamma, and at 2 v_launch/g. Written by tapdecay sweep since the columns
    # beta_gamma_theory / beta_gamma_launch exist; older files lack them.
    for col, what in (("beta_gamma_theory", "gamma held at 4 pi f A/g (Eq. 7)"),
                      ("beta_gamma_launch", "gamma held at 2 v_launch/g")):
        vals = [float(r[col]) for res in results_list for r in tdio.fit_rows(res)
                if col in r and _finite(r[col])]
        if vals:
            m = float(np.mean(vals))
            e = float(np.std(vals, ddof=1) / np.sqrt(len(vals))) if len(vals) > 1 else float("nan")
            lines.append((f"beta with {what}, mean over {len(vals)} set(s)",
                          f"{fmt_pm(m, e)} (sem)   vs paper: "
                          f"{fmt_sigma(sigma_diff(m, e, paper_b, paper_e))}"))
    lines.append(("beta, paper (Windows-Yule et al. 2017, Sec. IV A)", fmt_pm(paper_b, paper_e)))
    return lines


def print_plain(header, body, lines, out):
    widths = [max(len(h), *(len(row[i]) for row in body)) if body else len(h)
              for i, h in enumerate(header)]

    def line(cells):
        return "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()

    out.write("Eq. (5) fits, tau_r = alpha/N^beta + gamma, per data set "
              "(theory: alpha, gamma of Eqs. 7, 15, launch at v_peak)\n")
    out.write(line(header) + "\n")
    out.write("  ".join("-" * w for w in widths) + "\n")
    for row in body:
        out.write(line(row) + "\n")
    out.write("\nComparison (differences in units of the combined uncertainty "
              "sqrt(err_1^2 + err_2^2)):\n")
    width = max(len(k) for k, _ in lines)
    for key, val in lines:
        out.write(f"{key.ljust(width)}  {val}\n")


def print_markdown(header, body, lines, out):
    def esc(c):
        return c.replace("|", "\\|")

    out.write("Eq. (5) fits, tau_r = alpha/N^beta + gamma, per data set "
              "(theory: alpha, gamma of Eqs. 7, 15, launch at v_peak)\n\n")
    out.write("| " + " | ".join(header) + " |\n")
    out.write("|" + "|".join("---" if i < (2 if header[0] == "file" else 1) else "---:"
                             for i in range(len(header))) + "|\n")
    for row in body:
        out.write("| " + " | ".join(esc(c) for c in row) + " |\n")
    out.write("\nDifferences in units of the combined uncertainty sqrt(err_1^2 + err_2^2):\n\n")
    for key, val in lines:
        out.write(f"- {key.strip().replace('+-', '±')}: {val.replace('+-', '±')}\n")


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Print the per-set Eq. (5) fits (beta, alpha, gamma) of tapdecay sweep "
                    "results files, their mean beta and the comparison with the paper's "
                    "beta = 0.84 +- 0.01.",
        epilog="Example: postprocess/beta_table.py runs/fig2a/results.h5 runs/fig2b/results.h5 "
               "--markdown")
    ap.add_argument("results", nargs="+", metavar="RESULTS.h5", help="sweep results files")
    ap.add_argument("--markdown", action="store_true", help="write a Markdown table")
    args = ap.parse_args(argv)

    results = [tdio.read_results(p, points=POINT_COLS, fits=None) for p in args.results]
    for res in results:
        if res["fits"] is None:
            raise tdio.TdioError(f"{res['path']}: missing group /fits (written only when the "
                                 "sweep varies scene.n_particles)")
        tdio.require_columns(res["fits"], FIT_COLS, "/fits", res["path"])
        tdio.require_attrs(res["fits"]["_attrs"], FIT_ATTRS, "/fits", res["path"])
        if res["fits"]["_n"] == 0:
            raise tdio.TdioError(f"{res['path']}: /fits has no rows")
    tags = tdio.unique_tags(args.results)
    rows = collect(results, tags)
    comb = tdio.combine_betas(results)
    multi = len(results) > 1
    pm = " ± " if args.markdown else " +- "
    header, body = table_cells(rows, multi, pm)
    lines = summary_lines(results, tags, comb)
    if args.markdown:
        print_markdown(header, body, lines, sys.stdout)
    else:
        print_plain(header, body, lines, sys.stdout)
    if any(not r["theory_const"] for r in rows):
        sys.stdout.write("~ theory alpha/gamma differ between the points of that set; "
                         "their mean is shown\n")
    return 0


if __name__ == "__main__":
    tdio.run_cli(main)
