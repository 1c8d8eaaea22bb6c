#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined) into build/fuzz and
# runs each for SECONDS (default 60) from its seed corpus in tests/fuzz/corpus/. Fails on any
# finding (crash, sanitizer report, leak, timeout, out-of-memory); the reproducer is left in
# build/fuzz/findings/. New corpus entries stay in build/fuzz/corpus/, not in the repository.
#   usage: scripts/fuzz.sh [SECONDS] [TARGET...]     TARGET: config, model, dataset
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/install-deps.sh
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config model dataset)
cxx=$(command -v clang++-14 || command -v clang++ || true)
cc=$(command -v clang-14 || command -v clang || true)
if [ -z "$cxx" ]; then
  echo "fuzz.sh: clang++ not found (Debian: clang-14)" >&2
  exit 1
fi
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_C_COMPILER="$cc" -DLFMCTS_FUZZ=ON -DLFMCTS_BUILD_TESTS=OFF -DLFMCTS_BUILD_EXAMPLES=OFF -DLFMCTS_BUILD_APPS=OFF \
  -DLFMCTS_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build/fuzz -j "$(nproc)" --target "${targets[@]/#/fuzz_}"
mkdir -p build/fuzz/findings
for t in "${targets[@]}"; do
  mkdir -p "build/fuzz/corpus/$t"
  echo "== fuzz_$t: $seconds s =="
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "build/fuzz/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len=8192 -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -dict=tests/fuzz/json.dict \
    -artifact_prefix="build/fuzz/findings/${t}-" "build/fuzz/corpus/$t" "tests/fuzz/corpus/$t"
done
echo "fuzz.sh: no finding"
