#!/usr/bin/env bash
# Planner killed mid-run (kill -9): the robots read the mission once, at
# start-up, and hold it; the run completes and its trajectory is still the
# single-process simulator's, byte for byte. Integrated scenario (the
# mission carries the centre law and the batch schedule), killed after the
# first batch has started.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$IT_SCENARIOS/integrated_alpha3_obstacle_short.yaml
out=$WORK/run
n=$(scenario_get "$scenario" "len(s['robots'])")
dt=$(scenario_get "$scenario" "s['sample_time_s']")
kill_time=$(scenario_get "$scenario" "s['schedule']['hold_s'] + s['schedule']['batch_s'] / 2")

run_sim "$scenario" "$WORK/sim"
start_run "$scenario" "$out"
wait_for_rows "$out" "$(py "print(1 + $n * round($kill_time / $dt))")" 120
pid=$(pid_of "$out" planner)
kill -9 "$pid"
log "killed the planner (pid $pid) with SIGKILL at about $kill_time s simulated"
wait_run
expect_complete "$out"

check "the planner was killed before the end (SIGKILL: exit 137), every robot exited 0"
[ "$(exit_of "$out" planner)" = 137 ] || fail "planner: exit $(exit_of "$out" planner) (killed after it had finished?)"
no_match "$out/logs/planner.log" "the world has finished" "the planner had already seen the end of the run"
for name in $(seq -f "robot_%g" 1 "$n"); do
  [ "$(exit_of "$out" "$name")" = 0 ] || fail "$name: exit $(exit_of "$out" "$name")"
done
ok "planner: exit 137; world and robots: exit 0"

check "robots held their mission: output == single-process output (byte for byte)"
for f in trajectory.csv events.csv; do
  same_file "$WORK/sim/$f" "$out/$f" "$f"
done
