#!/usr/bin/env bash
# Restart of a robot mid-run (docs/faults.md, "Restart"): robot_3 of a
# lockstep run of five (lease 0.5 s) is killed with SIGKILL at about T
# simulated seconds and a new robot_node --id 3 is started on the same
# domain (run_scenario.sh --only robot_3, its own logs) either at once
# (WHEN=now: before the world has noticed the kill) or after the world has
# dropped the robot (WHEN=after). The world detects the kill within the
# lease; the others keep stepping and re-form the 4-gon; the new robot is
# refused (the world never re-admits a dropped robot: its first tick marks
# it inactive), logs it and exits 0; no process hangs.
# Usage: test_restart_robot.sh now|after T_S
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
when=${1:?usage: test_restart_robot.sh now|after T_S}
kill_time=${2:?usage: test_restart_robot.sh now|after T_S}
[[ $when == now || $when == after ]] || fail "WHEN must be now or after (got '$when')"
TEST_ARGS="$when, at ${kill_time} s"
scenario=$IT_SCENARIOS/kill_robot_n5.yaml
out=$WORK/run
again=$WORK/restarted
lease=0.5
victim=3
n=$(scenario_get "$scenario" "len(s['robots'])")
others=()
for i in $(seq 1 "$n"); do [ "$i" -ne $victim ] && others+=("robot_$i"); done

start_run "$scenario" "$out" --lease "$lease"
domain=$(domain_of "$out" 30)
wait_for_rows "$out" "$(rows_at "$scenario" "$kill_time")" 60
pid=$(pid_of "$out" "robot_$victim")
kill -9 "$pid"
log "killed robot_$victim (pid $pid) with SIGKILL"
if [ "$when" = after ]; then
  waited=$(wait_for_log "$out.logs/world.log" "robot $victim lost at sample" 10)
  log "the world dropped robot_$victim $waited s after the kill"
fi
kill -0 "$BG_PID" 2>/dev/null || fail "the run ended before robot_$victim could be restarted"
RUN_DIRS+=("$again")
"$RUN_SCENARIO" "$scenario" --only "robot_$victim" --domain "$domain" --lease "$lease" --out "$again" --no-plots \
  >"$again.out" 2>&1 &
again_pid=$!
stop_again() { stop_launcher "$again_pid"; }
EXTRA_CLEANUP+=(stop_again)
log "restarted robot_$victim on domain $domain (run_scenario.sh --only robot_$victim, pid $again_pid)"

check "the restarted robot's run_scenario.sh ends by itself within 15 s"
took=$(wait_gone "$again_pid" 15 "run_scenario.sh --only robot_$victim")
again_rc=0
wait "$again_pid" || again_rc=$?
ok "ended $took s after the restart, exit $again_rc"
wait_run
expect_complete "$out"

check "the restarted robot was refused: exit 0 after 'inactive in tick ...: leaving the formation'"
[ "$again_rc" -eq 0 ] || { cat "$again.out" "$again"*/robot_$victim.log >&2; fail "run_scenario.sh --only robot_$victim exited $again_rc"; }
[ "$(exit_of "$again" "robot_$victim")" = 0 ] || fail "restarted robot_$victim: $(grep "robot_$victim:" "$again.out")"
line=$(grep -hE "inactive in tick [0-9]+: leaving the formation" "$again.logs/robot_$victim.log" || true)
[ -n "$line" ] || { cat "$again.logs/robot_$victim.log" >&2; fail "restarted robot_$victim: no 'inactive in tick' line"; }
ok "${line#*] }"
check "the killed robot_$victim exit 137; world, planner and the others exit 0"
expect_exits "$out" 137 "robot_$victim"
expect_exits "$out" 0 planner "${others[@]}"
ok "as expected"
expect_lost "$out" "$victim" "$lease"
check "no trajectory rows of robot $victim after it left at $T_LEFT s (the new process added none)"
no_rows_after "$out" "$victim" "$T_LEFT"
check "the $((n - 1)) robots left end as a regular $((n - 1))-gon: radii within 1 % of r*, gaps within 1 deg"
check_formation "$out" $((n - 1)) 0.01 1
no_stray "$out" "$again"
