#!/usr/bin/env bash
# formation_spy serve against a real lockstep run (fig4, 4 robots, --pace 2),
# checked by an independent Foxglove WebSocket client (foxglove_client.py,
# python3-websockets):
#   - handshake with subprotocol foxglove.websocket.v1 (none: HTTP 400),
#     serverInfo with the time capability, one advertised channel per project
#     topic and per derived channel, each with a JSON Schema;
#   - subscribe: obstacles and mission (transient local) at once; frames
#     stamped with the sample's sim time; time frames non-decreasing;
#   - robot_output (robot 2) and world_tick frames decode to exactly the
#     samples `formation_spy echo` prints for the same steps of the same run;
#   - view/state poses = the ticks' poses; r* = the force-balance radius;
#   - unsubscribe stops a channel;
#   - malformed / oversized client messages: error status, no crash; a frame
#     over the hard limit closes that connection only (1009 when decided on
#     the header alone), while a second connection held open all along
#     keeps receiving ticks;
#   - 50 clients connecting, half never reading: the 25 that never read are
#     dropped (seen by them, and the server's count is exactly 25), the 25
#     that read keep receiving; the server's VmRSS stays under a bound of a
#     few MB derived from its queue limit;
#   - the page and its files over HTTP on the same port; the run's output
#     equals formation_sim's (the bridge never disturbs the run);
#   - after the run, and after a replay of its recording into another
#     domain, a late client gets the last state at once: world gone, last
#     step, every robot active (a normal end marks nobody lost).
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
CLIENT=$(dirname "${BASH_SOURCE[0]}")/foxglove_client.py
take_domain domain
port=$(py "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
url=ws://127.0.0.1:$port/
queue_kib=256
stall_s=2

"$SIM" "$SCENARIOS/fig4_obstacle_alpha1.yaml" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 ||
  fail "formation_sim failed"

bg "$WORK/record.log" "$SPY" record "$WORK/rec" --domain "$domain" --until-done -q
record_pid=$BG
bg "$WORK/serve.log" "$SPY" serve --domain "$domain" --port "$port" --client-queue-kib "$queue_kib" \
  --stall-timeout "$stall_s"
serve_pid=$BG
bg "$WORK/run.out" "$RUN_SCENARIO" "$SCENARIOS/fig4_obstacle_alpha1.yaml" --out "$WORK/run" \
  --no-plots --domain "$domain" --pace 2
run_pid=$BG
for _ in $(seq 1 100); do grep -q "open http://" "$WORK/serve.log" && break; sleep 0.1; done
grep -q "open http://127.0.0.1:$port/" "$WORK/serve.log" || fail "serve did not start: $(cat "$WORK/serve.log")"
"$SPY" wait-for 4 --domain "$domain" --timeout 40 -q || fail "the run did not start: $(cat "$WORK/run.out")"
log "run and bridge up on domain $domain, port $port"

check "the page over HTTP on the same port"
py "
import sys, urllib.request, urllib.error
base = 'http://127.0.0.1:$port'
for path, f in (('/', 'index.html'), ('/index.html', 'index.html'), ('/viewer.js', 'viewer.js'),
                ('/viewer.css', 'viewer.css'), ('/plots.js', 'plots.js')):
    body = urllib.request.urlopen(base + path, timeout=5).read()
    assert body == open('$SRC/tools/viewer/' + f, 'rb').read(), path + ' differs from ' + f
try:
    urllib.request.urlopen(base + '/nothing', timeout=5)
    sys.exit('GET /nothing did not fail')
except urllib.error.HTTPError as e:
    assert e.code == 404, e.code
" || fail "HTTP checks"
ok "/, index.html, viewer.js, viewer.css, plots.js byte for byte as in tools/viewer; 404 otherwise"

# The echoes start once the client has subscribed (it creates 'subscribed').
mkdir -p "$WORK/echo"
(
  for _ in $(seq 1 200); do [ -f "$WORK/echo/subscribed" ] && break; sleep 0.05; done
  "$SPY" echo formation/robot_output --robot 2 --count 200 --domain "$domain" >"$WORK/echo/robot_output_2.jsonl" &
  "$SPY" echo formation/world_tick --count 200 --domain "$domain" >"$WORK/echo/world_tick.jsonl" &
  wait
  touch "$WORK/echo/echo_done"
) &
BG_PIDS+=($!)
/usr/bin/python3 "$CLIENT" protocol "$url" "$WORK/echo" || fail "protocol checks"
/usr/bin/python3 "$CLIENT" hostile "$url" || fail "hostile-input checks"
kill -0 "$serve_pid" || fail "the server died"
/usr/bin/python3 "$CLIENT" crowd "$url" "$serve_pid" "$queue_kib" "$stall_s" || fail "crowd checks"
kill -0 "$serve_pid" || fail "the server died"

check "the run, watched all along, is unchanged"
wait_pid "$run_pid" 60
expect_rc 0 "$RC" "run_scenario"
same_file "$WORK/sim/trajectory.csv" "$WORK/run/trajectory.csv" "trajectory.csv"
/usr/bin/python3 "$CLIENT" final "$url" 4 5999 || fail "state after the run"
kill -INT "$serve_pid"
wait_pid "$serve_pid" 10
expect_rc 0 "$RC" "serve after SIGINT"
grep "stopped (signal)" "$WORK/serve.log" || fail "no summary: $(cat "$WORK/serve.log")"
# The crowd's 25 clients that never read, and no other: the ones that read,
# the hostile and the protocol clients are never dropped for a full queue.
grep -qE " refused, 25 dropped for a full queue\)" "$WORK/serve.log" ||
  fail "the server did not drop exactly the crowd's 25 stalled clients: $(grep 'stopped (signal)' "$WORK/serve.log")"
ok "the server dropped exactly the 25 clients that never read"

check "a replayed recording of the run (--rate 0), watched by a bridge (--reliable) on another domain"
wait_pid "$record_pid" 20
take_domain replay_domain
# --rate 0 replays as fast as it can: --reliable, or a best-effort reader may
# miss samples, the last tick among them.
bg "$WORK/serve2.log" "$SPY" serve --domain "$replay_domain" --port "$port" --reliable
serve2_pid=$BG
for _ in $(seq 1 100); do grep -q "open http://" "$WORK/serve2.log" && break; sleep 0.1; done
"$SPY" replay "$WORK/rec" --domain "$replay_domain" --rate 0 -q || fail "replay exited $?"
/usr/bin/python3 "$CLIENT" final "$url" 4 5999 || fail "state after the replay"
kill -INT "$serve2_pid"
wait_pid "$serve2_pid" 10
expect_rc 0 "$RC" "serve after SIGINT"
