#!/usr/bin/env bash
# kill -9 at random moments of a run, then --resume, against the same run uninterrupted
# (docs/output.md, "A checkpoint"). Every number of the two run files is compared
# (scripts/dump_numbers.py: all datasets and attributes but wall times and dates); the continuum's
# CVODE restarts, so for scene.engine = "bsr" the difference is printed, not required to vanish.
# Usage: bash scripts/kill-resume.sh TAPDECAY CASE OUTDIR [KILLS] [--set k=v ...]
set -euo pipefail
tapdecay=$(realpath "$1"); case_file=$(realpath "$2"); out=$3; kills=${4:-3}
shift 3; [[ $# -gt 0 && $1 != --set ]] && shift
sets=("$@")
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out" && mkdir -p "$out/plain" "$out/killed" "$out/w"
# Both runs write into the same folder (the resolved case stored in the file names it), moved after.
run() { "$tapdecay" run -q "$case_file" "${sets[@]}" --set output.directory="\"$out/w\"" \
  --set output.name=run "$@"; }
start=$(date +%s.%N)
run >/dev/null || true
plain_s=$(echo "$(date +%s.%N) - $start" | bc)
mv "$out/w/run.h5" "$out/plain/"
ckpt="$out/w/run.checkpoint.h5"
rm -f "$out/w/"*
run --checkpoint-every 0.2 >/dev/null 2>&1 &
pid=$!
for k in $(seq "$kills"); do
  # A random moment of the run's wall time.
  sleep "$(/usr/bin/python3 -c "import random; print(random.uniform(0.3, max(0.4, $plain_s / $kills)))")"
  if ! kill -0 "$pid" 2>/dev/null; then break; fi
  kill -9 "$pid"; wait "$pid" 2>/dev/null || true
  if [[ -f "$ckpt" ]]; then
    echo "kill $k: resumed from $(/usr/bin/python3 -c "import h5py; print(h5py.File('$ckpt')['/'].attrs['time'])") s"
    "$tapdecay" run -q --resume "$ckpt" >/dev/null 2>&1 &
  else
    echo "kill $k: no checkpoint yet, started over"
    run --checkpoint-every 0.2 >/dev/null 2>&1 &
  fi
  pid=$!
done
wait "$pid" || true
[[ -f "$out/w/run.h5" ]] || { echo "FAIL: no run file after the resumes"; exit 1; }
mv "$out/w/run.h5" "$out/killed/"
/usr/bin/python3 "$here/dump_numbers.py" "$out/plain" >"$out/plain.txt"
/usr/bin/python3 "$here/dump_numbers.py" "$out/killed" >"$out/killed.txt"
if diff -q "$out/plain.txt" "$out/killed.txt" >/dev/null; then
  echo "identical: $(wc -l <"$out/plain.txt") numbers (uninterrupted run: $plain_s s)"
else
  echo "DIFFERENT: $(diff "$out/plain.txt" "$out/killed.txt" | grep -c '^>') of $(wc -l <"$out/plain.txt") lines"
  diff "$out/plain.txt" "$out/killed.txt" | head -6
  exit 1
fi
