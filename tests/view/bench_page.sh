#!/usr/bin/env bash
# Benchmark (prints figures, asserts no timing): the live page with 1000
# agents. A synthetic recording of N robots (make_recording.py, default 1000,
# a tick and every robot's output at 10 Hz for 12 s) is replayed at its own
# timing into a private domain, formation_spy serve bridges it, and headless
# Chromium (browser_check.js --measure) reports how often the canvas was
# redrawn, how many messages the page took in and how far sim time went per
# wall second, and the draw time; serve's summary says how many sends it
# skipped. Usage: tests/view/bench_page.sh [N]
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
n=${1:-1000}
"$HERE/install_js.sh"
/usr/bin/python3 "$HERE/make_recording.py" "$WORK/rec" "$n" 10 12 || fail "recording"
log "synthetic recording of $n robots: $(du -sh "$WORK/rec" | cut -f1)"
take_domain domain
port=$(py "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
mkdir -p "$WORK/tmp" "$WORK/shots"
TMPDIR=$WORK/tmp node "$HERE/browser_check.js" "http://127.0.0.1:$port/" "$WORK/shots" --robots "$n" \
  --measure 5 --timeout 60 >"$WORK/browser.out" 2>&1 &
browser=$!
BG_PIDS+=("$browser")
bg "$WORK/serve.log" "$SPY" serve --domain "$domain" --port "$port"
serve=$BG
for _ in $(seq 1 600); do grep -q "browser ready" "$WORK/browser.out" && break; sleep 0.05; done
bg "$WORK/replay.log" "$SPY" replay "$WORK/rec" --domain "$domain" --rate 1
wait_pid "$browser" 90
cat "$WORK/browser.out"
expect_rc 0 "$RC" "browser"
kill -INT "$serve"
wait_pid "$serve" 10
cat "$WORK/serve.log"
cp "$WORK/shots/running.png" "${SHOT:-$PWD/bench_page_$n.png}" 2>/dev/null || true
