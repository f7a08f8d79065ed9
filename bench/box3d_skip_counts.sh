#!/usr/bin/env bash
# How many steps a whole-bed free-flight jump could remove in the box3d scenes of Figs. 5-7: the
# steps of the tap with no active contact (pairs and walls), steps_taken - contact_steps of each
# run's summary, and the pair-list work on pairs that stay open (list pairs against contacts).
# Usage: bash bench/box3d_skip_counts.sh TAPDECAY OUTDIR   (writes OUTDIR/counts.txt)
set -euo pipefail
td=$(realpath "$1")
out=$(realpath -m "$2")
mkdir -p "$out"
cd "$(dirname "$0")/.."
run() {
  local name=$1 rc=0
  shift
  nice -n 10 "$td" run "$@" --set output.directory="$out" --set output.name="$name" > "$out/$name.txt" || rc=$?
  ((rc == 0 || rc == 3)) || { echo "$name failed (exit $rc)" >&2; exit 1; }
}
run fig5_1s cases/fig5.toml --set protocol.max_time=1.0
run fig6_L5_n25 cases/fig6_L5.toml --set scene.n_particles=25
run fig6_L5_n200_2s cases/fig6_L5.toml --set scene.n_particles=200 --set protocol.max_time=2.0
run fig7_mu0_n25_5s cases/fig7.toml --set contact.friction=0 --set scene.n_particles=25 --set protocol.max_time=5.0
run fig7_mu1_n25_5s cases/fig7.toml --set contact.friction=1 --set scene.n_particles=25 --set protocol.max_time=5.0
run fig7_mu1_n100_2s cases/fig7.toml --set contact.friction=1 --set scene.n_particles=100 --set protocol.max_time=2.0
/usr/bin/python3 - "$out" <<'PY' | tee "$out/counts.txt"
import glob, os, sys
import h5py
print(f"{'run':22s} {'N':>5s} {'steps':>10s} {'contact':>10s} {'no-contact':>10s} {'share':>7s}")
for f in sorted(glob.glob(os.path.join(sys.argv[1], "*.h5"))):
    with h5py.File(f, "r") as h:
        a = h["summary"].attrs
        n, st, cs = int(a["n_particles"]), int(a["steps_taken"]), int(a["contact_steps"])
        print(f"{os.path.basename(f)[:-3]:22s} {n:5d} {st:10d} {cs:10d} {st - cs:10d} {(st - cs) / max(st, 1):7.4f}")
PY
