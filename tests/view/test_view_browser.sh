#!/usr/bin/env bash
# The live page in a real browser: headless Chromium (Debian's chromium,
# driven by puppeteer-core: browser_check.js) loads the page of
# `run_scenario.sh --view` during --pace 5 lockstep runs of shortened copies
# of the integrated scenarios, and checks the page's exposed state:
#   1. integrated_alpha3_obstacle (50 s): all 4 robots, obstacles, r*, sim
#      time advancing; then robot 3's robot_node is killed (kill -9, pid from
#      the run's logs/pids) and the page marks robot 3 lost, the others active;
#   2. integrated_alpha3_malfunction (robot 4 leaves at 50 s; 60 s): the page
#      marks robot 4 left;
#   3. a late page: integrated_alpha3_obstacle (50 s) at --pace 4, the page
#      opened only once the run is at t >= 15 s: it shows the 4 robots and
#      the obstacle, its trails and plots reach back to t = 0 (the bridge's
#      history), the footprints are drawn to scale and change by the zoom's
#      factor, fixed-size glyphs do not; the centre law is shown by name.
# In every run the page never shows a sim time without robots.
# Screenshots (artefacts): the build tree's tests/view/screenshots/.
# MAKE_DOC_SHOT=1: instead, a full integrated_alpha3_obstacle run at --pace 20
# with a screenshot at t = 110 s into docs/img/viewer.png.
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
[ -x /usr/bin/chromium ] || fail "no /usr/bin/chromium (launch_scripts/install_deps.sh installs it)"
"$HERE/install_js.sh" || fail "npm packages of the browser test (tests/view/install_js.sh)"
SHOTS=${SHOTS_DIR:-$PWD/screenshots}
mkdir -p "$SHOTS"
export TMPDIR_NODE=$WORK/tmp
mkdir -p "$TMPDIR_NODE"
# Chromium processes of this test (their profile is under $WORK): killed by pid.
extra_cleanup() {
  local p
  for p in /proc/[0-9]*; do
    { tr '\0' ' ' <"$p/cmdline"; } 2>/dev/null | grep -q -- "$TMPDIR_NODE" && kill -KILL "${p#/proc/}" 2>/dev/null
  done
  return 0
}
free_port() { py "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])"; }

# view_run NAME SCENARIO PACE CHECK_ARGS...: a run with --view and the browser on its page.
view_run() {
  local name=$1 scenario=$2 pace=$3
  shift 3
  local port out=$WORK/$name
  port=$(free_port)
  mkdir -p "$out.shots"
  # The browser first (slow to start under load), then the run.
  TMPDIR=$TMPDIR_NODE node "$HERE/browser_check.js" "http://127.0.0.1:$port/" "$out.shots" "$@" \
    >"$WORK/$name.browser.out" 2>&1 &
  BROWSER_PID=$!
  BG_PIDS+=("$BROWSER_PID")
  for _ in $(seq 1 600); do
    grep -q "browser ready" "$WORK/$name.browser.out" && break
    kill -0 "$BROWSER_PID" 2>/dev/null || break
    sleep 0.05
  done
  grep -q "browser ready" "$WORK/$name.browser.out" || fail "$name: browser did not start: $(cat "$WORK/$name.browser.out")"
  bg "$WORK/$name.run.out" "$RUN_SCENARIO" "$scenario" --out "$out" --no-plots --pace "$pace" --view "$port"
  RUN_PID=$BG
  for _ in $(seq 1 200); do grep -q "live view: open" "$WORK/$name.run.out" && break; sleep 0.05; done
  grep -q "live view: open http://127.0.0.1:$port/" "$WORK/$name.run.out" ||
    fail "$name: no URL printed: $(cat "$WORK/$name.run.out")"
  log "$name: $(grep 'live view' "$WORK/$name.run.out")"
}

finish_browser() {  # finish_browser NAME
  wait_pid "$BROWSER_PID" 60
  cat "$WORK/$1.browser.out"
  expect_rc 0 "$RC" "$1: browser check"
  for f in "$WORK/$1.shots"/*.png; do cp "$f" "$SHOTS/$1.$(basename "$f")"; done
}

if [ "${MAKE_DOC_SHOT:-0}" = 1 ]; then
  view_run doc "$SCENARIOS/integrated_alpha3_obstacle.yaml" 20 --shot-at 110 --timeout 90
  finish_browser doc
  cp "$WORK/doc.shots/at_110.png" "$SRC/docs/img/viewer.png"
  ok "docs/img/viewer.png from the run at t = 110 s"
  exit 0
fi

check "all 4 robots live, then robot 3 killed: marked lost"
short=$WORK/integrated_alpha3_obstacle_50s.yaml
sed 's/^duration_s: .*/duration_s: 50.0/' "$SCENARIOS/integrated_alpha3_obstacle.yaml" >"$short"
grep -q '^duration_s: 50.0$' "$short" || fail "cannot shorten the scenario"
view_run kill "$short" 5 --lost 3 --timeout 45
kill_run_pid=$RUN_PID
for _ in $(seq 1 600); do
  [ -f "$WORK/kill.shots/kill_now" ] && break
  kill -0 "$BROWSER_PID" 2>/dev/null || break
  sleep 0.05
done
if [ -f "$WORK/kill.shots/kill_now" ]; then
  robot_pid=$(awk '$1 == "robot_3" { print $2 }' "$WORK/kill.logs/pids")
  [ -n "$robot_pid" ] || fail "no robot_3 in $WORK/kill.logs/pids"
  kill -9 "$robot_pid"
  log "killed robot_3 (pid $robot_pid)"
fi
finish_browser kill
ok "the page showed 4 robots with sim time advancing, then robot 3 lost"
wait_pid "$kill_run_pid" 60  # the run goes on with three robots and ends

check "scheduled malfunction: robot 4 leaves at 50 s, marked left"
mal=$WORK/integrated_alpha3_malfunction_60s.yaml
sed 's/^duration_s: .*/duration_s: 60.0/' "$SCENARIOS/integrated_alpha3_malfunction.yaml" >"$mal"
grep -q '^duration_s: 60.0$' "$mal" || fail "cannot shorten the malfunction scenario"
view_run leave "$mal" 5 --left 4 --obstacles 0 --timeout 45
finish_browser leave
ok "robot 4 marked left, none lost"
wait_pid "$RUN_PID" 60
expect_rc 0 "$RC" "malfunction run"
grep -q "view: stopped" "$WORK/leave.run.out" || fail "the bridge did not stop with the run: $(tail -n 3 "$WORK/leave.run.out")"
ok "the bridge stopped with the run"

check "a page opened late (t >= 15 s): robots, obstacles, the whole run's trails and plots; footprints to scale"
law=$(sed -n 's/^ *law: {kind: \([a-z]*\).*/\1/p' "$short")
[ -n "$law" ] || fail "no centre law kind in $short"
view_run late "$short" 4 --late 15 --history --zoom --law "$law" --timeout 60
finish_browser late
ok "the late page showed robots and obstacles, the history from t = 0 and footprints that scale with the zoom"
wait_pid "$RUN_PID" 60
expect_rc 0 "$RC" "late-join run"
