# Bad grids: exit 2, one line on stderr naming the key and what is allowed, nothing written.
source "$(dirname "$0")/lib.sh"
good='{"planners": ["mcts"], "flows": [3000], "iterations": [10], "seeds": [1, 2], "duration_s": 30}'
# expect NAME JQ-EDIT MESSAGE-PART: the good grid changed by JQ-EDIT must be refused naming MESSAGE-PART.
expect() {
  local name=$1 edit=$2 part=$3
  jq "$edit" <<<"$good" >"$name.json"
  local rc=0
  "$SWEEP" plan "$name.json" --out "out_$name" --highway "$HIGHWAY" >/dev/null 2>"$name.err" || rc=$?
  [ "$rc" -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$name.err"))"
  [ "$(wc -l <"$name.err")" -eq 1 ] || fail "$name: stderr is not one line: $(cat "$name.err")"
  grep -qF -- "$part" "$name.err" || fail "$name: stderr does not name '$part': $(cat "$name.err")"
  grep -q "allowed" "$name.err" || fail "$name: stderr does not say what is allowed: $(cat "$name.err")"
  [ ! -e "out_$name" ] || fail "$name: a refused grid wrote out_$name"
  ok
}
expect unknown_planner '.planners += ["fast-mcts"]' 'planners[1] = "fast-mcts": allowed mcts, mcts-nudging, nn-mcts, nn'
expect empty_list '.flows = []' 'flows = []'
expect empty_seeds '.seeds = []' 'seeds = []'
expect negative_duration '.duration_s = -30' 'duration_s = -30'
expect zero_duration '.duration_s = 0' 'duration_s = 0'
expect duplicate_seed '.seeds = [1, 2, 1]' 'seeds[2] = 1'
expect duplicate_flow '.flows = [3000, 3000]' 'flows[1] = 3000'
expect negative_flow '.flows = [-1]' 'flows[0] = -1'
expect fractional_iterations '.iterations = [10.5]' 'iterations[0] = 10.5'
expect negative_seed '.seeds = [-1]' 'seeds[0] = -1'
expect unknown_key '.flow = [1]' 'unknown key flow'
expect missing_seeds 'del(.seeds)' 'missing key seeds'
expect two_budgets '.time_budgets_s = [0.01]' 'iterations and time_budgets_s'
expect no_budget 'del(.iterations)' 'missing key iterations'
expect bad_threads '.threads = 0' 'threads = 0'
expect override_unknown '.config = {"planner": {"uct": 2}}' 'unknown key planner.uct'
expect override_range '.config = {"demand": {"lateral_gap_m": -1}}' 'demand.lateral_gap_m'
expect override_axis '.config = {"simulation": {"seed": 3}}' 'config.simulation.seed'
expect vary_empty '.vary = {"planner.uct_c": []}' 'vary.planner.uct_c = []'
expect vary_value '.vary = {"planner.uct_c": [1, -2]}' 'planner.uct_c = -2'
expect vary_axis '.vary = {"simulation.seed": [1]}' 'vary key simulation.seed'
expect planners_type '.planners = "mcts"' 'planners = "mcts"'
expect scenes_empty '.scenes = {}' 'scenes = {}'
expect scenes_type '.scenes = {"a": 3}' 'scenes.a is a number'
expect scenes_name '.scenes = {"a_b": {}}' 'scenes: name "a_b"'
expect scenes_file '.scenes = {"a": "nothere.json"}' 'scenes.a = '
expect scenes_value '.scenes = {"a": {"demand": {"lateral_gap_m": -1}}}' 'demand.lateral_gap_m'
echo '[1]' >scene_array.json
expect scenes_array '.scenes = {"a": "scene_array.json"}' 'not a JSON object'
# Not JSON, not an object, no such file.
printf '{"planners": [' >broken.json
rc=0; "$SWEEP" plan broken.json --out out_broken --highway "$HIGHWAY" 2>broken.err || rc=$?
[ "$rc" -eq 2 ] && grep -q "broken.json: not valid JSON" broken.err || fail "broken JSON: exit $rc, $(cat broken.err)"
ok
echo '[1]' >array.json
rc=0; "$SWEEP" plan array.json --out out_array --highway "$HIGHWAY" 2>array.err || rc=$?
[ "$rc" -eq 2 ] && grep -q "allowed a JSON object" array.err || fail "array grid: exit $rc, $(cat array.err)"
ok
rc=0; "$SWEEP" plan nothere.json --out out_none --highway "$HIGHWAY" 2>none.err || rc=$?
[ "$rc" -eq 2 ] && grep -q "nothere.json: no such file" none.err || fail "missing grid: exit $rc, $(cat none.err)"
ok
# Bad options of the other commands.
echo "$good" >good.json
"$SWEEP" plan good.json --out ok --highway "$HIGHWAY" >/dev/null
rc=0; "$SWEEP" run ok -j 0 2>j.err || rc=$?
[ "$rc" -eq 2 ] && grep -q -- "-j = 0: allowed an integer >= 1" j.err || fail "run -j 0: exit $rc, $(cat j.err)"
ok
rc=0; "$SWEEP" submit ok --time soon --dry-run 2>t.err || rc=$?
[ "$rc" -eq 2 ] && grep -q -- "--time = soon: allowed" t.err || fail "submit --time soon: exit $rc, $(cat t.err)"
ok
rc=0; "$SWEEP" status nodir 2>d.err || rc=$?
[ "$rc" -eq 2 ] && grep -q "DIR = nodir: no such folder" d.err || fail "status nodir: exit $rc, $(cat d.err)"
ok
rc=0; "$SWEEP" frobnicate 2>c.err || rc=$?
[ "$rc" -eq 2 ] && grep -q "unknown command frobnicate: allowed plan, run, submit, status, merge, import (sweep --help)$" c.err || fail "unknown command: exit $rc, $(cat c.err)"
ok
finish
