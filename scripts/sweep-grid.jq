# The grid expansion of `sweep plan` (scripts/sweep, expand_grid): validates a grid file and
# prints its shards as a JSON array of {id, axes, config}. Every message names the grid key.
# Arguments (jq --arg / --argjson): $model, the network model to pin ("" for none); $insertion,
# the entrance rule to pin as demand.insertion where the grid sets none ("" pins nothing: a
# legacy plan); $scenes, the grid's scenes read by the caller (name -> configuration overlay,
# in the order of the grid) or null.
def fail(k; v; allowed): error("\(k) = \(v | tojson): allowed \(allowed)");
def distinct(k):
  . as $l | reduce range(0; length) as $i ({};
    ($l[$i] | tojson) as $s
    | if has($s) then fail("\(k)[\($i)]"; $l[$i]; "distinct values (\($s) appears twice)")
      else . + {($s): true} end) | $l;
def list(k; pred; what):
  if type != "array" then fail(k; .; "a non-empty array of \(what)")
  elif length == 0 then fail(k; .; "a non-empty array of \(what) (the list is empty)")
  else (to_entries | map(if (.value | pred) then . else
          fail("\(k)[\(.key)]"; .value; what) end) | map(.value)) | distinct(k) end;
def id_part: if type == "string" then gsub("[^A-Za-z0-9.+-]"; "-") else tojson end;
# A shard id piece from a budget or flow value: integers without a fraction.
def num_label: if . == floor then (floor | tostring) else tostring end;

. as $g
| if type != "object" then fail("the grid"; .; "a JSON object (docs/sweep.md)") else . end
| (["description", "planners", "flows", "iterations", "time_budgets_s", "seeds",
    "duration_s", "threads", "search_free", "vary", "scenes", "config", "highway", "model"]) as $keys
| (keys_unsorted | map(select(. as $k | $keys | index($k) | not))) as $unknown
| if ($unknown | length) > 0 then
    error("unknown key \($unknown[0]): allowed keys \($keys | join(", "))") else . end
| (["planners", "flows", "seeds", "duration_s"]
   | map(select(. as $k | $g | has($k) | not))) as $missing
| if ($missing | length) > 0 then
    error("missing key \($missing[0]): allowed a grid with planners, flows, seeds, duration_s and one of iterations, time_budgets_s") else . end
| if has("iterations") and has("time_budgets_s") then
    error("iterations and time_budgets_s both given: allowed one of them (the budget axis)")
  elif (has("iterations") or has("time_budgets_s")) | not then
    error("missing key iterations: allowed iterations (MCTS iterations per decision) or time_budgets_s (seconds per decision)")
  else . end
| ($g.planners | list("planners"; type == "string" and length > 0; "planner names")) as $planners
| ($g.flows | list("flows"; type == "number" and . >= 0; "numbers >= 0 (veh/h)")) as $flows
| (if has("iterations") then
     {key: "iterations", tag: "i",
      values: ($g.iterations | list("iterations"; type == "number" and . >= 1 and . == floor; "integers >= 1"))}
   else
     {key: "time_budget_s", tag: "t",
      values: ($g.time_budgets_s | list("time_budgets_s"; type == "number" and . > 0; "numbers > 0 (s)"))}
   end) as $budget
| ($g.seeds | list("seeds"; type == "number" and . >= 0 and . == floor; "integers >= 0")) as $seeds
| ($g.duration_s | if type == "number" and . > 0 then . else fail("duration_s"; .; "a number > 0 (s)") end) as $duration
| ($g.threads // 1 | if type == "number" and . >= 1 and . == floor then . else fail("threads"; .; "an integer >= 1") end) as $threads
| ($g.search_free // ["nn"] | if type == "array" and all(.[]; type == "string") then . else
     fail("search_free"; .; "an array of planner names (planners that ignore the budget)") end) as $search_free
| ($g.config // {} | if type == "object" then . else fail("config"; .; "an object of highway config keys") end) as $config
| ($g.vary // {} | if type == "object" then . else
     fail("vary"; .; "an object of dotted highway config keys to lists of values") end) as $vary
| ($vary | to_entries | map(
     .key as $k
     | if ($k | test("^[a-z_]+\\.[a-z_]+$")) | not then
         error("vary key \($k | tojson): allowed a dotted highway config key such as planner.uct_c")
       elif ["simulation.seed", "simulation.duration_s", "simulation.threads",
             "demand.flow_veh_per_h", "planner.kind", "planner.iterations",
             "planner.time_budget_s"] | index($k) then
         error("vary key \($k): set by the grid itself; allowed other config keys")
       else {key: $k, tag: ($k | split(".") | .[1]),
             values: (.value | list("vary.\($k)"; type != "object" and type != "array"; "numbers, strings or booleans"))} end)) as $axes
| ($axes | map(.tag) | (length != (unique | length))) as $dup_tag
| if $dup_tag then error("vary: two keys end in the same name: allowed keys whose last parts differ (they name the shard ids)") else . end
# Keys the grid sets itself must not come from config.
| ([["simulation", "seed"], ["simulation", "duration_s"], ["simulation", "threads"],
    ["demand", "flow_veh_per_h"], ["planner", "kind"], ["planner", "time_budget_s"]]
   + (if $budget.key == "iterations" then [["planner", "iterations"]] else [] end)
   + ($axes | map(.key | split("."))))
  as $owned
| ($owned | map(select(. as $p | $config | try getpath($p) catch null | . != null))) as $clash
| if ($clash | length) > 0 then
    error("config.\($clash[0] | join(".")): set by the grid axes; allowed other config keys (move it to the axis)") else . end
# The product of the axes.
# Scenes (read by cmd_plan: name -> configuration overlay, in the order of the grid) or none.
| ($scenes // {} | to_entries) as $scene_list
| [ $planners[] as $p
    | ($scene_list | if length == 0 then [null] else . end)[] as $c
    | $flows[] as $f
    | (if ($search_free | index($p)) then [null] else $budget.values end)[] as $b
    | (reduce $axes[] as $a ([{}]; [.[] as $acc | $a.values[] | $acc + {($a.key): .}]))[] as $v
    | $seeds[] as $s
    | {id: ([$p] + (if $c == null then [] else [$c.key] end) + ["f\($f | num_label)"]
            + (if $b == null then [] else ["\($budget.tag)\($b | num_label)"] end)
            + ($axes | map(.tag as $t | $v[.key] | "\($t)\(id_part)"))
            + ["s\($s | num_label)"] | join("_")),
       axes: ({planner: $p} + (if $c == null then {} else {scene: $c.key} end)
              + {flow_veh_per_h: $f}
              + (if $b == null then {} else {($budget.key): $b} end)
              + $v + {seed: $s, duration_s: $duration}),
       config: ((if $c == null then $config else $config * $c.value end)
                | .output.trajectories = (.output.trajectories // false)
                | .output.fcd = (.output.fcd // false)
                | (if $model != "" and ($p | IN("nn-mcts", "nn")) then .planner.model = $model else . end)
                | reduce ($v | to_entries[]) as $e (.; setpath($e.key | split("."); $e.value))
                | .planner.kind = $p
                | .demand.flow_veh_per_h = $f
                | (if $b == null then . elif $budget.key == "iterations" then .planner.iterations = $b
                   else .planner.time_budget_s = $b | .planner.iterations = (.planner.iterations // 0) end)
                | .simulation.seed = $s
                | .simulation.duration_s = $duration
                | .simulation.threads = $threads
                # The entrance rule, pinned or given by the grid, last in "demand": so a
                # grid that names the default gets the same bytes as one that leaves it
                # out, and a configuration without the key (a legacy plan) is this one
                # without that line.
                | (if .demand.insertion != null then .demand.insertion as $i
                     | del(.demand.insertion) | .demand.insertion = $i
                   elif $insertion != "" then .demand.insertion = $insertion else . end))} ]
| (map(.id) | group_by(.) | map(select(length > 1)) | .[0][0]) as $dup
| if $dup != null then error("vary: two shards get the id \($dup): allowed values that differ after replacing characters other than A-Z a-z 0-9 . + - by -") else . end
