#!/usr/bin/env bash
# Real-time mode smoke test: a short navigation scenario paced by the wall
# clock completes, metrics.json says dds.clock "realtime" and counts late
# samples per robot, and the trajectory has a row per robot per sample.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$SCENARIOS/fig2_n4_alpha1.yaml
out=$WORK/run
duration=$(scenario_get "$scenario" "s['duration_s']")
n=$(scenario_get "$scenario" "len(s['robots'])")

run_mp "$scenario" "$out" --realtime
expect_complete "$out"

check "metrics.json: dds.clock is realtime, late_samples (>= 0) for each of the $n robots"
[ "$(json_get "$out/metrics.json" "d['dds']['clock']")" = realtime ] || fail "dds.clock: $(json_get "$out/metrics.json" "d['dds']['clock']")"
py "
import json, sys
d = json.load(open('$out/metrics.json'))
robots = {r['robot_id']: r['late_samples'] for r in d['dds']['robots']}
print('  late samples per robot:', robots, '; lost:', d['dds']['lost'])
ok = sorted(robots) == list(range(1, $n + 1)) and all(isinstance(v, int) and v >= 0 for v in robots.values())
sys.exit(0 if ok else 1)" || fail "late_samples missing or negative"
ok "clock realtime, late samples counted"

check "the trajectory has one row per robot per sample"
expected=$(rows_expected "$scenario")
[ "$(wc -l <"$out/trajectory.csv")" -eq "$expected" ] || fail "$(wc -l <"$out/trajectory.csv") lines, expected $expected"
ok "$expected lines"

# Paced by the wall clock: the run cannot take less than its duration.
check "the run took at least its simulated duration ($duration s) of wall time"
wall=$(json_get "$out/metrics.json" "d['timing']['wall_s']")
py "import sys; sys.exit(0 if $wall >= 0.99 * $duration else 1)" || fail "wall time $wall s"
ok "wall time $wall s (metrics.json timing; whole run_scenario.sh: $ELAPSED s)"
