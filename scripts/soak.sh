#!/usr/bin/env bash
# Soak test: one long run (3600 s simulated at 12000 veh/h by default) while sampling the
# process's resident memory every INTERVAL seconds into OUT/rss.csv. After the warm-up (the road
# fills in about 20 s simulated) memory should stay flat apart from the per-trip records
# (96 bytes per vehicle, sizeof(Trip) on x86-64, reserved up front for flow x duration, resident
# as vehicles enter). docs/highway.md ("Soak") has measurements.
#   usage: scripts/soak.sh [OUT_DIR] [INTERVAL_S] [highway flags...]
#   e.g.   scripts/soak.sh out/soak 10 --iterations 200 --threads 2
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out/soak}
interval=${2:-10}
shift 2 || shift $#
bin="$root/build/release/apps/highway"
[ -x "$bin" ] || "$root/scripts/build.sh" "$root/build/release" -DCMAKE_BUILD_TYPE=Release
mkdir -p "$out"
"$bin" --duration 3600 --flow 12000 --quiet --set output.trajectories=false \
  --set output.fcd=false "$@" --out "$out/run" >"$out/stdout.txt" &
pid=$!
trap 'kill "$pid" 2>/dev/null || true' INT TERM
echo "wall_s,rss_kib" >"$out/rss.csv"
start=$(date +%s)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  [ -n "$rss" ] && echo "$(($(date +%s) - start)),$rss" >>"$out/rss.csv"
  sleep "$interval"
done
wait "$pid"
awk -F, 'NR == 2 {first = $2} NR > 1 {n++; v[n] = $2; if ($2 > max) max = $2}
  END {if (n < 2) {print "soak: too few samples"; exit}
       w = int(n / 10) + 1
       printf "soak: %d samples, RSS after warm-up %d KiB, at the end %d KiB, peak %d KiB\n",
              n, v[w], v[n], max}' "$out/rss.csv"
