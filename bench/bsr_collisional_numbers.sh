#!/usr/bin/env bash
# Regenerates every number of the collisional kernel in docs/bsr.md ("collisional: measured" and
# "What the collisional kernel reaches") and the verdict report's collisional rows, from a build in
# build/ (targets tapdecay, tapdecay_bsr_restitution, tapdecay_bsr_work_precision,
# bsr_collisional_test):
#
#   bash bench/bsr_collisional_numbers.sh [--only PARTS] [--runs DIR] [--jobs J]
#
# PARTS, a comma list (default: all of them, in this order; about 3 CPU-hours on the 2-core
# sandbox, most of it the two sweeps):
#   restitution  bench/results/bsr_restitution.txt (R = 30, 1-16 nodes; R = 10, 2 and 8 nodes)
#   tests        bench/results/bsr_collisional_tests.txt: the eps = 1 drift and Eq. 17 residual,
#                the N = 3, 16 nodes run (the tests' printed lines)
#   dem          RUNS/fig2b (the DEM's ensembles on the same points; skipped if present)
#   protocol     bench/results/bsr_collisional_protocol.md: single runs, N = 1, 5, 10, 20
#   compare      bench/results/bsr_collisional_compare.md: E(t) against the DEM, rel. L2 of ln E
#                (RUNS/compare_collisional_*)
#   sweep        bench/results/bsr_collisional_sweep.md: cases/bsr_collisional.toml (single runs)
#   ensemble     bench/results/bsr_collisional_ensemble.md: cases/bsr_collisional_ensemble.toml
#   fast         bench/results/bsr_collisional_ensemble_fast.md: cases/bsr_collisional_ensemble_fast
#                .toml (1 node, bsr.method = verlet; eps = 0.9 and 0.98, ensembles of 4; ~10 CPU-s)
#   wp           bench/results/bsr_collisional_wp.{md,json,png}: tau_r error against CPU time at
#                N = 20 (docs/figures/bsr_collisional_wp.png)
#   report       RUNS/report_collisional/report.md: postprocess/report.py on the ensemble sweep and
#                the comparisons
# Run files go to RUNS (default runs/); a part whose runs exist reuses them (delete RUNS/... to
# redo). Wall times depend on the machine's load; tau_r does not.
set -euo pipefail
cd "$(dirname "$0")/.."
only=all runs=runs jobs=$(nproc 2>/dev/null || echo 2)
while [ $# -gt 0 ]; do
  case $1 in
    --only) only=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    *) echo "usage: $0 [--only PARTS] [--runs DIR] [--jobs J]" >&2; exit 2 ;;
  esac
done
py=/usr/bin/python3 exe=build/src/cli/tapdecay res=bench/results
want() { [ "$only" = all ] || [[ ",$only," == *",$1,"* ]]; }
step() { echo "== $1 ($(date -u +%H:%M:%S))"; }
mkdir -p "$runs" "$res"

if want restitution; then
  step restitution
  {
    echo "# machine: 2-core sandbox shared with other jobs (timings not recorded); $(date -u +%F)"
    echo "# command: build/bench/tapdecay_bsr_restitution --nodes 1,2,4,8,16"
    build/bench/tapdecay_bsr_restitution --nodes 1,2,4,8,16
    printf '\n# the same at rigidity 10 (the O(1/R^2) shift): --rigidity 10 --nodes 2,8\n'
    build/bench/tapdecay_bsr_restitution --rigidity 10 --nodes 2,8 | grep -v '^#'
  } > $res/bsr_restitution.txt
fi
if want tests; then
  step tests
  build/tests/bsr/bsr_collisional_test --gtest_filter='Collisional.*' 2>&1 |
    grep '^\[collisional\]\|OK \]\|FAILED' > $res/bsr_collisional_tests.txt
fi
if want dem && [ ! -f "$runs/fig2b/results.csv" ]; then
  step "dem (fig2b)"
  $exe sweep cases/fig2b.toml --set output.directory="$runs" -j "$jobs" -q
fi
if want protocol; then
  step protocol
  $py bench/bsr_collisional_protocol.py --tapdecay $exe --runs "$runs/collisional_protocol" \
    --dem "$runs/fig2b/results.csv" -o $res --reuse
fi
if want compare; then
  step compare
  $py bench/bsr_collisional_compare.py --tapdecay $exe --runs "$runs" --out $res --reuse
fi
if want sweep; then
  step sweep
  $exe sweep cases/bsr_collisional.toml --set output.directory="$runs" -j "$jobs" -q
  $py bench/bsr_collisional_sweep.py "$runs/bsr_collisional/runs" --dem "$runs/fig2b/results.csv" \
    --tapdecay $exe --json $res/bsr_collisional_sweep.json > $res/bsr_collisional_sweep.md
fi
# One ensemble case: its sweep, then its tables and Eq. 5 fits against fig2b's ensembles.
ensemble_sweep() {
  $exe sweep "cases/$1.toml" --set output.directory="$runs" -j "$jobs" -q
  $py bench/bsr_collisional_sweep.py "$runs/$1/runs" --dem "$runs/fig2b/results.csv" \
    --tapdecay $exe --json "$res/$1.json" > "$res/$1.md"
}
if want ensemble; then
  step ensemble
  ensemble_sweep bsr_collisional_ensemble
fi
if want fast; then
  step "fast ensembles"
  ensemble_sweep bsr_collisional_ensemble_fast
fi
if want wp; then
  step "wp (N = 20)"
  # The matrix: 1 node per particle, adams and bdf_band, rtol 1e-4..1e-6; 2 nodes, bdf_band,
  # 1e-4 and 1e-5; the chaos floor: 3 members at 1 node, adams, 1e-5. The converged tau_r: the
  # 2-node, bdf_band, rtol 1e-6 run of the E(t) comparison at N = 20 (part compare).
  wp="build/bench/tapdecay_bsr_work_precision --kernels collisional --n 20 --eps 0.9
      --amplitude-over-d 2 --gmres-nodes 0 --no-ref --sample-interval 1e-3 --series-dt 1e-3
      --run-timeout 3600 --deadline 7200 --jobs 1"
  $wp --nodes 1 --methods adams,bdf_band --rtol 1e-4,1e-5,1e-6 --no-sens --run-budget 40 \
    --out "$runs/bsr_collisional_wp_1node.json"
  $wp --nodes 2 --methods bdf_band --rtol 1e-4,1e-5 --members 3 --sens collisional:1 \
    --sens-methods adams --sens-rtol 1e-5 --run-budget 60 --out "$runs/bsr_collisional_wp_2node.json"
  # bsr.method = verlet: dt/t_c 0.1 .. 0.005 and 5 members at t_c/50.
  $wp --nodes 1 --methods verlet --dt-over-tc 0.1,0.05,0.02,0.01,0.005 --members 5 \
    --sens collisional:1 --sens-methods verlet --sens-rtol 0.02 --run-budget 60 \
    --out "$runs/bsr_collisional_wp_verlet.json"
  conv=$($py -c "import h5py, sys; print(repr(float(h5py.File(sys.argv[1])['summary'].attrs['tau_r'])))" \
    "$runs/compare_collisional_n20/bsr.h5")
  $py bench/plot_bsr_collisional_wp.py "$runs/bsr_collisional_wp_1node.json" \
    "$runs/bsr_collisional_wp_2node.json" "$runs/bsr_collisional_wp_verlet.json" \
    --converged "$conv" --floor-method adams \
    --converged-label "2 nodes, bdf_band, rtol 1e-6 (compare_collisional_n20/bsr.h5)" -o $res
  cp $res/bsr_collisional_wp.png docs/figures/bsr_collisional_wp.png
fi
if want report; then
  step report
  cmp=$(ls -d "$runs"/compare_collisional_* 2>/dev/null || true)
  bash scripts/report.sh "$runs/report_collisional" --runs-dir "$runs" \
    --bsr "$runs/bsr_collisional_ensemble/results.h5" --compare $cmp
fi
step done
