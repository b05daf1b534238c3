#!/usr/bin/env bash
# Installs the Debian packages fleetrhc needs to build and test, and any packages named as
# arguments (make fuzz: clang libclang-rt-14-dev). Idempotent: when every package is already
# present it prints nothing and exits 0. Needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev          # dense linear algebra, AutoDiff for model Jacobians
  libyaml-cpp-dev        # configs
  nlohmann-json3-dev     # JSON inputs and results
  libcli11-dev           # command-line parsing
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev       # bench/
  coinor-libipopt-dev    # IPOPT backend of the min-max problem (44)
  libsqlite3-dev         # resumable result store
  libopenmpi-dev openmpi-bin  # psi / certify / sweep over MPI ranks (mpirun)
  libcairo2-dev          # SVG/PNG figures
  libgif-dev             # animated GIFs of runs
  python3                # the install test compares JSON documents (tests/install)
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python package and its tests
  python3-matplotlib     # examples/python/fig2.py
  python3-yaml           # scripts/attack_triangles.py reads the config
  chromium               # the replay page's test in a headless browser
  "$@"                   # extra packages of one make target
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq >/dev/null
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
