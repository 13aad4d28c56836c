#!/usr/bin/env bash
# World killed mid-run (kill -9): every robot notices the lost tick writer
# within a few leases and exits non-zero saying "world_node lost";
# run_scenario.sh exits non-zero; the run directory stays RUN_DIR.partial
# (never a RUN_DIR with status complete).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$IT_SCENARIOS/kill_robot_n5.yaml
out=$WORK/run
lease=0.5
n=$(scenario_get "$scenario" "len(s['robots'])")
dt=$(scenario_get "$scenario" "s['sample_time_s']")
# Bound on a robot's exit after the kill: the lease (detection), Cyclone's
# 1 s writer linger (its output writer still has the dead world's reader
# unacknowledged) and slack for a loaded machine.
bound=$(py "print(3 * $lease + 1 + 3)")

start_run "$scenario" "$out" --lease "$lease"
wait_for_rows "$out" "$(py "print(1 + $n * round(5 / $dt))")" 120
robot_pids=()
for i in $(seq 1 "$n"); do robot_pids+=("$(pid_of "$out" "robot_$i")"); done
pid=$(pid_of "$out" world)
kill -9 "$pid"
t_kill=$(date +%s.%N)
log "killed the world (pid $pid) with SIGKILL"

check "every robot process exits within $bound s of the kill"
while true; do
  left=0
  for p in "${robot_pids[@]}"; do kill -0 "$p" 2>/dev/null && left=$((left + 1)); done
  t=$(awk -v a="$t_kill" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  [ $left -eq 0 ] && break
  py "import sys; sys.exit(0 if $t < $bound else 1)" || fail "$left robots still running after $t s"
  sleep 0.05
done
ok "all $n robots gone $t s after the kill (lease $lease s)"
wait_run

check "run_scenario.sh exited non-zero"
[ "$RC" -ne 0 ] || fail "exit 0"
ok "exit $RC"

check "every robot exited non-zero with a 'world_node lost' message"
for i in $(seq 1 "$n"); do
  rc=$(exit_of "$out" "robot_$i")
  [ -n "$rc" ] && [ "$rc" -ne 0 ] || fail "robot_$i: exit '$rc'"
  grep -q "world_node lost" "$out.logs/robot_$i.log" || { cat "$out.logs/robot_$i.log" >&2; fail "robot_$i: no 'world_node lost' in its log"; }
done
ok "$(grep -h "world_node lost" "$out.logs/robot_1.log" | sed 's/^.*\] //') (robot_1; exit $(exit_of "$out" robot_1))"

check "the run directory is left as RUN_DIR.partial, no RUN_DIR"
[ -d "$out.partial" ] || fail "no $out.partial"
[ ! -e "$out" ] || fail "$out exists (status $(status_of "$out"))"
ok "$(basename "$out").partial left, $(basename "$out") absent"

check "no process of the run remains"
stray=$(live_node_pids "$out")
[ -z "$stray" ] || fail "still running: $stray"
ok "none"
