#!/usr/bin/env bash
# The collisional_eulerian single ball through the protocol (docs/bsr.md, "collisional_eulerian:
# measured"): N = 1, eps = 0.9, A/d = 2, f = 30 Hz, t_c = 1e-5 s, first-order fluxes, a 12 d grid,
# at d/8, d/16, d/32 and CVODE rtol 1e-6 (the default) and 1e-8; prints each run's summary
# (tau_r, launch, Eq. 17 residual, CVODE counters, wall time). METHOD (default bdf_band) is
# bsr.method; RTOLS (default "1e-6 1e-8") the tolerances run.
#   bash bench/bsr_eulerian_collisional_rest.sh build/src/cli/tapdecay OUTDIR > bench/results/bsr_eulerian_collisional_rest.txt
#   bash bench/bsr_eulerian_collisional_rest.sh build/src/cli/tapdecay OUTDIR adams > bench/results/bsr_eulerian_collisional_rest_adams.txt
set -euo pipefail
td=$(realpath "$1")
out=$(realpath -m "$2")
method=${3:-bdf_band}
mkdir -p "$out"
cd "$(dirname "$0")/.."
echo "# $(date -u +%F) $(uname -n), $(nproc) cores (the 2-core sandbox, shared with other jobs)"
for rtol in ${RTOLS:-1e-6 1e-8}; do
  for n in 8 16 32; do
    echo "## d/$n, rtol $rtol, $method"
    "$td" run cases/quickstart.toml --set scene.engine=bsr --set bsr.kernel=collisional_eulerian \
      --set bsr.discretisation=eulerian --set bsr.reconstruction=first_order \
      --set bsr.grid_height_over_d=12 --set scene.n_particles=1 --set contact.restitution=0.9 \
      --set bsr.nodes_per_particle=$n --set bsr.rtol=$rtol --set bsr.method=$method --set output.directory="$out" \
      --set output.name="ball_d${n}_rtol${rtol}_$method" -q | grep -v "^wrote "
  done
done
