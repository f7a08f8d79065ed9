#!/usr/bin/env bash
# The main job: install what is missing, build, run the quickstart case (a tapped column of 10 spheres,
# its rest time against the theory) and draw its figure.
# Usage: bash scripts/quickstart.sh        (as root on Debian 12, or with sudo available)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
./build/src/cli/tapdecay run cases/quickstart.toml
/usr/bin/python3 postprocess/plot_run.py runs/quickstart.h5 -o runs/quickstart.png
echo "figure: $(pwd)/runs/quickstart.png"
