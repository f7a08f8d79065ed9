#!/usr/bin/env bash
# The collisional_eulerian column of N = 5 to rest through the protocol (docs/bsr.md,
# "collisional_eulerian: measured", N = 5): eps = 0.9, A/d = 2, f = 30 Hz, t_c = 1e-5 s, first-order
# fluxes, bsr.method = adams, a grid of HEIGHT d (default 210: the window of the spread column,
# docs/bsr.md "The window"; the DEM's bodies span 188 d at 0.5 s), at the cells per d in CELLS (default "4 8 16") and the tolerances in
# RTOLS (default 1e-6); N in NP (default 5); MAXTIME, if set, is protocol.max_time (a run that
# ends there is not at rest: its E(t) and Eq. 17 residual so far). Prints each run's summary and
# its CPU seconds.
#   CELLS="4 8" bash bench/bsr_eulerian_n5.sh build/src/cli/tapdecay OUTDIR > bench/results/bsr_eulerian_n5.txt
set -euo pipefail
td=$(realpath "$1")
out=$(realpath -m "$2")
mkdir -p "$out"
cd "$(dirname "$0")/.."
np=${NP:-5}
echo "# $(date -u +%F) $(uname -n), $(nproc) cores (the 2-core sandbox, shared with other jobs)"
TIMEFORMAT="CPU %U s user + %S s sys, wall %R s"
for rtol in ${RTOLS:-1e-6}; do
  for n in ${CELLS:-4 8 16}; do
    echo "## N = $np, d/$n, rtol $rtol, adams, ${HEIGHT:-210} d${MAXTIME:+, to $MAXTIME s}"
    time "$td" run cases/quickstart.toml --set scene.engine=bsr --set bsr.kernel=collisional_eulerian \
      --set bsr.discretisation=eulerian --set bsr.reconstruction=first_order \
      --set bsr.grid_height_over_d=${HEIGHT:-210} --set scene.n_particles=$np --set contact.restitution=0.9 \
      --set bsr.nodes_per_particle=$n --set bsr.rtol=$rtol --set bsr.method=adams \
      ${MAXTIME:+--set protocol.max_time=$MAXTIME} \
      --set output.directory="$out" --set output.name="n${np}_d${n}_rtol${rtol}${MAXTIME:+_to$MAXTIME}" -q 2>&1 |
      grep -v "^wrote " || true
  done
done
