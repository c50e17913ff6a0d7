#!/usr/bin/env bash
# scripts/train-composite end to end on the tiny world: two networks of the shipped
# recipe at 1 m and 2 m, validated, composed into a folder `radarplace eval` loads; a
# drive held out when no pair is given; and its refusals of missing, unpaired or
# clashing arguments.
#   train_composite_test.sh SOURCE_DIR BUILD_DIR SCRATCH_DIR
set -euo pipefail
source "$(dirname "$0")/../common/script_checks.sh"
source_dir="$1" build="$2" work="$3"
script="$source_dir/scripts/train-composite"
rm -rf "$work"
mkdir -p "$work"
"$build/cli/radarplace" simulate --out "$work/sim" --preset tiny --quiet
export BUILD="$build"

refused() {  # refused WHAT MESSAGE ARGS...: the script exits 2 naming the mistake
  local what="$1" message="$2" rc=0
  shift 2
  "$script" "$@" > /dev/null 2> "$work/refused.err" || rc=$?
  [ $rc -eq 2 ] || { echo "FAIL: $what: exit $rc, expected 2" >&2; cat "$work/refused.err" >&2; exit 1; }
  grep -q -- "$message" "$work/refused.err" ||
    { echo "FAIL: $what: no '$message' in:" >&2; cat "$work/refused.err" >&2; exit 1; }
}
refused "no training forays" "--train FORAY... is required" --out "$work/x" --val-map a --val-query b
refused "unpaired validation" "got 2 maps and 1 queries" --train "$work/sim/train-00" \
  --val-map "$work/sim/map" "$work/sim/map" --val-query "$work/sim/query" --out "$work/x"
refused "a bad count" "--steps: expected a whole number, got 'ten'" --train "$work/sim/train-00" \
  --val-map "$work/sim/map" --val-query "$work/sim/query" --out "$work/x" --steps ten
refused "a folder in the way" "exists and is not empty" --train "$work/sim/train-00" \
  --val-map "$work/sim/map" --val-query "$work/sim/query" --out "$work/sim"

"$script" --train "$work/sim/train-00" --val-map "$work/sim/map" --val-query "$work/sim/query" \
  --out "$work/model" --steps 2 --validate-every 1 --threads 2 2> "$work/train.err"
m="$work/model/model.json"
expect "composite runtime" "$(field "$m" 'm["runtime"]')" composite
expect "members" "$(field "$m" 'm["members"]')" "['member-1', 'member-2']"
expect "served lateral search" "$(field "$m" 'm["query_lateral_m"]')" 3.5
for k in 1 2; do
  mm="$work/model/member-$k/model.json"
  expect "member $k pixel size" "$(field "$mm" 'm["metres_per_pixel"]')" "$k.0"
  expect "member $k strategy (the shipped recipe)" "$(field "$mm" 'm["strategy"]')" vT
  expect "member $k steps" "$(field "$mm" 'm["training"]["steps"]')" 2
  expect "member $k validated" "$(field "$mm" '"initial" in m["training"]["validation"]')" True
done
"$build/cli/radarplace" eval --map "$work/sim/map" --query "$work/sim/query" --method kl \
  --model "$work/model" --out "$work/eval" --quiet > /dev/null
expect "evaluated with the composite" "$(field "$work/eval/metrics.json" 'm["num_queries"] > 0')" True

# No pair: both networks hold out the same drive of --train and validate on it.
"$script" --train "$work/sim/train-00" "$work/sim/map" "$work/sim/query" --out "$work/held" \
  --steps 1 --threads 2 2> "$work/held.err"
for k in 1 2; do
  mm="$work/held/member-$k/model.json"
  expect "member $k held out the query" "$(field "$mm" 'm["training"]["validation"]["query"]')" "$work/sim/query"
  expect "member $k's map trains" "$(field "$mm" 'm["training"]["validation"]["map_trained"]')" True
done
grep -q "was not validated" "$work/held.err" && { echo "FAIL: a validated network called unvalidated" >&2; exit 1; }
# Drives that never meet: no pair to hold out, said.
"$script" --train "$work/sim/train-00" "$work/sim/train-01" "$work/sim/query" --out "$work/apart" \
  --steps 1 --threads 2 2> "$work/apart.err"
grep -q "the 1 m network was not validated" "$work/apart.err" ||
  { echo "FAIL: no word that the networks were not validated:" >&2; cat "$work/apart.err" >&2; exit 1; }
echo "train-composite: ok"
