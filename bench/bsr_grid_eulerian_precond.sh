#!/usr/bin/env bash
# BDF + GMRES with the column preconditioner (column_preconditioner.hpp) against Adams on the 2D/3D
# Eulerian solver (docs/bsr.md, "The 2D/3D Eulerian solver"): laterally uniform and rippled beds,
# struck and at rest on the base, 2D and 3D. Raw output: bench/results/bsr_grid_eulerian_precond.txt.
# Run from the repository root after building the target tapdecay_bsr_grid_eulerian.
set -uo pipefail
B=build/bench/tapdecay_bsr_grid_eulerian
T="timeout 240"
echo "# $(date -u) $(uname -n): 2-core sandbox shared with other helpers (load $(cut -d' ' -f1-3 /proc/loadavg)); CPU times are this thread's"
echo "## 2D slot 4 d wide, d/4, 2 layers, struck, 0.2 ms, default atol (1e-2 rho_vac; m/s on q); each method capped at 20000 steps (CVODE's band preconditioner, bdf_gmres: bench/results/bsr_grid_eulerian.txt, it stalls)"
for bed in rippled uniform; do
  U=""; [ $bed = uniform ] && U=1
  env ${U:+UNIFORM=1} MAX_STEPS=20000 stdbuf -oL $T $B 2 4 4 2 2e-4 adams,bdf_gmres_col
done
echo "## the same beds at rest on the base (no strike), 2 ms; Adams capped at 20000 steps"
for bed in rippled uniform; do
  U=""; [ $bed = uniform ] && U=1
  env REST=1 ${U:+UNIFORM=1} MAX_STEPS=20000 stdbuf -oL $T $B 2 4 4 2 2e-3 adams,bdf_gmres_col
done
echo "## 3D box 10 d x 10 d, d/4, 4 layers, periodic, struck, 1 us; capped at 400 steps"
for bed in rippled uniform; do
  U=""; [ $bed = uniform ] && U=1
  env ${U:+UNIFORM=1} MAX_STEPS=400 stdbuf -oL $T $B 3 10 4 4 1e-6 adams,bdf_gmres_col
done
echo "# end $(date -u)"
