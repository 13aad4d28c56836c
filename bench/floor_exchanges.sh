#!/usr/bin/env bash
# The DDS floor (bench/dds_floor.cpp) of three lockstep exchanges, per N:
#   direct  each robot reads the tick and every peer's output (the nodes today);
#   star    the tick out, each robot's output back; robots read no peer;
#   relay   star with every robot's output of step k-1 in the tick
#           (bench/floor.idl RelayTick), what a relaying world would send.
# For each N the three run one after the other (listeners, as the nodes), so
# they see the same state of the shared machine, in 3 rounds for N <= 16 (the
# report takes the median) and one for N >= 32; each line also records the
# load average when it ran. Results as JSON lines to
# $RESULTS/dds_floor_exchanges.jsonl and $RESULTS/dds_floor_exchanges.json
# (date, commit, load at start and end); report.py writes the table.
# Usage: bench/floor_exchanges.sh [SIZES (default "1:3000 2:3000 4:2000 8:1000
#        16:600 32:300 64:120 96:60", N:STEPS)]; FLOOR_TIMEOUT (default 180 s);
#        EXCHANGES (default "direct star relay", the order of each round).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}
results=${RESULTS:-/tmp/formation_bench_results}
floor=$build/bench/formation_dds_floor
[ -x "$floor" ] || { echo "floor_exchanges: missing $floor" >&2; exit 2; }
mkdir -p "$results"
sizes=${1:-1:3000 2:3000 4:2000 8:1000 16:600 32:300 64:120 96:60}
# Start-up and step time-out of each run [s]: 65 and 97 processes discovering
# each other on a loaded 2-core machine can take minutes.
timeout=${FLOOR_TIMEOUT:-180}
# A private DDS domain, locked as run_scenario.sh locks its domains.
exec {lockfd}< <(exec "$build/launcher/formation_launch" lock-domain --first 230 --last 120)
read -r -u "$lockfd" domain || { echo "floor_exchanges: no free DDS domain" >&2; exit 2; }
load() { cut -d' ' -f1-3 /proc/loadavg; }
out=$results/dds_floor_exchanges.jsonl
: >"$out"
load_start=$(load) date_start=$(date -u +%Y-%m-%dT%H:%M:%SZ)
for spec in $sizes; do
  n=${spec%%:*} steps=${spec##*:}
  rounds=3; [ "$n" -ge 32 ] && rounds=1  # 33+ processes on 2 cores: one round
  for round in $(seq 1 "$rounds"); do for exchange in ${EXCHANGES:-direct star relay}; do
    l=$(load)
    line=$("$floor" --robots "$n" --steps "$steps" --warmup $((steps / 10 + 10)) --runs 1 \
      --domain "$domain" --exchange "$exchange" --listeners --timeout "$timeout") || true
    [ -n "$line" ] || line="{\"robots\": $n, \"steps\": $steps, \"exchange\": \"$exchange\", \"ok\": false}"
    echo "${line%\}}, \"round\": $round, \"load\": \"$l\"}" | tee -a "$out"
  done; done
done
cat >"$results/dds_floor_exchanges.json" <<JSON
{"date": "$date_start", "commit": "$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$root" diff --quiet 2>/dev/null || echo +changes)",
 "nproc": $(nproc), "load_at_start": "$load_start", "load_at_end": "$(load)"}
JSON
