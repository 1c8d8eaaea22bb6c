# sweep run / submit --only GLOB: only the matching shards run (or go into the array), the
# others stay pending and run later; a pattern that matches no shard is refused.
source "$(dirname "$0")/lib.sh"
cat >grid.json <<'G'
{
  "description": "only test",
  "planners": ["mcts-nudging", "nn"],
  "flows": [2000],
  "iterations": [10],
  "seeds": [1, 2],
  "duration_s": 20
}
G
"$SWEEP" plan grid.json --out o --highway "$HIGHWAY" >/dev/null
ids=$(jq -r '.shards[].id' o/plan.json | sort | tr '\n' ' ')
[ "$ids" = "mcts-nudging_f2000_i10_s1 mcts-nudging_f2000_i10_s2 nn_f2000_s1 nn_f2000_s2 " ] ||
  fail "planned ids: $ids"
ok
# A pattern that matches nothing: exit 2, one line naming it, nothing run.
rc=0
"$SWEEP" run o --only 'mcts_*' >bad.out 2>bad.err || rc=$?
[ "$rc" -eq 2 ] || fail "--only matching nothing: exit $rc, expected 2"
grep -q "^sweep: --only 'mcts_\*' matches no shard of " bad.err || fail "message: $(cat bad.err)"
[ "$(wc -l <bad.err)" -eq 1 ] || fail "more than one line: $(cat bad.err)"
[ -z "$(find o/shards -name summary.json)" ] || fail "a shard ran after the refused pattern"
ok
rc=0
"$SWEEP" run o --only >/dev/null 2>&1 || rc=$?
[ "$rc" -eq 2 ] || fail "--only without a pattern: exit $rc, expected 2"
ok
# Only the nn shards run, and the mcts-nudging ones stay pending.
"$SWEEP" run o -j 2 --only 'nn_*' >nn.out 2>&1 || fail "run --only 'nn_*' failed: $(cat nn.out)"
grep -q "running 2 of 4 shards (--only nn_\*), 2 at once" nn.out || fail "run message: $(cat nn.out)"
[ "$(find o/shards -name summary.json | sort | xargs -n1 dirname | xargs -n1 basename | tr '\n' ' ')" = "nn_f2000_s1 nn_f2000_s2 " ] ||
  fail "shards done after --only 'nn_*': $(find o/shards -name summary.json)"
ok
[ "$(head -n 1 <<<"$("$SWEEP" status o)")" = "4 shards: 2 done, 0 running, 0 failed, 2 pending" ] ||
  fail "status: $("$SWEEP" status o)"
ok
# Again: nothing matching is left to do.
out=$("$SWEEP" run o --only 'nn_*') || fail "second --only run failed"
[ "$out" = "all shards matching nn_* are done (2 of 4 pending)" ] || fail "second run: $out"
ok
# submit --dry-run --only: the array holds the matching pending shards and nothing else.
script=$("$SWEEP" submit o --dry-run --only '*_s2' --only 'nn_*')
grep -q '^#SBATCH --array=0-0$' <<<"$script" || fail "array of one task expected: $script"
[ "$(sed -n '/^ids=(/,/^)/p' <<<"$script" | sed '1d;$d' | tr -d ' ')" = "mcts-nudging_f2000_i10_s2" ] ||
  fail "submitted ids: $script"
ok
# The union of two patterns runs the rest, and then every shard is done.
"$SWEEP" run o -j 2 --only '*_s1' --only '*_s2' >rest.out 2>&1 || fail "union run failed: $(cat rest.out)"
grep -q "running 2 of 4 shards" rest.out || fail "union run message: $(cat rest.out)"
[ "$("$SWEEP" run o)" = "all 4 shards are done" ] || fail "not every shard done"
ok
finish
