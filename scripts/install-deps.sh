#!/usr/bin/env bash
# Installs the Debian 12 packages lfmcts needs to build, test and plot, when any is missing.
# Runs apt-get as root, or through sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev          # linear algebra for the network (nn/)
  nlohmann-json3-dev     # model files, configs, summaries
  catch2                 # unit tests (Catch2 2.x)
  libbenchmark-dev       # Google Benchmark programs in bench/
  libcli11-dev           # command-line parsing of the highway binary
  zlib1g-dev             # gzip output (--gzip) of the highway binary, .gz datasets of nn_train
  sumo sumo-tools        # SUMO 1.15 and its C++ TraCI client (libtracicpp): the SUMO bridge
  clang-14 libclang-rt-14-dev  # libFuzzer for scripts/fuzz.sh (tests/fuzz/)
  python3 python3-matplotlib  # the plot scripts only; nothing in the pipeline needs Python
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module lfmcts, its tests
  jq parallel            # scripts/sweep: grids and summaries, local shard runs (GNU parallel)
  slurm-wlm munge        # scripts/sweep submit, and its test on a throwaway one-node Slurm
  chromium python3-pil   # the replay tests: headless Chromium opens replays, PIL reads screenshots
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "installing missing Debian packages: ${missing[*]}" >&2
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
