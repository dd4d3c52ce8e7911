#!/bin/bash
# One worker: a paced twin (the OpenAPI example, a 2-D gantry), then N fast
# simulations (the 6.3.2 designed 2-SMC on the 3-D boom, 600 s) beside it.
# Prints the paced twin's staleness (how long it waited for its worker,
# /metrics) alone and with the fast runs, and how far the last fast run got.
# Usage (from the repository root, after `cargo build --release -p cranetwin`):
#   T=target/release/cranetwin N=6 bash bench/fast-beside-paced.sh
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
T=${T:-$ROOT/target/release/cranetwin}
N=${N:-6}
PORT=${PORT:-18093}
ZPORT=${ZPORT:-17493}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cat > "$WORK/z.json5" <<Z
{ mode: "peer", listen: { endpoints: ["tcp/127.0.0.1:$ZPORT"] }, connect: { endpoints: [] },
  scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }
Z
cat > "$WORK/c.toml" <<C
listen = "127.0.0.1:$PORT"
db = "$WORK/fp.db"
zenoh_config = "$WORK/z.json5"
workers = 1
C
"$T" serve --config "$WORK/c.toml" > "$WORK/out" 2> "$WORK/err" & PID=$!
sleep 2
B="http://127.0.0.1:$PORT"
TW=$(python3 -c "
import json;d=json.load(open('$ROOT/api/openapi.json'));t=d['components']['schemas']['TwinCreate']['example'];print(json.dumps(t))")
ID=$(curl -s -X POST -H 'content-type: application/json' -d "$TW" $B/api/v1/twins | python3 -c "import json,sys;print(json.load(sys.stdin)['id'])")
curl -s -X POST -H 'content-type: application/json' -d '{"target":{"y":2.0},"planner":{"kind":"smooth_step","duration_s":20.0},"settle_s":5.0}' $B/api/v1/twins/$ID/transfers > /dev/null
sleep 3
stale() { curl -s $B/metrics | grep -E "^cranetwin_realtime_staleness_seconds|^cranetwin_late_batches_total|^cranetwin_paced_batches_total" | tr '\n' ' '; echo; }
echo "paced alone: $(stale)"
SC=$(python3 -c "
import json;s=json.load(open('$ROOT/scenarios/6.3.2-smc2-boom-3d-designed.json'));s['duration_s']=600.0;print(json.dumps({'scenario':s,'pace':'fast'}))")
for i in $(seq 1 $N); do R=$(curl -s -X POST -H "content-type: application/json" -d "$SC" $B/api/v1/simulations | python3 -c "import json,sys;print(json.load(sys.stdin)[\"run_id\"])"); done
for k in 1 2 3 4 5; do sleep 1.5; echo "with $N fast: $(stale)"; done
echo "last fast run: $(curl -s $B/api/v1/runs/$R | python3 -c "import json,sys;d=json.load(sys.stdin);print(d[\"simulated_s\"], d[\"status\"])")"
kill $PID; wait $PID 2>/dev/null
