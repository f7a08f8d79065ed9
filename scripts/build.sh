#!/usr/bin/env bash
# Configure and build into build/ (Release, warnings as errors). Extra arguments go to CMake.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTAPDECAY_WERROR=ON "$@" >/dev/null
cmake --build build -j "$jobs"
