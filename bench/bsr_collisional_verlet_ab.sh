#!/usr/bin/env bash
# Before/after of the collisional kernel's speed at N = 20 (docs/bsr.md, "collisional: how fast"):
# the fastest CVODE setting within 2 % before (1 node per particle, adams, rtol 1e-5), run by the
# work-precision bench of the binary before the change (BASE), alternated with the new binary's
# fixed-step velocity-Verlet (bsr.method = verlet) at dt/t_c = 0.1 .. 0.005, its 5 members at
# t_c/50 (the chaos floor) and its adams run (unchanged code: the same tau_r and steps). Each run is
# a child process; its CPU time is its own (one core), so a loaded machine changes wall times only.
#   bash bench/bsr_collisional_verlet_ab.sh BASE_BENCH NEW_BENCH OUTDIR
set -euo pipefail
base=$1 new=$2 out=$3
mkdir -p "$out"
common=(--kernels collisional --n 20 --eps 0.9 --amplitude-over-d 2 --nodes 1 --gmres-nodes 0
        --no-ref --jobs 1 --sample-interval 1e-3 --run-timeout 600 --run-budget 600 --deadline 3000)
for round in 1 2; do
  "$base" "${common[@]}" --no-sens --methods adams --rtol 1e-5 --out "$out/base_adams_$round.json"
  if [[ $round == 1 ]]; then
    "$new" "${common[@]}" --methods verlet --dt-over-tc 0.1,0.05,0.02,0.01,0.005 \
      --sens collisional:1 --sens-methods verlet --sens-rtol 0.02 --members 5 \
      --out "$out/new_verlet_$round.json"
  else
    "$new" "${common[@]}" --no-sens --methods verlet --dt-over-tc 0.02,0.01 \
      --out "$out/new_verlet_$round.json"
  fi
  "$new" "${common[@]}" --no-sens --methods adams --rtol 1e-5 --out "$out/new_adams_$round.json"
done
