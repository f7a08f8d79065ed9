#!/usr/bin/env bash
# The LAMMPS round trip of one ball (docs/lammps.md): tapdecay run, tapdecay export lammps, lmp,
# tapdecay import lammps; tau_r of the import within 1 % of the engine's. Exit 77 (skipped) when
# LAMMPS is absent. dt = t_c/200: at t_c/50 the first half step on the moving base (docs/lammps.md)
# and the phase-dependent kick at a contact's end already part the two codes by about 1 %.
#   tests/app/lammps_roundtrip.sh TAPDECAY [LMP]
set -euo pipefail
tapdecay=$1
lmp=${2:-lmp}
command -v "$lmp" >/dev/null 2>&1 || { echo "skipped: no LAMMPS ($lmp)"; exit 77; }
dir=$(mktemp -d /tmp/tapdecay_lammps_rt.XXXXXX)
trap 'rm -rf "$dir"' EXIT
cat >"$dir/ball.toml" <<TOML
[scene]
type = "column1d"
n_particles = 1
[contact]
restitution = 0.8
contact_time = 1e-4
[integrator]
dt_over_tc = 0.005
[tap]
waveform = "half_sine"
frequency = 30.0
amplitude_over_d = 0.5
[protocol]
max_time = 5.0
[output]
directory = "$dir"
name = "engine"
sample_interval = 1e-3
TOML
"$tapdecay" run "$dir/ball.toml" -q >"$dir/engine.txt"
"$tapdecay" export lammps "$dir/ball.toml" "$dir/lmp"
(cd "$dir/lmp" && "$lmp" -in in.tapdecay -log lammps.log -echo none -screen none)
"$tapdecay" import lammps "$dir/lmp" -o "$dir/lammps.h5"
tau() { sed -n 's/.*"tau_r": *\([-0-9.eE+]*\).*/\1/p' "$1" | head -1; }
e=$(tau "$dir/engine.summary.json")
l=$(tau "$dir/lammps.summary.json")
echo "tau_r: engine $e s, LAMMPS $l s"
awk -v e="$e" -v l="$l" 'BEGIN { d = (l - e) / e; if (d < 0) d = -d;
  printf "relative difference %.3g (limit 0.01)\n", d; exit !(e > 0 && d <= 0.01) }'
