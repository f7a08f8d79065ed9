#!/usr/bin/env bash
# The paper's Fig. 7 scene at full size to rest (docs/performance.md, "Fig. 7 at full size"):
# cases/fig7_full_rest_mu1.toml and _mu0.toml, packing seeds 1 and 2, one thread each, two slots
# (slot k: mu = 1 then mu = 0 with seed k), checkpoints every 300 s of wall time; then the flight
# of the Fig. 5 bed (cases/fig5.toml, 1 ms samples with trajectories) and the first 2 s of the
# reduced 5 d x 5 d beds of cases/fig7.toml at mu = 0 and 1 (launch and flights, 1 ms samples).
# Usage: bash bench/box3d_fig7_full.sh TAPDECAY OUTDIR
#   (every run writes OUTDIR/NAME.h5 and NAME.log; a run killed after a checkpoint is continued by
#    TAPDECAY run --resume OUTDIR/NAME.checkpoint.h5; this script resumes it itself when rerun)
# then: /usr/bin/python3 postprocess/plot_fig7_full.py OUTDIR/fig7_full_mu*_s*.h5 \
#   --reduced OUTDIR/fig7_reduced_2s/runs/*.h5 --solid-body OUTDIR/fig5_traj.h5 \
#   -o docs/figures/fig7_full.png --csv docs/figures/fig7_full
set -euo pipefail
td=$(realpath "$1")
out=$(realpath -m "$2")
mkdir -p "$out"
cd "$(dirname "$0")/.."
export OMP_WAIT_POLICY=passive
full() { # mu seed
  local name=fig7_full_mu$1_s$2
  [[ -f $out/$name.h5 ]] && return 0
  if [[ -f $out/$name.checkpoint.h5 ]]; then
    nice -n 5 "$td" run --resume "$out/$name.checkpoint.h5" >> "$out/$name.log" 2>&1 || true
  else
    nice -n 5 "$td" run "cases/fig7_full_rest_mu$1.toml" --checkpoint-every 300 --set packing.seed="$2" \
      --set output.name="$name" --set output.directory="$out" > "$out/$name.log" 2>&1 || true
  fi
}
(full 1 1; full 0 1) &
(full 1 2; full 0 2) &
wait
[[ -f $out/fig5_traj.h5 ]] || nice -n 10 "$td" run cases/fig5.toml --set output.sample_interval=1e-3 \
  --set output.trajectories=true --set output.directory="$out" --set output.name=fig5_traj > "$out/fig5_traj.log" 2>&1
nice -n 10 "$td" sweep cases/fig7.toml --set 'sweep.vary.contact.friction=[0.0,1.0]' \
  --set 'sweep.vary.scene.n_particles=[25,50,100,200]' --set protocol.max_time=2.0 \
  --set output.sample_interval=1e-3 --set sweep.jobs=1 --set output.name=fig7_reduced_2s \
  --set output.directory="$out" > "$out/fig7_reduced_2s.log" 2>&1
