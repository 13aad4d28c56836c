#!/usr/bin/env bash
# Run control through the bridge (docs/viewer.md#run-control), checked with
# Foxglove's own client library (control_check.js): a lockstep run of fig4
# cut to 20 s, --pace 2, --lease 0.5, watched by `formation_spy serve
# --bind 0.0.0.0`:
#   - paused: the sim time stands still for 12 s of wall time, longer than
#     the robots' and the world's silence time-outs (20 leases = 10 s): no
#     process declares another lost;
#   - run.step 1 and 3: exactly one and three samples (dt = 0.01 s);
#   - a control from the same host through its non-loopback address (the
#     server sees that address as the client's) is refused with an error
#     status and changes nothing (skipped, and said so, when the host has no
#     non-loopback IPv4 address; the policy has its own unit test,
#     view.scene's RunControl tests);
#   - run.pace 0.5 and resume: no faster than 0.6 sim s per wall s (it ran
#     at more than 1 at its own pace 2 before the pause), then run.pace 0;
#   - the run, paused, stepped and resumed, has formation_sim's
#     trajectory.csv and events.csv byte for byte.
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
"$HERE/install_js.sh" || fail "npm packages of the view tests (tests/view/install_js.sh)"
take_domain domain
port=$(py "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
short=$WORK/fig4_20s.yaml
sed 's/^duration_s: .*/duration_s: 20.0/' "$SCENARIOS/fig4_obstacle_alpha1.yaml" >"$short"
grep -q '^duration_s: 20.0$' "$short" || fail "cannot shorten the scenario"

"$SIM" "$short" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 || fail "formation_sim failed"

bg "$WORK/serve.log" "$SPY" serve --domain "$domain" --port "$port" --bind 0.0.0.0 --scenario "$short"
serve_pid=$BG
for _ in $(seq 1 100); do grep -q "open http://" "$WORK/serve.log" && break; sleep 0.1; done
grep -q "open http://127.0.0.1:$port/" "$WORK/serve.log" || fail "serve did not start: $(cat "$WORK/serve.log")"
bg "$WORK/run.out" "$RUN_SCENARIO" "$short" --out "$WORK/run" --no-plots --domain "$domain" \
  --pace 2 --lease 0.5
run_pid=$BG

remote=""
addr=$(ip -4 -o addr show scope global 2>/dev/null | awk '{ sub(/\/.*/, "", $4); print $4; exit }')
if [ -n "$addr" ]; then
  remote=ws://$addr:$port/
  log "non-loopback address of this host: $addr"
else
  log "no non-loopback IPv4 address: the refusal of a remote client is not checked here"
fi

check "pause, hold 12 s, step 1, step 3, a refused remote resume, pace 0.5 and resume"
node "$HERE/control_check.js" "ws://127.0.0.1:$port/" 0.01 12 $remote || fail "control checks"
ok "held, stepped by exactly 1 and 3 samples, remote control refused, resumed at the new pace"

check "the run, paused and resumed through the bridge, is unchanged"
wait_pid "$run_pid" 90
expect_rc 0 "$RC" "run_scenario"
run_complete "$WORK/run"
same_file "$WORK/sim/trajectory.csv" "$WORK/run/trajectory.csv" "trajectory.csv"
same_file "$WORK/sim/events.csv" "$WORK/run/events.csv" "events.csv"
kill -INT "$serve_pid"
wait_pid "$serve_pid" 10
expect_rc 0 "$RC" "serve after SIGINT"
ok "done"
