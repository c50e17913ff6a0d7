#!/usr/bin/env bash
# Makes (once, then reuses) a tiny simulated world and a one-step lite model for tests
# that start the real radarplace-server: DIR/sim/{map,query,train-00}, DIR/model.
# Tests running at once under `ctest -j` share DIR, so the first builds it under a lock
# and the others wait for it. A radarplace binary newer than the model makes it anew: a
# fixture of an older build may not be what this one writes (or loads).
#   tiny_model.sh BUILD_DIR DIR
set -euo pipefail
build="$1" dir="$2"
mkdir -p "$(dirname "$dir")"
exec 9>"$dir.lock"
flock 9
if [ ! -f "$dir/model/model.json" ] || [ "$build/cli/radarplace" -nt "$dir/model/model.json" ]; then
  rm -rf "$dir"
  mkdir -p "$dir"
  "$build/cli/radarplace" simulate --out "$dir/sim" --preset tiny --quiet
  "$build/cli/radarplace" train --out "$dir/model" --train "$dir/sim/train-00" \
    --defaults paper --epochs 1 --steps 1 --batch 2 --threads 2 --quiet
fi
