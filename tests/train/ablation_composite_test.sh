#!/usr/bin/env bash
# `radarplace ablation --resolutions`: the strategies' models made as the shipped model
# is, one network per pixel size joined into a composite, evaluated at the served
# lateral search; bad pixel sizes refused before any training; models reused on a rerun.
#   ablation_composite_test.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
source "$(dirname "$0")/../common/script_checks.sh"
build="$1"
work="$2"
radarplace="$build/cli/radarplace"
rm -rf "$work"
mkdir -p "$work"
"$radarplace" simulate --out "$work/sim" --preset tiny --quiet
sim="$work/sim"
ablation() {
  "$radarplace" ablation --train "$sim/train-00" --map "$sim/map" --query "$sim/query" \
    --epochs 1 --steps 1 --batch 2 --threads 2 --loader-threads 1 --quiet "$@"
}
refused() {  # refused MESSAGE ARGS...: a usage error naming MESSAGE, and nothing trained
  local message="$1"
  shift
  local code=0
  ablation --out "$work/refused" "$@" 2> "$work/refused.err" || code=$?
  expect "exit code of $*" "$code" 2
  grep -q -- "$message" "$work/refused.err" ||
    { echo "FAIL: '$*' does not say '$message':" >&2; cat "$work/refused.err" >&2; exit 1; }
  if [ -e "$work/refused/models" ]; then echo "FAIL: '$*' trained before refusing" >&2; exit 1; fi
}
refused "not a whole multiple of the finest" --resolutions 1 1.5
refused "1 is given twice" --resolutions 1 2 1
refused "expected metres per pixel > 0, got -2" --resolutions 1 -2
refused "expected metres per pixel, got 'wide'" --resolutions 1 wide
refused "served-lateral: expected 0 or 1..63 pixels" --served-lateral 0.2
refused "weight-average: expected a decay in" --weight-average 1

out="$work/two-scale"
ablation --out "$out" --strategies vT --resolutions 1 2 --query-lateral 0 --served-lateral 3 \
  2> "$work/first.err"
expect "1 m network's pixel size" "$(field "$out/models/vT-1m/model.json" 'm["metres_per_pixel"]')" 1.0
expect "2 m network's pixel size" "$(field "$out/models/vT-2m/model.json" 'm["metres_per_pixel"]')" 2.0
expect "networks trained without lateral search" \
  "$(field "$out/models/vT-2m/model.json" 'm["query_lateral_m"]')" 0.0
m="$out/models/vT/model.json"
expect "composite runtime" "$(field "$m" 'm["runtime"]')" composite
expect "composite members" "$(field "$m" '",".join(m["members"])')" member-1,member-2
expect "composite width (128 px of 2 m at 1 m/px)" "$(field "$m" 'm["width"]')" 256
expect "served lateral search" "$(field "$m" 'm["query_lateral_m"]')" 3.0
expect "the 2 m member is the 2 m network" \
  "$(field "$out/models/vT/member-2/model.json" 'm["model_id"]')" \
  "$(field "$out/models/vT-2m/model.json" 'm["model_id"]')"
report="$out/ablation.md"
for want in "composite of one network per pixel size (1, 2 m/px)" \
            "evaluated with a lateral search of 3 m (trained with 0 m)" \
            "vT at 2 m/px: 1 steps" "| vT |" "| SC |"; do
  grep -qF -- "$want" "$report" || { echo "FAIL: ablation.md lacks '$want'" >&2; cat "$report" >&2; exit 1; }
done
grep -qE "vT: composite .*queries searched at 2 heading\(s\) x 3 lateral views \(3 m\)" "$report" ||
  { echo "FAIL: the composite was not evaluated at the served search:" >&2; cat "$report" >&2; exit 1; }

# A rerun keeps every network and the composite.
composite_id="$(field "$m" 'm["model_id"]')"
ablation --out "$out" --strategies vT --resolutions 1 2 --query-lateral 0 --served-lateral 3 \
  --reuse-models 2> "$work/second.err"
if grep -q "== training" "$work/second.err"; then echo "FAIL: --reuse-models trained again" >&2; exit 1; fi
grep -qF "vT: reused the composite" "$report" || { echo "FAIL: no reuse line" >&2; exit 1; }
expect "reused composite" "$(field "$m" 'm["model_id"]')" "$composite_id"

# A network retrained since makes the composite again: it holds copies of its networks.
rm -rf "$out/models/vT-2m"
ablation --out "$out" --strategies vT --resolutions 1 2 --query-lateral 0 --served-lateral 3 \
  --reuse-models 2> "$work/third.err"
grep -q "== training vT at 2 m/px" "$work/third.err" || { echo "FAIL: the 2 m network was not retrained" >&2; exit 1; }
grep -qE "^- vT: composite [0-9a-f]{16} of " "$report" ||
  { echo "FAIL: a stale composite was reused:" >&2; cat "$report" >&2; exit 1; }

# One network per strategy still, given its served lateral search.
ablation --out "$work/one" --strategies vR --query-lateral 0 --served-lateral 3 2> "$work/one.err"
expect "single model's served lateral search" \
  "$(field "$work/one/models/vR/model.json" 'm["query_lateral_m"]')" 3.0
if [ -e "$work/one/models/vR-1m" ]; then echo "FAIL: a member folder for one network" >&2; exit 1; fi
echo "ablation composite: ok"
