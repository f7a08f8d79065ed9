#!/usr/bin/env bash
# Install everything tapdecay needs on Debian 12 (bookworm), idempotently.
# Usage (as root): scripts/install-deps.sh [--with-peers]
#   --with-peers  also install the peer DEM code LAMMPS (bench/lammps/, the tests labelled peers;
#                 .ci/run uses it).
set -euo pipefail

pkgs=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libsundials-dev libeigen3-dev libfftw3-dev libhdf5-dev
  libgtest-dev libgmock-dev libtoml11-dev libcli11-dev libfmt-dev
  python3 python3-numpy python3-h5py python3-matplotlib python3-scipy
  clang-format
)
[[ "${1:-}" == "--with-peers" ]] && pkgs+=(lammps)

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
