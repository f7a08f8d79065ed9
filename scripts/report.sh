#!/usr/bin/env bash
# The bridge's verdict report (docs/bridge.md, "The verdict report"):
#   bash scripts/report.sh OUTDIR [report.py options, e.g. --runs-dir runs --run missing]
# The theory and the Eq. 5 fits come from the tapdecay binary (build/src/cli/tapdecay, or $TAPDECAY).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/report.sh OUTDIR [report.py options]}
shift
exec /usr/bin/python3 postprocess/report.py --out "$out" "$@"
