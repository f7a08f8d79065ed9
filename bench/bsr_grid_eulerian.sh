#!/usr/bin/env bash
# The 2D/3D Eulerian solver's cost, Adams against BDF + GMRES (docs/bsr.md, "The 2D/3D Eulerian
# solver"); raw output: bench/results/bsr_grid_eulerian.txt. Run from the repository root after
# building the target tapdecay_bsr_grid_eulerian.
set -uo pipefail
B=build/bench/tapdecay_bsr_grid_eulerian
echo "# $(date -u) $(uname -n): 2-core sandbox shared with other helpers (load $(cut -d' ' -f1-3 /proc/loadavg)); CPU times are this thread's"
echo "## 2D slot 4 d wide, d/4, 2 layers, the strike, 0.2 ms; default atol on q (1e-2 rho_vac m/s); BDF+GMRES capped at 2000 steps"
stdbuf -oL $B 2 4 4 2 2e-4 adams
MAX_STEPS=2000 stdbuf -oL $B 2 4 4 2 2e-4 bdf_gmres | tail -n 1
echo "## the same, atol on q x 1e8 (1e-6 of the bed's momentum at 1 m/s)"
ATOLQ=1e8 stdbuf -oL $B 2 4 4 2 2e-4 adams,bdf_gmres
echo "## 3D box 10 d x 10 d, d/4, 4 layers, periodic sides, the strike, 1 us; default atol; BDF+GMRES capped at 40 steps"
stdbuf -oL $B 3 10 4 4 1e-6 adams
MAX_STEPS=40 stdbuf -oL $B 3 10 4 4 1e-6 bdf_gmres | tail -n 1
echo "## the same, atol on q x 1e8"
ATOLQ=1e8 MAX_STEPS=200 stdbuf -oL $B 3 10 4 4 1e-6 adams,bdf_gmres | tail -n 2
echo "# end $(date -u)"
