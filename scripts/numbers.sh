#!/usr/bin/env bash
# The numbers a refactor must keep: runs the fig2 sweeps and a fixed set of the docs' cases (DEM
# column with every waveform, box3d with and without friction, the bridge, the continuum on both
# grids) with one tapdecay binary into OUTDIR, then dumps every number they wrote
# (scripts/dump_numbers.py) to OUTDIR/numbers.txt. Compare two binaries with
#   bash scripts/numbers.sh OLD_BINARY /tmp/old && bash scripts/numbers.sh build/src/cli/tapdecay /tmp/new
#   diff /tmp/old/numbers.txt /tmp/new/numbers.txt
# Wall times, creation dates and the version string are left out of the dump; everything else must
# be identical bit for bit. Usage: bash scripts/numbers.sh TAPDECAY OUTDIR [--quick]
set -euo pipefail
td=$(realpath "$1")
out=$(realpath -m "$2")
quick=${3:-}
root=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$out" && mkdir -p "$out"
cd "$root"
# Exit 3 (not at rest by protocol.max_time) is an outcome here, not a failure.
run() {
  local name=$1 rc=0
  shift
  "$td" run "$@" --set output.directory="$out" --set output.name="$name" > "$out/$name.txt" || rc=$?
  ((rc == 0 || rc == 3)) || { echo "numbers: $name failed (exit $rc)" >&2; exit 1; }
}
if [[ "$quick" != "--quick" ]]; then
  "$td" sweep cases/fig2a.toml -q --set output.directory="$out" > /dev/null
  "$td" sweep cases/fig2b.toml -q --set output.directory="$out" > /dev/null
fi
run quickstart cases/quickstart.toml
run raised_cosine cases/quickstart.toml --set tap.waveform=raised_cosine
run launch_velocity cases/quickstart.toml --set tap.waveform=launch_velocity --set output.trajectories=true
run plain_steps cases/quickstart.toml --set integrator.skip_free_flight=false --set scene.n_particles=3
run touching cases/quickstart.toml --set protocol.initial=touching --set contact.clip_attractive=true
run bridge_dem cases/bridge_compare.toml --set coarse_grain.enabled=true
run bridge_bsr cases/bridge_compare.toml --set scene.engine=bsr --set output.trajectories=true
run bsr_pure cases/quickstart.toml --set scene.engine=bsr --set scene.n_particles=5 --set output.sample_interval=1e-3
run bsr_smooth cases/quickstart.toml --set scene.engine=bsr --set bsr.kernel=smooth --set scene.n_particles=3 --set bsr.nodes_per_particle=2
run bsr_euler cases/quickstart.toml --set scene.engine=bsr --set scene.n_particles=3 --set contact.restitution=0.9 \
  --set tap.amplitude_over_d=1 --set bsr.kernel=density_aware --set bsr.discretisation=eulerian \
  --set bsr.nodes_per_particle=8 --set output.trajectories=true --set output.sample_interval=1e-3
run bsr_mirror cases/quickstart.toml --set scene.engine=bsr --set scene.n_particles=3 --set contact.restitution=0.9 \
  --set tap.amplitude_over_d=1 --set bsr.kernel=density_aware --set bsr.discretisation=eulerian \
  --set bsr.base=mirror --set bsr.nodes_per_particle=4
run cg_box3d cases/cg_box3d.toml --set coarse_grain.method=direct
run box3d_fft cases/cg_box3d.toml
run box3d_friction cases/cg_box3d.toml --set coarse_grain.enabled=false --set contact.friction=0.5 \
  --set walls.friction=0.3 --set output.trajectories=true
run box3d_periodic cases/cg_box3d.toml --set coarse_grain.enabled=false --set scene.lateral_boundary=periodic \
  --set scene.width_y_over_d=5
run slot2d cases/cg_box3d.toml --set scene.type=slot2d --set coarse_grain.grid=false --set contact.friction=0.2
"$td" cg "$out/launch_velocity.h5" -o "$out/launch_velocity.cg.h5" > "$out/cg.txt"
"$td" theory cases/quickstart.toml > "$out/theory.txt"
"$td" theory cases/quickstart.toml --set tap.waveform=raised_cosine > "$out/theory_rc.txt" || true
/usr/bin/python3 "$root/scripts/dump_numbers.py" "$out" > "$out/numbers.txt"
echo "numbers: $(wc -l < "$out/numbers.txt") lines in $out/numbers.txt"
