#!/usr/bin/env bash
# The page's run controls in a real browser (headless Chromium through
# puppeteer-core: control_browser_check.js), and recordings that Foxglove's
# 3D panel shows:
#   1. `run_scenario.sh --view --pace 2` of fig4, recorded as
#      JSON lines and as MCAP with --scene: Pause holds the page's sim time
#      for 2 s of wall time, Step advances it by exactly one sample
#      (dt = 0.01 s), Resume goes on; the run is formation_sim's, byte for byte;
#   2. the live MCAP file and `convert --scene` of the JSON-lines recording:
#      the scene channels read by @mcap/core and valid against Foxglove's
#      published schemas, every scene at its tick's poses
#      (mcap_scene_check.js), the whole file still read by read_mcap.mjs;
#   3. `serve --recording` of the directory and of the MCAP file: Pause,
#      seek: the page shows the recorded tick at or before the seek time,
#      every robot at its recorded pose; Play goes on.
# Screenshots: the build tree's tests/view/screenshots/control.*.png.
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
[ -x /usr/bin/chromium ] || fail "no /usr/bin/chromium (launch_scripts/install_deps.sh installs it)"
"$HERE/install_js.sh" || fail "npm packages of the view tests (tests/view/install_js.sh)"
"$SRC/tests/mcap/install_js.sh" || fail "npm packages of the MCAP tests (tests/mcap/install_js.sh)"
SHOTS=${SHOTS_DIR:-$PWD/screenshots}
mkdir -p "$SHOTS" "$WORK/shots" "$WORK/tmp"
export TMPDIR_NODE=$WORK/tmp
extra_cleanup() {  # Chromium processes of this test (their profile is under $WORK): by pid
  local p
  for p in /proc/[0-9]*; do
    { tr '\0' ' ' <"$p/cmdline"; } 2>/dev/null | grep -q -- "$TMPDIR_NODE" && kill -KILL "${p#/proc/}" 2>/dev/null
  done
  return 0
}
free_port() { py "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])"; }
browser() { TMPDIR=$TMPDIR_NODE node "$HERE/control_browser_check.js" "$@"; }
serve_recording() {  # serve_recording NAME FILE SEEK_S
  local port
  port=$(free_port)
  bg "$WORK/$1.serve.log" "$SPY" serve --recording "$2" --port "$port" --scenario "$short"
  local pid=$BG
  for _ in $(seq 1 200); do grep -q "open http://" "$WORK/$1.serve.log" && break; sleep 0.1; done
  grep -q "open http://127.0.0.1:$port/" "$WORK/$1.serve.log" || fail "$1: serve --recording did not start: $(cat "$WORK/$1.serve.log")"
  log "$(head -n 1 "$WORK/$1.serve.log")"
  mkdir -p "$WORK/shots/$1"
  browser recording "http://127.0.0.1:$port/" "$WORK/rec/formation_world_tick.jsonl" "$3" "$WORK/shots/$1" ||
    fail "$1: seek in the browser"
  cp "$WORK/shots/$1/seek.png" "$SHOTS/control.$1.seek.png"
  kill -INT "$pid"
  wait_pid "$pid" 10
  expect_rc 0 "$RC" "$1: serve --recording after SIGINT"
}

# The whole fig4 (60 s: 30 s of wall time at --pace 2): the page, opened
# once the bridge is up, may take 20 s to load on a loaded machine.
short=$SCENARIOS/fig4_obstacle_alpha1.yaml
"$SIM" "$short" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 || fail "formation_sim failed"

check "Pause, Step, Resume in the browser on a --view --pace 2 run"
take_domain domain
port=$(free_port)
bg "$WORK/rec.log" "$SPY" record "$WORK/rec" --domain "$domain" --until-done -q
rec_pid=$BG
bg "$WORK/mcap.log" "$SPY" record --format mcap "$WORK/run.mcap" --scene --scenario "$short" \
  --domain "$domain" --until-done -q
mcap_pid=$BG
# The browser first (slow to start under load), then the run.
browser live "http://127.0.0.1:$port/" 0.01 "$WORK/shots" >"$WORK/browser.out" 2>&1 &
browser_pid=$!
BG_PIDS+=("$browser_pid")
for _ in $(seq 1 600); do
  grep -q "browser ready" "$WORK/browser.out" && break
  kill -0 "$browser_pid" 2>/dev/null || break
  sleep 0.05
done
grep -q "browser ready" "$WORK/browser.out" || fail "the browser did not start: $(cat "$WORK/browser.out")"
bg "$WORK/run.out" "$RUN_SCENARIO" "$short" --out "$WORK/run" --no-plots --domain "$domain" --pace 2 --view "$port"
run_pid=$BG
for _ in $(seq 1 200); do grep -q "live view: open" "$WORK/run.out" && break; sleep 0.05; done
grep -q "live view: open http://127.0.0.1:$port/" "$WORK/run.out" || fail "no URL printed: $(cat "$WORK/run.out")"
wait_pid "$browser_pid" 150
cat "$WORK/browser.out"
expect_rc 0 "$RC" "pause / step / resume in the browser"
cp "$WORK/shots/paused.png" "$SHOTS/control.paused.png"
wait_pid "$run_pid" 120
expect_rc 0 "$RC" "run_scenario"
same_file "$WORK/sim/trajectory.csv" "$WORK/run/trajectory.csv" "trajectory.csv (paused, stepped, resumed from the page)"
same_file "$WORK/sim/events.csv" "$WORK/run/events.csv" "events.csv"
wait_pid "$rec_pid" 30
expect_rc 0 "$RC" "record"
wait_pid "$mcap_pid" 30
expect_rc 0 "$RC" "record --format mcap --scene"
ok "held 2 s, one step of dt, resumed; the run unchanged"

check "scene channels in MCAP: live (record --scene) and converted (convert --scene)"
node "$SRC/tests/mcap/read_mcap.mjs" "$WORK/run.mcap" >"$WORK/read_mcap.json" || fail "read_mcap.mjs on the live MCAP file"
node "$HERE/mcap_scene_check.js" "$WORK/run.mcap" 10 || fail "scene channels of the live MCAP file"
"$SPY" convert "$WORK/rec" "$WORK/conv.mcap" --scene --scene-rate 4 --scenario "$short" 2>"$WORK/convert.log" ||
  fail "convert --scene: $(cat "$WORK/convert.log")"
node "$SRC/tests/mcap/read_mcap.mjs" "$WORK/conv.mcap" >/dev/null || fail "read_mcap.mjs on the converted file"
node "$HERE/mcap_scene_check.js" "$WORK/conv.mcap" 4 || fail "scene channels of the converted MCAP file"
"$SPY" convert "$WORK/conv.mcap" "$WORK/back" --scene 2>/dev/null && fail "convert --scene to a directory was accepted"
ok "Foxglove's schemas, a scene per period at its tick's poses"

check "serve --recording: pause and seek in the browser (directory, then MCAP)"
serve_recording dir "$WORK/rec" 7.3
serve_recording mcap "$WORK/run.mcap" 12.345
ok "the recorded state at the seek time, for both containers"
