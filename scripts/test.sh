#!/usr/bin/env bash
# Runs every test: installs what is missing, builds a release tree (tests, examples, benchmarks),
# runs its tests, then builds and runs the tests again under AddressSanitizer and
# UndefinedBehaviorSanitizer.  Build trees: build/release and build/sanitize.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/install-deps.sh

echo "== release build (warnings are errors) =="
scripts/build.sh build/release -DCMAKE_BUILD_TYPE=Release
echo "== release tests =="
ctest --test-dir build/release --output-on-failure -j "$(nproc)"

echo "== sanitizer build (address, undefined, -fno-sanitize-recover=all) =="
scripts/build.sh build/sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLFMCTS_SANITIZE=ON \
  -DLFMCTS_BUILD_BENCHMARKS=OFF
echo "== sanitizer tests =="
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/sanitize --output-on-failure -j "$(nproc)" -LE no-sanitize
