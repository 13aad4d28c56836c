#!/usr/bin/env bash
# The planner killed and restarted (docs/faults.md, "Planner loss"): in a
# lockstep integrated run (the mission carries the centre law and the batch
# schedule) the planner is killed with SIGKILL at KILL_TIME_S simulated
# seconds (default 8 s, before the first batch starts at 20 s: the robots
# then run every batch on the mission they hold), and a new planner_node is
# started on the same domain
# (run_scenario.sh --only planner). The robots hold the mission they read at
# start-up; the new planner publishes the same mission again (TRANSIENT_LOCAL:
# formation_spy, joining late, receives it from the new planner), stays
# until the world has finished and exits 0; the run completes and its
# trajectory is formation_sim's, byte for byte. The mission the new planner
# publishes equals the one the first planner published (both read with
# formation_spy echo).
# Usage: test_restart_planner.sh [KILL_TIME_S]
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
kill_time=${1:-8}
TEST_ARGS="at ${kill_time} s"
scenario=$IT_SCENARIOS/integrated_alpha3_obstacle_short.yaml
out=$WORK/run
again=$WORK/planner2
n=$(scenario_get "$scenario" "len(s['robots'])")
dt=$(scenario_get "$scenario" "s['sample_time_s']")

run_sim "$scenario" "$WORK/sim"
# --pace 3: still lockstep (the same output), but slow enough (30 s simulated
# in >= 10 s) that the first mission can be read before the kill.
start_run "$scenario" "$out" --pace 3
domain=$(domain_of "$out" 30)
check "the first planner's mission (formation_spy echo, before the kill)"
"$SPY" echo formation/mission --count 1 --timeout 10 --domain "$domain" >"$WORK/mission1.jsonl" 2>"$WORK/spy1.err" ||
  { cat "$WORK/spy1.err" >&2; fail "no mission from the first planner on domain $domain"; }
ok "$(wc -c <"$WORK/mission1.jsonl") bytes of JSON"
wait_for_rows "$out" "$(py "print(1 + $n * round($kill_time / $dt))")" 60
pid=$(pid_of "$out" planner)
kill -9 "$pid"
log "killed the planner (pid $pid) with SIGKILL at about $kill_time s simulated"
kill -0 "$BG_PID" 2>/dev/null || fail "the run ended before the planner could be restarted"
RUN_DIRS+=("$again")
# RESTART_SCENARIO: start the new planner on another scenario (to see the
# mission comparison fail).
"$RUN_SCENARIO" "${RESTART_SCENARIO:-$scenario}" --only planner --domain "$domain" --out "$again" --no-plots >"$again.out" 2>&1 &
again_pid=$!
stop_again() { stop_launcher "$again_pid"; }
EXTRA_CLEANUP+=(stop_again)
log "restarted the planner on domain $domain (pid $again_pid)"

check "the new planner publishes the same mission: formation_spy, joining now, receives it, equal to the first planner's"
if "$SPY" echo formation/mission --count 1 --timeout 10 --domain "$domain" >"$WORK/mission.jsonl" 2>"$WORK/spy.err"; then
  running=$(kill -0 "$BG_PID" 2>/dev/null && echo "during the run" || echo "after the run had ended")
  py "
import json, sys
first = json.loads(open('$WORK/mission1.jsonl').readline())
again = json.loads(open('$WORK/mission.jsonl').readline())
for m in (first, again): m.pop('source_timestamp_ns', None)
if first != again:
    diff = sorted(k for k in set(first) | set(again) if first.get(k) != again.get(k))
    print(f'FAIL: the new mission differs from the first planner\'s in {diff}', file=sys.stderr); sys.exit(1)
print(f'  the same mission ({len(first)} fields) as the first planner\'s')
" || fail "not the first planner's mission: $(head -c 400 "$WORK/mission.jsonl")"
  grep -q "mission published" "$again.logs/planner.log" || fail "the new planner did not log 'mission published'"
  ok "one mission sample ($(wc -c <"$WORK/mission.jsonl") bytes of JSON), received $running"
else
  cat "$WORK/spy.err" >&2
  fail "formation_spy echo formation/mission: no mission on domain $domain"
fi

wait_run
expect_complete "$out"
check "the new planner stays until the world has finished, then exits 0"
took=$(wait_gone "$again_pid" 10 "run_scenario.sh --only planner")
again_rc=0
wait "$again_pid" || again_rc=$?
[ "$again_rc" -eq 0 ] || { cat "$again.out" "$again.logs/planner.log" >&2; fail "new planner: exit $again_rc"; }
grep -q "the world has finished" "$again.logs/planner.log" || fail "the new planner did not see the end of the run"
ok "$(grep -h "the world has finished" "$again.logs/planner.log" | sed 's/^.*\] //')"

check "the killed planner exit 137 (before the end); every robot exit 0"
expect_exits "$out" 137 planner
no_match "$out/logs/planner.log" "the world has finished" "the first planner had seen the end of the run"
expect_exits "$out" 0 $(seq -f "robot_%g" 1 "$n")
ok "as expected"
check "the robots held their mission: output == formation_sim's (byte for byte)"
for f in trajectory.csv events.csv; do same_file "$WORK/sim/$f" "$out/$f" "$f"; done
no_stray "$out" "$again"
