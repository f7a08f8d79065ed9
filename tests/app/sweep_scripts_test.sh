#!/usr/bin/env bash
# scripts/hosts-sweep.sh (3 local shards at once in one folder, then the merge) and
# scripts/slurm-sweep.sh (the three array tasks one after the other with fake SLURM_* variables and
# a fake sbatch that records the merge job task 1 submits, then that merge job) against the
# one-machine `tapdecay sweep` of the same case: results.csv byte for byte, runs.csv but for the
# wall times. Slurm itself is not run (not installed here). Usage: sweep_scripts_test.sh TAPDECAY
set -euo pipefail
tapdecay=$(realpath "$1")
repo=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

bash -n "$repo/scripts/slurm-sweep.sh" || fail "slurm-sweep.sh does not parse"
bash -n "$repo/scripts/hosts-sweep.sh" || fail "hosts-sweep.sh does not parse"

cat >"$work/sw.toml" <<'EOF'
[scene]
n_particles = 3
[contact]
restitution = 0.6
[tap]
amplitude_over_d = 0.5
[protocol]
max_time = 5.0
[output]
directory = "one"
sample_interval = 1e-2
[sweep]
ensemble = 2
perturbation = 1e-6
[sweep.vary]
"contact.restitution" = [0.6, 0.7]
"scene.n_particles" = [1, 2, 3, 4]
EOF
cd "$work"
"$tapdecay" sweep -q sw.toml >/dev/null 2>&1 || fail "the one-machine sweep"

# runs.csv without its wall_time_s column (quoted fields hold no commas in these runs).
no_wall() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "wall_time_s") w = i }
           { s = ""; for (i = 1; i <= NF; ++i) if (i != w) s = s $i ","; print s }' "$1"
}
same_as_one() {
  cmp -s "$1/results.csv" one/sw/results.csv || fail "$2: results.csv differs from the one-machine sweep's"
  [[ $(no_wall "$1/runs.csv") == $(no_wall one/sw/runs.csv) ]] || fail "$2: runs.csv differs"
  [[ $(head -1 "$1/runs.csv") == *wall_time_s* ]] || fail "$2: runs.csv has no wall_time_s"
}

# xargs: three local shard processes at once in one folder, then the merge.
TAPDECAY=$tapdecay "$repo/scripts/hosts-sweep.sh" -n 3 sw.toml --set 'output.directory="xargs"' \
  >xargs.log 2>&1 || { cat xargs.log; fail "hosts-sweep.sh"; }
[[ $(ls xargs/sw/shard-*-of-3.h5 | wc -l) == 3 ]] || fail "hosts-sweep.sh: not three shard manifests"
same_as_one xargs/sw "hosts-sweep.sh"

# Slurm: array tasks 1..3 of job 4242, run here one by one; sbatch is a fake that records its call.
mkdir -p bin
cat >bin/sbatch <<EOF
#!/usr/bin/env bash
printf '%s\n' "\$@" >>"$work/sbatch.calls"
echo "Submitted batch job 4243"
EOF
chmod +x bin/sbatch
for i in 1 2 3; do
  PATH=$work/bin:$PATH TAPDECAY=$tapdecay SLURM_ARRAY_JOB_ID=4242 SLURM_ARRAY_TASK_ID=$i \
    SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=3 SLURM_ARRAY_TASK_COUNT=3 SLURM_CPUS_PER_TASK=1 \
    bash "$repo/scripts/slurm-sweep.sh" sw.toml --set 'output.directory="slurm"' >"slurm$i.log" 2>&1 ||
    { cat "slurm$i.log"; fail "slurm-sweep.sh task $i"; }
done
[[ ! -e slurm/sw/results.csv ]] || fail "slurm-sweep.sh: a shard wrote the tables"
mapfile -t call <sbatch.calls
[[ ${call[0]} == --dependency=afterany:4242 ]] || fail "the merge job's dependency: ${call[0]}"
[[ $(grep -c -- '--merge' sbatch.calls) == 1 ]] || fail "not one merge job submitted (task 1 only)"
# The merge job as submitted: the script and its arguments after sbatch's options.
for ((k = 0; k < ${#call[@]}; ++k)); do [[ ${call[k]} == --* ]] || break; done
TAPDECAY=$tapdecay bash "$repo/scripts/slurm-sweep.sh" "${call[@]:k+1}" >merge.log 2>&1 ||
  { cat merge.log; fail "the merge job"; }
same_as_one slurm/sw "slurm-sweep.sh"

# A task that is not one of an array, and an array that is not a range 1..N: refused.
if TAPDECAY=$tapdecay bash "$repo/scripts/slurm-sweep.sh" sw.toml >/dev/null 2>&1; then
  fail "slurm-sweep.sh ran outside an array"
fi
if TAPDECAY=$tapdecay SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=9 \
  SLURM_ARRAY_TASK_COUNT=3 bash "$repo/scripts/slurm-sweep.sh" sw.toml >/dev/null 2>&1; then
  fail "slurm-sweep.sh accepted --array=1-9:4"
fi
echo "ok: hosts-sweep.sh (xargs, 3 shards) and slurm-sweep.sh (3 fake array tasks + merge job) equal the one-machine sweep"
