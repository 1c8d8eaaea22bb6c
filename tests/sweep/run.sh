# sweep run: -j 2 gives the same summaries as the shards run one by one; a failing shard keeps
# its stderr and does not stop the others; status counts and shows it; submit --dry-run.
source "$(dirname "$0")/lib.sh"
cat >grid.json <<'G'
{
  "description": "run test",
  "planners": ["mcts-nudging", "nn"],
  "flows": [2000],
  "iterations": [10, 30],
  "seeds": [1, 2],
  "duration_s": 30,
  "vary": {"simulation.capacity": [1024, 2]},
  "config": {"simulation": {"on_full": "fail"}}
}
G
"$SWEEP" plan grid.json --out par --highway "$HIGHWAY" >/dev/null
"$SWEEP" plan grid.json --out seq --highway "$HIGHWAY" >/dev/null
n=$(jq '.shards | length' par/plan.json)
[ "$n" -eq 12 ] || fail "12 shards expected, planned $n"
# Capacity 2 fails at 2000 veh/h after a few seconds (on_full = fail): those 6 shards fail, the
# 6 others run.
rc=0
"$SWEEP" run par -j 2 >par.out 2>&1 || rc=$?
[ "$rc" -eq 1 ] || fail "run with failing shards: exit $rc, expected 1"
ok
rc=0
"$SWEEP" run seq -j 1 >seq.out 2>&1 || rc=$?
[ "$rc" -eq 1 ] || fail "run -j 1 with failing shards: exit $rc, expected 1"
ok
done_ids=$(jq -r '.shards[] | select(.axes["simulation.capacity"] == 1024) | .id' par/plan.json)
failed_ids=$(jq -r '.shards[] | select(.axes["simulation.capacity"] == 2) | .id' par/plan.json)
for id in $done_ids; do
  [ -f "par/shards/$id/summary.json" ] || fail "$id: no summary.json after run -j 2"
  cmp -s <(metrics_without_timing "par/shards/$id/summary.json") <(metrics_without_timing "seq/shards/$id/summary.json") ||
    fail "$id: run -j 2 and run -j 1 differ: $(diff <(metrics_without_timing "par/shards/$id/summary.json") <(metrics_without_timing "seq/shards/$id/summary.json") | head -4)"
done
ok
# ... and the binary run by hand on a shard's config gives the same again.
id=mcts-nudging_f2000_i30_capacity1024_s2
"$HIGHWAY" --config "par/shards/$id/config.json" --out by_hand --quiet >/dev/null
cmp -s <(metrics_without_timing by_hand/summary.json) <(metrics_without_timing "par/shards/$id/summary.json") ||
  fail "$id: sweep and the binary by hand differ"
ok
# Metrics the test compares are not trivially equal: the two seeds differ.
! cmp -s <(metrics_without_timing par/shards/mcts-nudging_f2000_i10_capacity1024_s1/summary.json) \
  <(metrics_without_timing par/shards/mcts-nudging_f2000_i10_capacity1024_s2/summary.json) || fail "seeds 1 and 2 gave the same run"
ok
for id in $failed_ids; do
  d=par/shards/$id
  [ ! -f "$d/summary.json" ] || fail "$id: a failed shard has summary.json"
  grep -q "simulation.capacity = 2 exceeded" "$d/stderr.txt" || fail "$id: stderr.txt lacks the error: $(cat "$d/stderr.txt")"
  [ "$(cat "$d/failed")" = 1 ] || fail "$id: failed holds $(cat "$d/failed"), expected the exit status 1"
done
ok
grep -q "FAILED mcts-nudging_f2000_i10_capacity2_s1 (exit 1): highway: run failed: simulation.capacity = 2 exceeded" par.out ||
  fail "run did not report the failed shard: $(cat par.out)"
ok
status=$("$SWEEP" status par --lines 1)
[ "$(head -n 1 <<<"$status")" = "12 shards: 6 done, 0 running, 6 failed, 0 pending" ] || fail "status: $status"
grep -q "^  nn_f2000_capacity2_s2 (exit 1):" <<<"$status" || fail "status does not list a failed shard: $status"
grep -q "^    highway: run failed: simulation.capacity = 2 exceeded" <<<"$status" || fail "status lacks the error line: $status"
ok
# A second run reruns only what is not done (the failed ones, failing again).
before=$(find par/shards -name summary.json -printf '%p %T@\n' | sort)
rc=0
"$SWEEP" run par -j 2 >again.out 2>&1 || rc=$?
[ "$rc" -eq 1 ] || fail "second run: exit $rc"
grep -q "running 6 of 12 shards" again.out || fail "second run did not take the 6 not done: $(cat again.out)"
[ "$before" = "$(find par/shards -name summary.json -printf '%p %T@\n' | sort)" ] || fail "second run touched done shards"
ok
# submit --dry-run prints an array of the 6 shards not done and writes nothing.
script=$("$SWEEP" submit par --dry-run --partition short --time 0:10:00 --array-max 4 --batch 3)
grep -qx "#SBATCH --array=0-1%4" <<<"$script" || fail "dry-run array line: $(grep array <<<"$script")"
grep -qx "#SBATCH --partition=short" <<<"$script" || fail "dry-run partition"
grep -qx "#SBATCH --time=0:10:00" <<<"$script" || fail "dry-run time"
grep -qx "#SBATCH --chdir=$WORK/par" <<<"$script" || fail "dry-run chdir: $(grep chdir <<<"$script")"
[ "$(grep -c '^  .*_capacity2_s[12]$' <<<"$script")" -eq 6 ] || fail "dry-run does not list the 6 pending shards"
[ ! -e par/slurm ] || fail "dry-run wrote par/slurm"
bash -n <(printf '%s\n' "$script") || fail "the sbatch script is not valid bash"
ok
# merge: one row per done shard, a group per capacity value that ran.
"$SWEEP" merge par --no-figures >/dev/null
[ "$(($(wc -l <par/results.csv) - 1))" -eq 6 ] || fail "results.csv rows: $(wc -l <par/results.csv)"
[ "$(($(wc -l <par/groups.csv) - 1))" -eq 3 ] || fail "groups.csv rows: $(wc -l <par/groups.csv)"
ok
finish
