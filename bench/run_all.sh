#!/bin/bash
# Runs every benchmark and writes bench/results/ and docs/figures/dt_study.png (about 5 minutes on
# 2 idle cores). BUILD selects the build folder (default build/); extra arguments go to fig2.py,
# e.g. --wait-quiet 300 on a shared machine.
#   bash bench/run_all.sh
#   BUILD=/tmp/build bash bench/run_all.sh --wait-quiet 300
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
PY=/usr/bin/python3
mkdir -p "$BUILD/bench"
"$BUILD/bench/tapdecay_dt_study" --out "$BUILD/bench/dt_study.json" | tee "$BUILD/bench/dt_study.txt"
cp "$BUILD/bench/dt_study.json" "$BUILD/bench/dt_study.txt" bench/results/
$PY bench/plot_dt_study.py "$BUILD/bench/dt_study.json" -o bench/results \
  --copy-figure docs/figures/dt_study.png
$PY bench/fig2.py --tapdecay "$BUILD/src/cli/tapdecay" --out "$BUILD/bench/fig2" \
  --results bench/results "$@"
if command -v lmp >/dev/null; then
  $PY bench/lammps/compare.py --dt-study "$BUILD/bench/tapdecay_dt_study" --results bench/results
else
  echo "lmp not found: LAMMPS comparison skipped (apt-get install -y lammps)" >&2
fi
