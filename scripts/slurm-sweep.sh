#!/usr/bin/env bash
# A tapdecay sweep as a Slurm job array (docs/scaling.md, docs/output.md "A sweep in shards"):
#
#   sbatch --array=1-N [--cpus-per-task=C] [--time=...] scripts/slurm-sweep.sh CASE.toml [--set key=value ...]
#
# Array task I of N runs `tapdecay sweep CASE --shard I/N -j C` into the case's sweep folder
# (output.directory/NAME, which must lie on a file system every node sees); the shards share the
# folder. Task 1 also submits the merge as a job that starts when every task has ended
# (--dependency=afterany on the array: a shard with a failed run still merges, as one machine's
# sweep writes its table with the failure; a shard that did not finish makes the merge exit 1,
# naming its runs). Instead, with TAPDECAY_MERGE=manual, submit it yourself:
#
#   jid=$(sbatch --parsable --array=1-N scripts/slurm-sweep.sh CASE.toml)
#   sbatch --dependency=afterany:$jid scripts/slurm-sweep.sh --merge CASE.toml
#
# A shard that is requeued or submitted again (same N) reuses its finished runs and resumes its
# running ones from their checkpoints (every TAPDECAY_CHECKPOINT_EVERY s of wall time, default 600).
# Environment: TAPDECAY (the binary; default `tapdecay` on PATH, else
# $SLURM_SUBMIT_DIR/build/src/cli/tapdecay), TAPDECAY_MERGE (auto | manual), OMP_WAIT_POLICY
# (passive unless set: docs/performance.md). Slurm cannot be run where this was written; the script
# is tested with fake SLURM_* variables and a fake sbatch (tests/app/sweep_scripts_test.sh).
#SBATCH --job-name=tapdecay-sweep
#SBATCH --output=tapdecay-sweep-%A_%a.out
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

tapdecay=${TAPDECAY:-}
if [[ -z $tapdecay ]]; then
  if command -v tapdecay >/dev/null; then
    tapdecay=tapdecay
  else
    tapdecay=${SLURM_SUBMIT_DIR:-.}/build/src/cli/tapdecay
  fi
fi
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}

mode=shard
if [[ ${1:-} == --merge ]]; then
  mode=merge
  shift
fi
if [[ $# -lt 1 ]]; then
  echo "usage: sbatch --array=1-N $0 CASE.toml [--set key=value ...]" >&2
  echo "       sbatch --dependency=afterany:JOB $0 --merge CASE.toml [--set key=value ...]" >&2
  exit 2
fi
case_file=$1
shift

# The sweep folder, output.directory/NAME, from the resolved case (`tapdecay check`).
sweep_folder() {
  "$tapdecay" check "$case_file" "$@" | awk -v stem="$(basename "$case_file" .toml)" '
    /^\[/ { section = $0 }
    section == "[output]" && $1 == "directory" { sub(/^[^"]*"/, ""); sub(/"[^"]*$/, ""); dir = $0 }
    section == "[output]" && $1 == "name" { sub(/^[^"]*"/, ""); sub(/"[^"]*$/, ""); name = $0 }
    END { print dir "/" (name == "" ? stem : name) }'
}

if [[ $mode == merge ]]; then
  folder=$(sweep_folder "$@")
  echo "merging the shards in $folder"
  exec "$tapdecay" merge "$folder"
fi

: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N $0 CASE.toml}"
first=${SLURM_ARRAY_TASK_MIN:-1}
last=${SLURM_ARRAY_TASK_MAX:-${SLURM_ARRAY_TASK_COUNT:?}}
count=${SLURM_ARRAY_TASK_COUNT:-$((last - first + 1))}
if ((last - first + 1 != count)); then
  echo "error: the array must be a contiguous range like --array=1-$count (got $first-$last, $count tasks)" >&2
  exit 2
fi
index=$((SLURM_ARRAY_TASK_ID - first + 1))

if [[ $index == 1 && ${TAPDECAY_MERGE:-auto} == auto ]]; then
  # The merge, once every task of this array has ended. $0 is Slurm's copy of this script.
  sbatch --dependency="afterany:${SLURM_ARRAY_JOB_ID:?}" --job-name=tapdecay-merge \
    --output="tapdecay-merge-${SLURM_ARRAY_JOB_ID}.out" "$0" --merge "$case_file" "$@"
fi

exec "$tapdecay" sweep "$case_file" "$@" --shard "$index/$count" -q \
  -j "${SLURM_CPUS_PER_TASK:-1}" --checkpoint-every "${TAPDECAY_CHECKPOINT_EVERY:-600}"
