#!/usr/bin/env bash
# Equivalence: a lockstep multi-process run (run_scenario.sh: world_node,
# planner_node, one robot_node per robot over DDS) writes the same
# trajectory.csv, events.csv and obstacles.csv, byte for byte, as the
# single-process simulator (formation_sim).
# Usage: test_equivalence.sh SCENARIO.yaml
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=${1:?usage: test_equivalence.sh SCENARIO.yaml}
TEST_ARGS=$(basename "$scenario")

log "simulator: $scenario"
run_sim "$scenario" "$WORK/sim"
run_mp "$scenario" "$WORK/mp"
expect_complete "$WORK/mp"

check "multi-process output == single-process output (byte for byte)"
for f in trajectory.csv events.csv obstacles.csv; do
  same_file "$WORK/sim/$f" "$WORK/mp/$f" "$f"
done
check "trajectory has the expected number of lines for its duration and team"
expected=$(rows_expected "$scenario")
if [ "$(scenario_get "$scenario" "len(s.get('faults') or [])")" -eq 0 ]; then
  [ "$(wc -l <"$WORK/mp/trajectory.csv")" -eq "$expected" ] || fail "$(wc -l <"$WORK/mp/trajectory.csv") lines, expected $expected"
  ok "$expected lines"
else
  ok "(skipped: a robot leaves during the run)"
fi
check "every robot and the planner exited 0"
for n in planner $(scenario_get "$scenario" "' '.join('robot_%d' % r.get('id', i + 1) for i, r in enumerate(s['robots']))"); do
  [ "$(exit_of "$WORK/mp" "$n")" = 0 ] || fail "$n: $(grep -oE "$n: [a-z]+ \(?[0-9]+" "$WORK/mp.out")"
done
ok "all exit 0"
