#!/usr/bin/env bash
# Clean shutdown: SIGINT to run_scenario.sh mid-run stops every process it
# started within a couple of seconds (checked by the pids of its pids file),
# and it exits non-zero; the run is never left complete.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$IT_SCENARIOS/kill_robot_n5.yaml
out=$WORK/run
n=$(scenario_get "$scenario" "len(s['robots'])")
dt=$(scenario_get "$scenario" "s['sample_time_s']")
# run_scenario.sh sends SIGTERM, gives the processes 1 s, then SIGKILL:
# 2 s plus slack for a loaded machine.
bound=5

start_run "$scenario" "$out"
wait_for_rows "$out" "$(py "print(1 + $n * round(5 / $dt))")" 120
pids=$(awk '{ print $2 }' "$out.logs/pids")
[ "$(echo "$pids" | wc -w)" -eq $((n + 2)) ] || fail "pids file lists $(echo "$pids" | wc -w) processes, expected $((n + 2))"
kill -INT "$BG_PID"
t_int=$(date +%s.%N)
log "sent SIGINT to run_scenario.sh ($BG_PID); its processes: $(echo $pids)"

check "run_scenario.sh and all its processes are gone within $bound s"
while kill -0 "$BG_PID" 2>/dev/null || [ -n "$(live_node_pids "$out")" ]; do
  t=$(awk -v a="$t_int" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  py "import sys; sys.exit(0 if $t < $bound else 1)" || fail "still running after $t s: run_scenario.sh $(kill -0 "$BG_PID" 2>/dev/null && echo alive || echo gone), nodes: $(live_node_pids "$out" | tr '\n' ' ')"
  sleep 0.05
done
t=$(awk -v a="$t_int" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
ok "all gone after $t s"
for p in $pids; do
  if kill -0 "$p" 2>/dev/null && tr '\0' ' ' <"/proc/$p/cmdline" | grep -qE '(world|robot|planner)_node'; then fail "pid $p still runs"; fi
done
ok "none of the pids $(echo $pids) is a running node"
wait_run

check "run_scenario.sh exited non-zero"
[ "$RC" -ne 0 ] || fail "exit 0"
ok "exit $RC"

check "the run is not complete (status failed, or no run directory)"
status=$(status_of "$out")
[ "$status" != complete ] || fail "status complete"
ok "run directory: $status$([ "$status" = failed ] && echo " ($(json_get "$out/status.json" "d.get('reason')"))")"
