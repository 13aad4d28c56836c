#!/usr/bin/env bash
# formation_spy against a real-time run (run_scenario.sh --realtime, 4 robots,
# 4 s of simulated = wall time): wait-for 4 (both modes), echo of
# robot_output and of world_tick (rate-limited) while it runs, and the run
# completes with every robot.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$SCENARIOS/fixed_centre_alpha3.yaml
take_domain domain
log "domain $domain"

bg "$WORK/run.out" "$RUN_SCENARIO" "$scenario" --realtime --out "$WORK/run" --no-plots --domain "$domain"
run_pid=$BG

check "wait-for 4 --by writers, then wait-for 4 (ready)"
"$SPY" wait-for 4 --by writers --domain "$domain" --timeout 30 -q >"$WORK/wait_w.out" || fail "wait-for --by writers exited $?"
"$SPY" wait-for 4 --domain "$domain" --timeout 30 -q >"$WORK/wait.out" || fail "wait-for exited $?"
log "$(head -1 "$WORK/wait.out")"
ok "4 robots"

check "echo formation/robot_output --robot 2 --count 5 and world_tick --rate 5 --count 3, during the run"
t0=$(date +%s.%N)
"$SPY" echo formation/robot_output --robot 2 --count 5 --domain "$domain" >"$WORK/echo_out.jsonl" || fail "echo exited $?"
"$SPY" echo formation/world_tick --rate 5 --count 3 --domain "$domain" >"$WORK/echo_tick.jsonl" || fail "echo exited $?"
elapsed=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
py "
import json
out = [json.loads(l) for l in open('$WORK/echo_out.jsonl')]
assert len(out) == 5 and all(o['robot_id'] == 2 for o in out), out
ticks = [json.loads(l) for l in open('$WORK/echo_tick.jsonl')]
assert len(ticks) == 3, ticks
steps = [t['step'] for t in ticks]
# 5 Hz of a 100 Hz tick: at least ~20 steps apart (allow jitter)
assert all(b - a >= 15 for a, b in zip(steps, steps[1:])), steps
print('  robot 2 steps', [o['step'] for o in out], '; tick steps', steps)
" || fail "echo lines"
ok "5 outputs of robot 2; 3 ticks at most 5 per second (both echoes took $elapsed s)"

check "the real-time run completes: no robot lost"
wait_pid "$run_pid" 60
expect_rc 0 "$RC" "run_scenario.sh --realtime"
run_complete "$WORK/run"
py "
import json
d = json.load(open('$WORK/run/metrics.json'))['dds']
assert d['clock'] == 'realtime' and not d['lost'], d
late = sum(r['late_samples'] for r in d['robots'])
# Not checked: late samples follow the machine's load (2 cores shared with
# other tests: measured 10-274 of 1600 without a spy and 117-352 with one at a
# load average of 10, 0 with and without on a quiet machine). A stalled world
# would fail the run or lose robots.
print(f'  late samples {late} of 1600 (reported, not checked)')
" || fail "dds metrics: $(cat "$WORK/run/metrics.json")"
ok "complete"
