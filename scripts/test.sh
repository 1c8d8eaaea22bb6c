#!/usr/bin/env bash
# Runs every test: installs what is missing, builds a release tree (tests, examples, benchmarks),
# runs its tests, then builds and runs the tests again under AddressSanitizer and
# UndefinedBehaviorSanitizer, then the multi-threaded tests (the highway's, the parallel
# searches') and three 2-thread runs under ThreadSanitizer.  Build trees: build/release,
# build/sanitize and build/tsan.
set -euo pipefail
# The sanitizer trees build with -O1 -g1 (line tables: file and line in every report) instead of
# RelWithDebInfo's -O2 -g. Measured on tests/highway/config.cpp under ASan+UBSan with GCC 12:
# 62 s against 154 s, the tests themselves about as fast.
sanitizer_flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG")
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/install-deps.sh

echo "== release build (warnings are errors) =="
scripts/build.sh build/release -DCMAKE_BUILD_TYPE=Release
echo "== release tests =="
ctest --test-dir build/release --output-on-failure -j "$(nproc)"

echo "== sanitizer build (address, undefined, -fno-sanitize-recover=all) =="
scripts/build.sh build/sanitize "${sanitizer_flags[@]}" -DLFMCTS_SANITIZE=ON \
  -DLFMCTS_BUILD_BENCHMARKS=OFF
echo "== sanitizer tests =="
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/sanitize --output-on-failure -j "$(nproc)" -LE no-sanitize

echo "== thread sanitizer build (the thread pool, the simulator's thread tests, parallel search, 2-thread runs) =="
cmake -S . -B build/tsan -G Ninja "${sanitizer_flags[@]}" -DLFMCTS_SANITIZE=thread \
  -DLFMCTS_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/tsan -j "$(nproc)" --target test_highway_threads test_core_threads highway
echo "== thread sanitizer tests =="
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
# Only the tests that start threads: the whole suite under TSan would double CI's time.
build/tsan/tests/test_highway_threads "[pool],[determinism]"
build/tsan/tests/test_core_threads "[root_parallel],[tree_parallel]"
tsan_out=$(mktemp -d)
trap 'rm -rf "$tsan_out"' EXIT
for planner in mcts-nudging nn-mcts; do
  build/tsan/apps/highway --planner "$planner" --threads 2 --duration 8 --flow 9400 \
    --iterations 30 --quiet --record "$tsan_out/$planner.csv" --out "$tsan_out/$planner" >/dev/null
done
echo "thread sanitizer: no report"
