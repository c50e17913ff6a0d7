#!/usr/bin/env bash
# Makes a tiny simulated world and a one-step lite model (tests/common/tiny_model.sh,
# cached in the build tree), then runs the real-model server tests against them.
#   real_model_test.sh <binary dir> <test binary>
set -euo pipefail
build="$1"
test_binary="$2"
fixtures="$build/test-fixtures/server-real-model"
bash "$(dirname "$0")/../common/tiny_model.sh" "$build" "$fixtures"
RADARPLACE_TEST_MODEL_DIR="$fixtures/model" RADARPLACE_TEST_FORAY="$fixtures/sim/map" \
  exec "$test_binary"
