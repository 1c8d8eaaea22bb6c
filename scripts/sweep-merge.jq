# The tables of `sweep merge`, from its records: [{id, axes: {...}, config, metrics: {...}}] in
# plan order. --arg what csv: results.csv, one row per shard (id, axes, config_sha256 (the
# configuration's fingerprint), every metric); groups:
# groups.csv, per group of shards that differ only in the seed: seeds, then mean, sd and n of
# each metric; md: results.md (mean +- sd, needs --arg title and --argjson total).
# Sample standard deviation (n - 1); a single seed has sd 0; nulls (undefined values) are left
# out of a metric's mean, and its n says how many seeds had a value.

def union(f): reduce (.[] | f | keys_unsorted[]) as $k ([]; if any(.[]; . == $k) then . else . + [$k] end);

def cell:
  if . == null then ""
  elif type == "string" then (if test("[,\"\n]") then "\"" + gsub("\""; "\"\"") + "\"" else . end)
  else tostring end;

def csvrow: map(cell) | join(",");

def stats:
  map(select(. != null)) as $v
  | ($v | length) as $n
  | if $n == 0 then {mean: null, sd: null, n: 0}
    else ($v | add / $n) as $m
    | {mean: $m,
       sd: (if $n > 1 then ($v | map((. - $m) * (. - $m)) | add / ($n - 1) | sqrt) else 0 end),
       n: $n} end;

# Groups in order of first appearance, keyed by every axis but the seed.
def groups($gcols):
  reduce .[] as $r ({order: [], g: {}};
    ($gcols | map($r.axes[.])) as $key
    | ($key | tojson) as $k
    | if .g[$k] then .g[$k] += [$r] else .order += [$k] | .g[$k] = [$r] end)
  | . as $acc | [$acc.order[] | $acc.g[.]];

# Fixed-point text with d decimals.
def fixed(d):
  if d == 0 then (round | tostring)
  else (. * pow(10; d) | round) as $r
  | ($r | if . < 0 then -. else . end | tostring) as $s
  | (if ($s | length) <= d then ("0" * (d + 1 - ($s | length))) + $s else $s end) as $p
  | (if $r < 0 then "-" else "" end) + $p[0:(($p | length) - d)] + "." + $p[(($p | length) - d):]
  end;

def decimals: (if . < 0 then -. else . end) as $a
  | if $a >= 1000 then 0 elif $a >= 100 then 1 elif $a >= 10 then 2 else 3 end;

# $int: the metric only ever takes integer values (a count): one decimal is enough.
def show($seeds; $int):
  if .n == 0 then "n/a"
  else (if $int then 1 else (.mean | decimals) end) as $d
  | "\(.mean | fixed($d)) +- \(.sd | fixed($d))" + (if .n < $seeds then " (n=\(.n))" else "" end)
  end;

def column_name:
  {planner: "planner", flow_veh_per_h: "veh/h", iterations: "iterations",
   time_budget_s: "time budget (s)", duration_s: "duration (s)"}[.] // .;

. as $records
| ($records | union(.axes)) as $acols
| ($records | union(.metrics)) as $mcols
| ($acols | map(select(. != "seed"))) as $gcols
| ($mcols | map(. as $m | $records | all(.[]; .metrics[$m] | . == null or . == floor))) as $ints
| if $what == "csv" then
    (["id"] + $acols + ["config_sha256"] + $mcols | csvrow),
    ($records[] | . as $r
     | [$r.id] + ($acols | map($r.axes[.])) + [$r.config] + ($mcols | map($r.metrics[.])) | csvrow)
  else
    ($records | groups($gcols) | map(. as $g
      | {key: ($gcols | map($g[0].axes[.])), seeds: ($g | length),
         stats: ($mcols | map(. as $m | $g | map(.metrics[$m]) | stats))})) as $groups
    | if $what == "groups" then
        ($gcols + ["seeds"] + ($mcols | map("\(.).mean", "\(.).sd", "\(.).n")) | csvrow),
        ($groups[] | .key + [.seeds] + (.stats | map(.mean, .sd, .n)) | csvrow)
      else
        # results.md: the usual headline metrics first, then every metric, five to a table.
        # The headline's last four are the entrance's (summaries since the entrance split):
        # gap collisions in the entrance zone and on the rest of the road, conflicts at birth
        # (0 under a safe insertion rule) and the served share. Absent metrics are left out;
        # a group without a value shows n/a.
        (["collisions", "safety.gap_collisions", "mean_speed_mps", "mean_delay_s",
          "mean_decision_us", "safety.zones.entrance.gap_collisions",
          "safety.zones.road.gap_collisions", "safety.conflicts_at_birth", "served_share"]
         | map(. as $k | select($mcols | any(.[]; . == $k)))) as $head
        | ([$head] + ([range(0; $mcols | length; 5)] | map($mcols[.:(. + 5)]))) as $tables
        | "# Sweep results: \($title)",
          "",
          "\($records | length) of \($total) shards done. Each row is the mean +- sample standard deviation over its seeds (n=k: only k seeds had a value).",
          ($tables | to_entries[] | .key as $t | .value as $cols
            | select($cols | length > 0)
            | "",
              (if $t == 0 then "## Headline metrics" elif $t == 1 then "## Every metric of summary.json" else empty end),
              (if $t <= 1 then "" else empty end),
              "| " + ($gcols + ["seeds"] + $cols | map(column_name) | join(" | ")) + " |",
              "|" + ([$gcols[], "seeds", $cols[]] | map("---") | join("|")) + "|",
              ($groups[] | . as $g
                | "| " + ($g.key | map(if . == null then "-" else tostring end)
                         + [$g.seeds | tostring]
                         + ($cols | map(. as $c | $mcols | index($c) as $i | $g.stats[$i] | show($g.seeds; $ints[$i])))
                         | join(" | ")) + " |"))
      end
  end
