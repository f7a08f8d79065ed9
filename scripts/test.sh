#!/usr/bin/env bash
# Install what is missing, build, and run every test of the default suite (labels unit, physics,
# stress; the label "long" is left out: run it with `ctest --test-dir build -L long`).
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
jobs=$(nproc 2>/dev/null || echo 2)
ctest --test-dir build -LE long -j "$jobs" --output-on-failure --timeout 1500
