#!/usr/bin/env bash
# The README's main command at CI size: scripts/demo with the tiny preset, twice.
# The first run must build everything and print the summary; the second must reuse
# the world, the model and the route (and localize again).
#   demo_test.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
SOURCE="$1" BUILD="$2" WORK="$3"
rm -rf "$WORK"
mkdir -p "$WORK"
export BUILD DEMO_OUT="$WORK/out" DEMO_SCALE=tiny
fail() { echo "demo_test: $*" >&2; exit 1; }

bash "$SOURCE/scripts/demo" >"$WORK/first.log" 2>&1 || { tail -40 "$WORK/first.log"; fail "first run failed"; }
for line in "served model       shipped" "Recall@1 at 25 m   all" "offline Recall@1" "answered with a pass of the other category: rpt" "latency (stream)   p50" "bytes per scan" "matches "; do
  grep -q "$line" "$WORK/first.log" || { tail -30 "$WORK/first.log"; fail "summary lacks '$line'"; }
done
/usr/bin/python3 - "$DEMO_OUT" "$SOURCE/models/default/model.json" <<'PY'
import json, os, sys
out = sys.argv[1]
width = json.load(open(sys.argv[2]))["width"]  # the served (shipped) model's image
s = json.load(open(os.path.join(out, "localize.json")))
queries = len([l for l in open(os.path.join(out, "world", "query", "radar.timestamps")) if l.strip()])
assert s["localized"] == queries == s["scans"], (s["localized"], queries)
assert s["stream"] and s["prepare"] == "cartesian", s
assert 0.0 <= s["recall_at_1"]["all"] <= 1.0 and s["eligible"]["all"] > 0, s
# A W x W 8-bit image and its Scan Context cells (40 x 120 bytes), not a polar sweep
# (400 azimuths x 3,768 bins, 1.5 MB).
assert s["bytes_per_scan"]["sent"] < width * width + 40 * 120 + 1024, (width, s)
rows = open(os.path.join(out, "matches.csv")).read().splitlines()
assert len(rows) == queries + 1, len(rows)
assert os.path.exists(os.path.join(out, "model", "model.json"))
PY
# The server was stopped by the script's trap: nothing listens on its port any more.
port=$(grep -o 'start radarplace-server on 127.0.0.1:[0-9]*' "$WORK/first.log" | grep -o '[0-9]*$')
if "$BUILD/client/radarplace-health-probe" --target "127.0.0.1:$port" --timeout 1 >/dev/null 2>&1; then
  fail "the demo left its server running on port $port"
fi

bash "$SOURCE/scripts/demo" >"$WORK/second.log" 2>&1 || { tail -40 "$WORK/second.log"; fail "second run failed"; }
for reused in "reusing $DEMO_OUT/world" "reusing $DEMO_OUT/model" "reusing route 'demo-map'"; do
  grep -q "$reused" "$WORK/second.log" || { tail -30 "$WORK/second.log"; fail "second run did not say '$reused'"; }
done
grep -q "Recall@1 at 25 m" "$WORK/second.log" || fail "second run printed no summary"
echo "demo_test: ok ($(grep '^time ' "$WORK/first.log"))"
