#!/usr/bin/env bash
# `radarplace train` end to end: with no recipe options it trains the shipped recipe,
# `--defaults paper` the paper's, validation lets the starting weights compete for the
# kept weights unless told not to, a run given no validation pair holds a drive out for
# one, and a foray without ground truth turns cross-drive
# positives off under the shipped recipe but is an error when a radius is asked for.
#   train_defaults_test.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
source "$(dirname "$0")/../common/script_checks.sh"
build="$1"
work="$2"
radarplace="$build/cli/radarplace"
rm -rf "$work"
mkdir -p "$work"
"$radarplace" simulate --out "$work/sim" --preset tiny --quiet
train() { "$radarplace" train --epochs 1 --steps 1 --batch 2 --threads 2 --quiet "$@"; }

train --train "$work/sim/train-00" --out "$work/shipped"
m="$work/shipped/model.json"
expect "shipped strategy" "$(field "$m" 'm["strategy"]')" vT
expect "shipped head" "$(field "$m" 'm["head"]')" projection
expect "shipped query headings" "$(field "$m" 'm["query_headings"]')" 2
expect "shipped lateral search" "$(field "$m" 'm["query_lateral_m"]')" 3.5
expect "shipped offset" "$(field "$m" 'm["training"]["offset_m"]')" 3.0
expect "shipped one-foray batches" "$(field "$m" 'm["training"]["one_foray_per_batch"]')" True
expect "shipped augmentation" "$(field "$m" '"augment" in m["training"]')" True
expect "shipped cross-drive" "$(field "$m" 'm["training"]["cross_drive"]["radius_m"]')" 5.0

train --train "$work/sim/train-00" --out "$work/paper" --defaults paper
m="$work/paper/model.json"
expect "paper strategy" "$(field "$m" 'm["strategy"]')" vTR2
expect "paper head" "$(field "$m" 'm["head"]')" classifier
expect "paper query headings" "$(field "$m" 'm["query_headings"]')" 1
expect "paper lateral search" "$(field "$m" 'm["query_lateral_m"]')" 0.0
expect "paper augmentation" "$(field "$m" '"augment" in m["training"] or "cross_drive" in m["training"]')" False

# With a validation pair the starting weights compete for the kept weights: a step too
# small to change any score ties with them, and the tie keeps them, said on stdout.
val=(--val-map "$work/sim/map" --val-query "$work/sim/query")
train --train "$work/sim/train-00" --out "$work/tie" --lr 1e-9 "${val[@]}" > "$work/tie.out"
grep -q "the starting weights scored best .*no validated step beat them, of 1" "$work/tie.out" ||
  { echo "FAIL: no word that the starting weights were kept:" >&2; cat "$work/tie.out" >&2; exit 1; }
m="$work/tie/model.json"
expect "initial candidate recorded" "$(field "$m" 'm["training"]["initial_candidate"]')" True
expect "initial weights kept" "$(field "$m" 'm["training"]["validation"]["kept"]')" initial
train --train "$work/sim/train-00" --out "$work/tie-off" --lr 1e-9 "${val[@]}" \
  --no-initial-candidate > /dev/null
m="$work/tie-off/model.json"
expect "no initial candidate" "$(field "$m" '"initial_candidate" in m["training"]')" False
expect "a step kept" "$(field "$m" 'm["training"]["validation"]["best_step"]')" 0

# Without a pair, three forays with ground truth: the last is held out of training as the
# validation query against the one overlapping it most, which trains; --no-hold-out
# trains on all three, unvalidated.
three=("$work/sim/train-00" "$work/sim/map" "$work/sim/query")
train --train "${three[@]}" --out "$work/held" 2> "$work/held.err" > /dev/null
grep -q "no --val-map given: $work/sim/query is held out of training as the validation query" \
  "$work/held.err" || { echo "FAIL: no word of the held-out drive:" >&2; cat "$work/held.err" >&2; exit 1; }
m="$work/held/model.json"
expect "held-out query" "$(field "$m" 'm["training"]["validation"]["query"]')" "$work/sim/query"
expect "its map trains" "$(field "$m" 'm["training"]["validation"]["map_trained"]')" True
expect "the query does not train" "$(field "$m" '"'"$work/sim/query"'" in m["training"]["forays"]')" False
expect "the map trains" "$(field "$m" 'm["training"]["validation"]["map"] in m["training"]["forays"]')" True
train --train "${three[@]}" --out "$work/all" --no-hold-out > /dev/null
m="$work/all/model.json"
expect "no hold-out: no validation" "$(field "$m" '"validation" in m["training"]')" False
expect "no hold-out: every foray trains" "$(field "$m" 'len(m["training"]["forays"])')" 3
# A run started on every drive does not resume into one that holds a drive out; the
# refusal says how to resume it.
train --train "${three[@]}" --out "$work/upgrade" --no-hold-out > /dev/null
if train --train "${three[@]}" --out "$work/upgrade" --epochs 2 --resume > /dev/null 2> "$work/upgrade.err"; then
  echo "FAIL: a run on every drive resumed with a drive held out" >&2
  exit 1
fi
grep -q "different settings.*resume with --no-hold-out" "$work/upgrade.err" ||
  { echo "FAIL: no hint to resume with --no-hold-out:" >&2; cat "$work/upgrade.err" >&2; exit 1; }
train --train "${three[@]}" --out "$work/upgrade" --epochs 2 --resume --no-hold-out > /dev/null
expect "resumed on every drive" "$(field "$work/upgrade/model.json" 'm["training"]["steps"]')" 2

# The tiny world's training drives never come within 25 m of its query: no pair, said why.
"$radarplace" train --epochs 1 --steps 1 --batch 2 --threads 2 --out "$work/apart" \
  --train "$work/sim/train-00" "$work/sim/train-01" "$work/sim/query" 2> "$work/apart.err" > /dev/null
grep -q "no validation pair (no training foray has 50 of its scans within 25 m of another's; the most: 0 " \
  "$work/apart.err" || { echo "FAIL: no word why no drive was held out:" >&2; cat "$work/apart.err" >&2; exit 1; }
expect "no pair: every foray trains" "$(field "$work/apart/model.json" 'len(m["training"]["forays"])')" 3

# A foray of radar only: the same scans without the INS file.
mkdir -p "$work/own"
cp -r "$work/sim/train-00" "$work/own/drive"
rm -rf "$work/own/drive/gps"
train --train "$work/own/drive" --out "$work/own-model" 2> "$work/own.err"
grep -q "cross-drive positives off: .*drive has no ground-truth poses" "$work/own.err" ||
  { echo "FAIL: no note that cross-drive positives are off:" >&2; cat "$work/own.err" >&2; exit 1; }
expect "no cross-drive recorded" "$(field "$work/own-model/model.json" '"cross_drive" in m["training"]')" False
if train --train "$work/own/drive" --out "$work/asked" --cross-drive-radius 5 2> "$work/asked.err"; then
  echo "FAIL: an explicit --cross-drive-radius trained on a foray without poses" >&2
  exit 1
fi
grep -q "need ground-truth poses" "$work/asked.err" ||
  { echo "FAIL: the error does not say poses are missing:" >&2; cat "$work/asked.err" >&2; exit 1; }
echo "train defaults: ok"
