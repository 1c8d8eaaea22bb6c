#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the core example.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/install-deps.sh
scripts/build.sh build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
build/release/examples/corridor "$@"
