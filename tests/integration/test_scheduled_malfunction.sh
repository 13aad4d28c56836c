#!/usr/bin/env bash
# Scheduled malfunction (paper Fig. 3): in fig3_swarm_alpha1 robot 4 leaves
# at 7.5 s. The world records it, robot 4's process leaves cleanly, and the
# other three re-form a triangle of the radius the model predicts for three
# (r* from metrics.json) while swarming.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$SCENARIOS/fig3_swarm_alpha1.yaml
out=$WORK/run
t_leave=$(scenario_get "$scenario" "s['faults'][0]['time_s']")
leaver=$(scenario_get "$scenario" "s['faults'][0]['robot_id']")
n_left=$(($(scenario_get "$scenario" "len(s['robots'])") - 1))

run_mp "$scenario" "$out"
expect_complete "$out"

check "events.csv: robot_left for robot $leaver, detail scheduled, at $t_leave s (and no other departure)"
grep -qxF "$t_leave,$leaver,robot_left,scheduled" "$out/events.csv" || { cat "$out/events.csv" >&2; fail "no such event"; }
[ "$(grep -c ',robot_left,' "$out/events.csv")" -eq 1 ] || fail "more than one robot_left event"
ok "$(grep ',robot_left,' "$out/events.csv")"

check "robot_$leaver's log says it left, and it exited 0"
grep -q "leaving the formation" "$out/logs/robot_$leaver.log" || { cat "$out/logs/robot_$leaver.log" >&2; fail "no 'leaving the formation' in robot_$leaver.log"; }
[ "$(exit_of "$out" "robot_$leaver")" = 0 ] || fail "robot_$leaver: exit $(exit_of "$out" "robot_$leaver")"
ok "$(grep -h "leaving the formation" "$out/logs/robot_$leaver.log" | sed 's/^.*\] //'); exit 0"

check "no trajectory rows of robot $leaver after $t_leave s"
no_rows_after "$out" "$leaver" "$t_leave"

# A swarming formation is not a rigid polygon (the centre is accelerated):
# the tolerances are the framework's own definition of "in formation"
# (docs/run_directory.md, converged_since_s): within 5 % of r* and 10
# degrees of the ideal gaps.
check "the $n_left robots left end in formation: radii within 5 % of r*, gaps within 10 deg of $((360 / n_left)) deg"
check_formation "$out" "$n_left" 0.05 10
converged=$(json_get "$out/metrics.json" "d['formation']['converged_since_s']")
py "import sys; sys.exit(0 if $converged > $t_leave else 1)" || fail "converged since $converged s, not after the departure at $t_leave s"
ok "re-formed after the departure: in formation since $converged s (departure at $t_leave s)"
