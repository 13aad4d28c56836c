#!/usr/bin/env bash
# Equivalence: a lockstep multi-process run (run_scenario.sh: world_node,
# planner_node, one robot_node per robot over DDS) writes the same
# trajectory.csv, events.csv and obstacles.csv, byte for byte, as the
# single-process simulator (formation_sim), in either exchange: direct (each
# robot reads its peers' outputs) or relay (the world relays them in its
# ticks; run_scenario.sh --exchange relay).
# Usage: test_equivalence.sh SCENARIO.yaml [direct|relay]   (default: direct)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=${1:?usage: test_equivalence.sh SCENARIO.yaml [direct|relay]}
exchange=${2:-direct}
case "$exchange" in direct|relay) ;; *) fail "exchange must be direct or relay, got '$exchange'" ;; esac
TEST_ARGS="$(basename "$scenario") ($exchange)"

log "simulator: $scenario"
run_sim "$scenario" "$WORK/sim"
run_mp "$scenario" "$WORK/mp" --exchange "$exchange"
expect_complete "$WORK/mp"
check "the run used exchange $exchange (metrics.json dds.exchange, every robot's ready line)"
[ "$(json_get "$WORK/mp/metrics.json" "d['dds']['exchange']")" = "$exchange" ] ||
  fail "dds.exchange is $(json_get "$WORK/mp/metrics.json" "d['dds'].get('exchange')")"
for log in "$WORK"/mp/logs/robot_*.log; do
  grep -q "ready: .*exchange $exchange" "$log" || fail "$(basename "$log"): no 'ready: ... exchange $exchange'"
done
ok "exchange $exchange"

check "multi-process output == single-process output (byte for byte)"
for f in trajectory.csv events.csv obstacles.csv; do
  same_file "$WORK/sim/$f" "$WORK/mp/$f" "$f"
done
check "trajectory has the number of lines its duration, team and faults imply"
read -r expected active_end samples < <(rows_implied "$scenario")
[ "$(wc -l <"$WORK/mp/trajectory.csv")" -eq "$expected" ] || fail "$(wc -l <"$WORK/mp/trajectory.csv") lines, expected $expected"
ok "$expected lines, $active_end robots active at the end"
check "metrics.json: the same invariants in both runs (samples, duration, active robots, formation, end state), none lost"
py "
import json, sys
sim = json.load(open('$WORK/sim/metrics.json'))
mp = json.load(open('$WORK/mp/metrics.json'))
bad = []
for key in sorted(set(sim) | set(mp)):
    if key in ('timing', 'dds'): continue  # wall clock; the transport's own counters
    if sim.get(key) != mp.get(key): bad.append(f'{key}: sim {json.dumps(sim.get(key))[:200]} != nodes {json.dumps(mp.get(key))[:200]}')
if mp['samples'] != $samples: bad.append(f'samples {mp[\"samples\"]}, the duration implies $samples')
if mp['formation']['active_robots'] != $active_end: bad.append(f'active_robots {mp[\"formation\"][\"active_robots\"]}, the faults imply $active_end')
if mp.get('dds', {}).get('lost') != []: bad.append(f'dds.lost: {mp.get(\"dds\", {}).get(\"lost\")}')
print(f'  samples {mp[\"samples\"]}, active robots {mp[\"formation\"][\"active_robots\"]}, end state {mp.get(\"end_state\", {}).get(\"kind\")}, lost {mp.get(\"dds\", {}).get(\"lost\")}')
if bad: print('FAIL: ' + '; '.join(bad), file=sys.stderr); sys.exit(1)
" || fail "metrics.json invariants"
ok "identical invariants, nobody lost"
check "every robot and the planner exited 0"
for n in planner $(scenario_get "$scenario" "' '.join('robot_%d' % r.get('id', i + 1) for i, r in enumerate(s['robots']))"); do
  [ "$(exit_of "$WORK/mp" "$n")" = 0 ] || fail "$n: $(grep -oE "$n: [a-z]+ \(?[0-9]+" "$WORK/mp.out")"
done
ok "all exit 0"
