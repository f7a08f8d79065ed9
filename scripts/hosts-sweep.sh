#!/usr/bin/env bash
# A tapdecay sweep in N shards as local processes or over ssh hosts, then merged (docs/scaling.md,
# docs/output.md "A sweep in shards"):
#
#   scripts/hosts-sweep.sh [-n N] [-j J] [-H HOSTFILE] CASE.toml [--set key=value ...]
#
# -n N      shards (default: the number of hosts, else 2)
# -j J      parallel runs within each shard (`tapdecay sweep -j`, default 1)
# -H FILE   one ssh host a line; shard I runs on host ((I-1) mod H) + 1, as
#           `ssh HOST 'cd $PWD && tapdecay sweep ...'`: the hosts must see this directory, the case,
#           the binary and the sweep folder at the same paths (a shared file system). Without one,
#           run the shards by hand and copy their folders back:
#               ssh hostI 'tapdecay sweep CASE --shard I/N'; rsync -a hostI:DIR/NAME/ shards/I/
#               tapdecay merge shards/*/
#           GNU parallel does the same as the xargs below:
#               seq 1 N | parallel --sshloginfile FILE --workdir $PWD tapdecay sweep CASE --shard {}/N
# Without -H the shards are local processes: `seq 1 N | xargs -P N` (each one thread, -j 1, unless
# -j is given). Every shard writes into the case's sweep folder (they share its lock), then
# `tapdecay merge` writes the tables there, as `tapdecay sweep CASE` would have. A shard interrupted
# and run again reuses its finished runs. Environment: TAPDECAY (the binary; default: build/ of
# this repository, else `tapdecay` on PATH). The ssh path is not tested (no hosts here); the local
# one is (tests/app/sweep_scripts_test.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tapdecay=${TAPDECAY:-}
if [[ -z $tapdecay ]]; then
  if [[ -x $here/build/src/cli/tapdecay ]]; then tapdecay=$here/build/src/cli/tapdecay; else tapdecay=tapdecay; fi
fi

shards="" jobs=1 hostfile=""
while getopts "n:j:H:h" opt; do
  case $opt in
    n) shards=$OPTARG ;;
    j) jobs=$OPTARG ;;
    H) hostfile=$OPTARG ;;
    *) sed -n '2,22p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [[ $# -lt 1 ]]; then sed -n '2,22p' "$0" >&2; exit 2; fi
case_file=$1
shift

hosts=()
if [[ -n $hostfile ]]; then
  mapfile -t hosts < <(grep -v '^[[:space:]]*\(#\|$\)' "$hostfile")
  [[ ${#hosts[@]} -gt 0 ]] || { echo "error: no host in $hostfile" >&2; exit 2; }
fi
shards=${shards:-$((${#hosts[@]} > 0 ? ${#hosts[@]} : 2))}
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "error: -n $shards: a whole number >= 1" >&2; exit 2; }

# The command of shard $1 (each argument quoted), for bash -c here or on a host.
cmd="$(printf '%q ' "$tapdecay" sweep "$case_file" "$@") --shard \"\$1/$shards\" -q -j $jobs"
status=0
if [[ ${#hosts[@]} -eq 0 ]]; then
  seq 1 "$shards" | xargs -P "$shards" -I{} bash -c "$cmd" shard {} || status=$?
else
  pids=()
  for ((i = 1; i <= shards; ++i)); do
    host=${hosts[$(((i - 1) % ${#hosts[@]}))]}
    ssh -n "$host" "cd $(printf %q "$PWD") && bash -c $(printf %q "$cmd") shard $i" &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || status=123; done
fi
# 123: some shard exited with an error (a failed run exits 1): merge all the same, as a one-machine sweep would.
if [[ $status -ne 0 && $status -ne 123 ]]; then
  echo "error: the shards ended with status $status" >&2
  exit "$status"
fi

folder=$("$tapdecay" check "$case_file" "$@" | awk -v stem="$(basename "$case_file" .toml)" '
  /^\[/ { section = $0 }
  section == "[output]" && $1 == "directory" { sub(/^[^"]*"/, ""); sub(/"[^"]*$/, ""); dir = $0 }
  section == "[output]" && $1 == "name" { sub(/^[^"]*"/, ""); sub(/"[^"]*$/, ""); name = $0 }
  END { print dir "/" (name == "" ? stem : name) }')
exec "$tapdecay" merge "$folder"
