#!/usr/bin/env bash
# run_scenario.sh never waits without a bound at the end of a run:
#   robot:   a robot frozen (SIGSTOP) mid-run and never continued. The world
#            drops it after the lease and completes; run_scenario.sh then
#            gives it the grace period (3 leases + 1 s), SIGTERM + SIGCONT
#            (2 s later SIGKILL), says so, and exits 0 (the run is complete).
#   world:   the world frozen mid-run and never continued: the robots and the
#            planner leave within about a lease; once nobody else is left
#            and the world has been stopped for the grace period,
#            run_scenario.sh stops it and exits 124, naming it.
#   timeout: --timeout 3 on a run paced at real time that needs longer:
#            stopped after 3 s, exit 124, every process gone.
# Each case checks how long run_scenario.sh took and that no process of the
# run is left.
# Usage: test_bounded_end.sh robot|world|timeout
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
mode=${1:?usage: test_bounded_end.sh robot|world|timeout}
TEST_ARGS=$mode
scenario=$SCENARIOS/fig3_swarm_alpha1.yaml
out=$WORK/run
lease=0.5
grace=$(py "print(3 * $lease + 1)")
n=$(scenario_get "$scenario" "len(s['robots'])")
dt=$(scenario_get "$scenario" "s['sample_time_s']")
secs_since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }'; }

# wait_bounded LIMIT_S WHAT: waits for the background run_scenario.sh for at
# most LIMIT_S seconds (fails if it is still waiting); sets RC.
wait_bounded() {
  local limit=$1 what=$2 t0
  t0=$(date +%s.%N)
  while kill -0 "$BG_PID" 2>/dev/null && [ "$(sed -e 's/^.*) //' "/proc/$BG_PID/stat" 2>/dev/null | cut -d' ' -f1)" != Z ]; do
    py "import sys; sys.exit(0 if $(secs_since "$t0") < $limit else 1)" ||
      fail "run_scenario.sh still waiting $limit s after $what"
    sleep 0.05
  done
  wait_run
  log "run_scenario.sh returned $(secs_since "$t0") s after $what"
}

no_process_left() {
  check "no process of the run remains"
  local stray
  stray=$(live_node_pids "$out")
  [ -z "$stray" ] || fail "still running: $stray"
  ok "none"
}

case "$mode" in
  robot)
    start_run "$scenario" "$out" --lease "$lease"
    wait_for_rows "$out" "$(py "print(1 + $n * round(1 / $dt))")" 60
    pid=$(pid_of "$out" robot_3)
    kill -STOP "$pid"
    log "stopped robot_3 (pid $pid) for good"
    # The world drops it after the lease and runs to the end; bound: the
    # rest of the run (a few seconds in lockstep), the grace, 2 s to SIGKILL
    # and slack for a loaded machine.
    wait_bounded 60 "the freeze"
    expect_complete "$out"
    check "the world completed first, then robot_3 was stopped by the script within grace + 2 s"
    committed=$(stat -c %Y "$out/status.json")
    ended=$(date +%s)
    [ $((ended - committed)) -le $(py "print(int($grace + 2 + 6))") ] ||
      fail "run_scenario.sh returned $((ended - committed)) s after the world committed the run"
    grep -q "robot_3 (pid $pid) stopped (SIGSTOP), still running $grace s after the world ended: SIGTERM" "$out.out" ||
      { cat "$out.out" >&2; fail "run_scenario.sh did not say that robot_3 was stopped and had to be terminated"; }
    grep -q "robot_3: stopped" "$out.out" || fail "summary: $(grep 'world:' "$out.out")"
    ok "$(grep "robot_3 (pid" "$out.out" | sed 's/^run_scenario: //')"
    check "the other robots and the planner exited 0 by themselves"
    for name in planner robot_1 robot_2 robot_4; do
      [ "$(exit_of "$out" "$name")" = 0 ] || fail "$name: exit '$(exit_of "$out" "$name")'"
    done
    ok "planner, robot_1, robot_2, robot_4: exit 0"
    ;;
  world)
    start_run "$scenario" "$out" --lease "$lease"
    wait_for_rows "$out" "$(py "print(1 + $n * round(1 / $dt))")" 60
    pid=$(pid_of "$out" world)
    kill -STOP "$pid"
    log "stopped the world (pid $pid) for good"
    # Bound: the robots' and the planner's own exit (lease, Cyclone's writer
    # linger), the grace the world stays stopped alone, 2 s to SIGKILL, slack.
    wait_bounded "$(py "print(int(3 * $lease + 1 + $grace + 2 + 8))")" "the world's freeze"
    check "run_scenario.sh exits 124 and names the stopped world"
    [ "$RC" -eq 124 ] || { cat "$out.out" >&2; fail "exit $RC"; }
    grep -q "the world is stopped (SIGSTOP) and every other process has ended" "$out.out" ||
      { cat "$out.out" >&2; fail "no message about the stopped world"; }
    grep -q "world (pid $pid) stopped (SIGSTOP), still running when the run was stopped: SIGTERM" "$out.out" ||
      { cat "$out.out" >&2; fail "the world's end is not reported"; }
    ok "exit 124: $(grep "world (pid" "$out.out" | sed 's/^run_scenario: //')"
    check "the run is not complete"
    [ "$(status_of "$out")" != complete ] || fail "status complete"
    ok "status: $(status_of "$out"), $( [ -d "$out.partial" ] && echo "$out.partial left" || echo "no partial")"
    ;;
  timeout)
    t0=$(date +%s.%N)
    start_run "$IT_SCENARIOS/kill_robot_n5.yaml" "$out" --lease "$lease" --pace 1 --timeout 3
    wait_bounded 20 "the start"
    took=$(secs_since "$t0")
    check "stopped at the timeout: exit 124 after 3 s (the paced run needs 120 s)"
    [ "$RC" -eq 124 ] || { cat "$out.out" >&2; fail "exit $RC"; }
    py "import sys; sys.exit(0 if 3 <= $took < 15 else 1)" || fail "took $took s"
    grep -q "has not finished within --timeout 3 s" "$out.out" || { cat "$out.out" >&2; fail "no timeout message"; }
    ok "exit 124 after $took s: $(grep -c 'still running when the run was stopped' "$out.out") processes stopped"
    check "--timeout must be a positive whole number"
    for bad in 0 -1 1.5 x; do
      rc=0; "$RUN_SCENARIO" "$scenario" --out "$WORK/bad" --timeout "$bad" >"$WORK/bad.out" 2>&1 || rc=$?
      [ $rc -eq 2 ] && grep -q "timeout needs a positive whole number" "$WORK/bad.out" || fail "--timeout $bad: exit $rc: $(cat "$WORK/bad.out")"
    done
    ok "0, -1, 1.5, x refused (exit 2)"
    ;;
  *) fail "mode must be robot, world or timeout" ;;
esac
no_process_left
