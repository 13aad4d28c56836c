#!/usr/bin/env bash
# SIGKILL of a robot mid-run: robot_3's process is killed (kill -9) at about
# KILL_TIME_S simulated seconds of a lockstep navigation run with a 0.5 s
# liveliness lease. The world notices the lost writer within a few leases,
# records the departure, and the run completes with the other robots, which
# re-form the regular polygon of the radius predicted for one robot fewer.
# EXCHANGE (direct, the default, or relay) is run_scenario.sh --exchange.
# Usage: test_kill_robot.sh KILL_TIME_S [EXCHANGE]
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
kill_time=${1:?usage: test_kill_robot.sh KILL_TIME_S [direct|relay]}
exchange=${2:-direct}
TEST_ARGS="at ${kill_time} s ($exchange)"
# kill_robot_n5 cut to 40 s: nothing acts on the run after the kill, and the
# four robots left re-form within about 1.3 s, far inside the 25 s or more
# left (at least half the run, checked below); the 120 s of the full
# scenario only made the run longer.
scenario=$(cut_scenario "$IT_SCENARIOS/kill_robot_n5.yaml" 40.0)
out=$WORK/run
lease=0.5
victim=3
n=$(scenario_get "$scenario" "len(s['robots'])")
dt=$(scenario_get "$scenario" "s['sample_time_s']")
duration=$(scenario_get "$scenario" "s['duration_s']")
py "import sys; sys.exit(0 if $kill_time < $duration / 2 else 1)" || fail "kill time $kill_time s: leave the second half of the $duration s run to re-form"

start_run "$scenario" "$out" --lease "$lease" --exchange "$exchange"
wait_for_rows "$out" "$(py "print(1 + $n * (round($kill_time / $dt) + 1))")" 120
pid=$(pid_of "$out" "robot_$victim")
kill -9 "$pid"
log "killed robot_$victim (pid $pid) with SIGKILL"
wait_run
expect_complete "$out"
[ "$(json_get "$out/metrics.json" "d['dds']['exchange']")" = "$exchange" ] ||
  fail "metrics.json dds.exchange is not $exchange"

check "robot_$victim was killed mid-run (SIGKILL: exit 137), every other process exited 0"
[ "$(exit_of "$out" "robot_$victim")" = 137 ] || fail "robot_$victim: exit $(exit_of "$out" "robot_$victim") (killed after it had finished?)"
for name in planner $(seq -f "robot_%g" 1 "$n"); do
  [ "$name" = "robot_$victim" ] && continue
  [ "$(exit_of "$out" "$name")" = 0 ] || fail "$name: exit $(exit_of "$out" "$name")"
done
ok "robot_$victim: exit 137; world, planner and the other robots: exit 0"

check "events.csv: robot_left for robot $victim with a liveliness detail (the only departure)"
event=$(grep ",$victim,robot_left," "$out/events.csv" || true)
[ -n "$event" ] || { cat "$out/events.csv" >&2; fail "no robot_left event for robot $victim"; }
[[ $event == *",robot_left,liveliness"* ]] || fail "detail is not liveliness: $event"
[ "$(grep -c ',robot_left,' "$out/events.csv")" -eq 1 ] || fail "more than one robot_left event: $(grep ',robot_left,' "$out/events.csv")"
t_left=${event%%,*}
ok "$event"

check "metrics.json dds.lost: robot $victim, detection latency below 3 leases ($(py "print(3 * $lease)") s)"
latency=$(json_get "$out/metrics.json" "[l['detection_latency_s'] for l in d['dds']['lost'] if l['robot_id'] == $victim][0]")
py "import sys; sys.exit(0 if 0 <= $latency < 3 * $lease else 1)" || fail "detection latency $latency s"
[ "$(json_get "$out/metrics.json" "len(d['dds']['lost'])")" -eq 1 ] || fail "more than one robot lost: $(json_get "$out/metrics.json" "d['dds']['lost']")"
ok "detected $latency s after its last output (lease $lease s)"

check "no trajectory rows of robot $victim after it left at $t_left s"
no_rows_after "$out" "$victim" "$t_left"

# A fixed centre: the equilibrium is the exact regular polygon, reached
# within about 1.3 s (Fig. 2); at least half the run is left after the kill,
# so the residual error is far below these bounds.
check "the $((n - 1)) robots left end as a regular $((n - 1))-gon: radii within 1 % of r*, gaps within 1 deg"
check_formation "$out" $((n - 1)) 0.01 1
converged=$(json_get "$out/metrics.json" "d['formation']['converged_since_s']")
py "import sys; sys.exit(0 if $converged >= $t_left else 1)" || fail "in formation since $converged s, before robot $victim left at $t_left s?"
ok "re-formed: in formation since $converged s (robot $victim left at $t_left s)"
