#!/usr/bin/env bash
# Makes a tiny simulated world and a one-step lite model (cached in the build tree),
# then runs the real-model server tests against them.
#   real_model_test.sh <binary dir> <test binary>
set -euo pipefail
build="$1"
test_binary="$2"
fixtures="$build/test-fixtures/server-real-model"
# Made anew when the radarplace binary is newer than the model (an older build's folder).
if [ ! -f "$fixtures/model/model.json" ] || [ "$build/cli/radarplace" -nt "$fixtures/model/model.json" ]; then
  rm -rf "$fixtures"
  mkdir -p "$fixtures"
  "$build/cli/radarplace" simulate --out "$fixtures/sim" --preset tiny --quiet
  "$build/cli/radarplace" train --out "$fixtures/model" --train "$fixtures/sim/train-00" \
    --defaults paper --epochs 1 --steps 1 --batch 2 --threads 2 --quiet
fi
RADARPLACE_TEST_MODEL_DIR="$fixtures/model" RADARPLACE_TEST_FORAY="$fixtures/sim/map" \
  exec "$test_binary"
