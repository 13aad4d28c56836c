# Shared helpers of the multi-process integration tests (sourced by every
# test_*.sh). Each test starts the real binaries through
# launch_scripts/run_scenario.sh (which takes a private DDS domain per run)
# and checks the run directory it leaves.
#
# Environment: BUILD_DIR (default <source>/build): where formation_sim,
# world_node, robot_node and planner_node are built.
# KEEP_WORK=1 keeps the work directory of a passing test too (a failing
# test always keeps it and says where).
set -euo pipefail

SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
export BUILD_DIR=${BUILD_DIR:-$SRC/build}
RUN_SCENARIO=$SRC/launch_scripts/run_scenario.sh
SIM=$BUILD_DIR/sim/formation_sim
SCENARIOS=$SRC/scenarios
IT_SCENARIOS=$SRC/tests/integration/scenarios
for b in sim/formation_sim launcher/formation_launch world_node/world_node robot_node/robot_node planner_node/planner_node; do
  [ -x "$BUILD_DIR/$b" ] || { echo "FAIL: missing $BUILD_DIR/$b (build with -DFORMATION_BUILD_DDS=ON)" >&2; exit 1; }
done
# Cores on for the nodes a test starts itself too (run_scenario.sh enables
# them for its own and prints their backtraces).
ulimit -S -c unlimited 2>/dev/null || true
WORK=$(mktemp -d "${TMPDIR:-/tmp}/formation_it.$(basename "$0" .sh).XXXXXX")

# ---------------------------------------------------------------- reporting
log() { echo "[$(date +%T.%3N)] $*"; }
check() { echo "CHECK: $*"; }
ok() { echo "  ok: $*"; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# ------------------------------------------------- processes and clean-up
# The run in the background (start_run), and every run directory we made
# (their pids files name the processes to reap if a test fails).
BG_PID=""
RUN_DIRS=()

# Pids of the node processes of run OUT that are still running (and still
# are node processes: a pid can be reused).
live_node_pids() {
  local out=$1 f name pid
  for f in "$out.logs/pids" "$out/logs/pids"; do
    [ -f "$f" ] || continue
    while read -r name pid; do
      [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || continue
      tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -qE '(world|robot|planner)_node' && echo "$pid"
    done <"$f"
  done
  return 0
}

# show_logs OUT...: on stderr, the tails of each run's output (OUT.out) and
# of its node logs (OUT.logs/*.log or OUT/logs/*.log; at most 12 a run, the
# ones with an error, a warning, a crash or a sanitizer report first), and
# the whole backtrace of a node that crashed (run_scenario.sh appends it).
# Every `tail` here has `-n`: GNU tail refuses `tail -n 20 A B`.
show_logs() {
  local out d f n shown
  for out in "$@"; do
    [ -f "$out.out" ] && { echo "==> $out.out (last 30 lines) <=="; tail -n 30 "$out.out"; }
    for d in "$out.logs" "$out/logs"; do
      [ -d "$d" ] || continue
      n=$(find "$d" -maxdepth 1 -name '*.log' | wc -l)
      shown=0
      for f in $( (grep -l -E '\] (error|warning):|killed by|Sanitizer|runtime error:' "$d"/*.log 2>/dev/null || true
                  ls "$d"/*.log 2>/dev/null || true) | awk '!seen[$0]++' | head -n 12); do
        shown=$((shown + 1))
        echo "==> $f (last 15 lines) <=="
        tail -n 15 "$f"
        if grep -q '^---- run_scenario: killed by' "$f"; then
          echo "==> $f: the backtrace <=="
          sed -n '/^---- run_scenario: killed by/,/^---- end of the backtrace/p' "$f" | head -n 120
        fi
      done
      [ "$shown" -eq "$n" ] || echo "($((n - shown)) more logs in $d)"
    done
  done >&2
}

# sanitizer_reports: the node logs under $WORK with an AddressSanitizer,
# LeakSanitizer or UndefinedBehaviorSanitizer report (a sanitized build,
# tests/reliability/faults/build_sanitized.sh).
sanitizer_reports() {
  grep -rl -E 'ERROR: (Address|Leak)Sanitizer|runtime error:|SUMMARY: UndefinedBehaviorSanitizer' \
    --include='*.log' "$WORK" 2>/dev/null || true
}

_cleanup() {
  local rc=$? out pid
  trap - EXIT INT TERM
  set +e  # every step runs, whatever an earlier one returned
  if [ -n "$BG_PID" ] && kill -0 "$BG_PID" 2>/dev/null; then
    log "clean-up: stopping run_scenario.sh ($BG_PID)"
    kill -TERM "$BG_PID" 2>/dev/null || true
    for _ in $(seq 1 50); do kill -0 "$BG_PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$BG_PID" 2>/dev/null || true
  fi
  # Every run directory the test named, and any other run under $WORK
  # (a launcher started by hand, e.g. a restarted node's run_scenario.sh).
  local more
  more=$(find "$WORK" \( -path '*.logs/pids' -o -path '*/logs/pids' \) -type f 2>/dev/null |
    sed -e 's#\.logs/pids$##' -e 's#/logs/pids$##' | sort -u)
  for out in "${RUN_DIRS[@]}" $more; do
    for pid in $(live_node_pids "$out"); do
      log "clean-up: killing stray node process $pid of $out"
      kill -KILL "$pid" 2>/dev/null || true
    done
  done
  wait 2>/dev/null || true
  # A sanitized build: any report fails the test, whatever it checked.
  if [ -n "${FORMATION_SANITIZED:-}" ] && [ $rc -ne 77 ]; then
    local reports
    reports=$(sanitizer_reports)
    if [ -n "$reports" ]; then
      echo "FAIL: sanitizer reports in: $reports" >&2
      for f in $reports; do
        echo "==> $f <==" >&2
        grep -n -E -A 30 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$f" | head -n 60 >&2
      done
      rc=1
    fi
  fi
  # A failing test shows the logs of its runs (the last 6 it made).
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then
    local runs=()
    mapfile -t runs < <(printf '%s\n' "${RUN_DIRS[@]}" $more | awk 'NF && !seen[$0]++' | tail -n 6)
    if [ ${#runs[@]} -gt 0 ]; then
      echo "---- logs of the failed test's runs: ${runs[*]}" >&2
      show_logs "${runs[@]}"
    fi
  fi
  if [ $rc -eq 0 ] && [ "${KEEP_WORK:-0}" != 1 ]; then
    rm -rf "$WORK"
  else
    echo "work directory kept: $WORK"
  fi
  case $rc in
    0) echo "PASS: $(basename "$0" .sh) ${TEST_ARGS:-}" ;;
    77) echo "SKIPPED (not passed): $(basename "$0" .sh) ${TEST_ARGS:-}" ;;
    *) echo "FAILED (exit $rc): $(basename "$0" .sh) ${TEST_ARGS:-}" ;;
  esac
  exit $rc
}
trap _cleanup EXIT
trap 'echo "interrupted" >&2; exit 143' INT TERM

# ----------------------------------------------------------------- running
# run_sim SCENARIO OUT: the single-process simulator (fails the test if it does).
run_sim() {
  local scenario=$1 out=$2
  "$SIM" "$scenario" --out "$out" --no-plots -q >"$out.out" 2>&1 || {
    cat "$out.out" >&2
    fail "formation_sim $scenario failed"
  }
}

# cut_scenario SCENARIO SECONDS: prints the path of a copy of SCENARIO (in
# $WORK) cut to SECONDS of simulated time (its top-level duration_s).
cut_scenario() {
  local scenario=$1 seconds=$2 out
  out=$WORK/$(basename "$scenario" .yaml)_${seconds}s.yaml
  sed "s/^duration_s: .*/duration_s: $seconds/" "$scenario" >"$out"
  grep -qx "duration_s: $seconds" "$out" || fail "cannot cut $scenario to $seconds s"
  echo "$out"
}

# run_mp SCENARIO OUT [run_scenario options...]: a multi-process run in the
# foreground; sets RC (its exit code) and ELAPSED (wall seconds); its output
# is in OUT.out.
run_mp() {
  local scenario=$1 out=$2
  shift 2
  RUN_DIRS+=("$out")
  local t0
  t0=$(date +%s.%N)
  RC=0
  "$RUN_SCENARIO" "$scenario" --out "$out" --no-plots "$@" >"$out.out" 2>&1 || RC=$?
  ELAPSED=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  log "run_scenario.sh $(basename "$scenario") $*: exit $RC after $ELAPSED s"
}

# start_run SCENARIO OUT [options...]: the same in the background (BG_PID).
# SIGINT is reset to its default: a background job of a non-interactive
# shell starts with SIGINT ignored, and bash cannot trap a signal ignored at
# entry.
start_run() {
  local scenario=$1 out=$2
  shift 2
  RUN_DIRS+=("$out")
  env --default-signal=INT "$RUN_SCENARIO" "$scenario" --out "$out" --no-plots "$@" >"$out.out" 2>&1 &
  BG_PID=$!
  log "started run_scenario.sh $(basename "$scenario") $* (pid $BG_PID)"
}

# wait_run: waits for the background run; sets RC.
wait_run() {
  RC=0
  wait "$BG_PID" || RC=$?
  BG_PID=""
  log "run_scenario.sh: exit $RC"
}

# wait_for_rows OUT ROWS TIMEOUT_S: waits until the running world has written
# ROWS lines of OUT.partial/trajectory.csv (the file is written as the run
# goes, in stdio buffers of a few kB, so this lags a few samples behind).
wait_for_rows() {
  local out=$1 rows=$2 timeout=$3 n=0 t0
  t0=$(date +%s)
  while true; do
    n=$(wc -l 2>/dev/null <"$out.partial/trajectory.csv" || echo 0)
    [ "$n" -ge "$rows" ] && break
    if [ -n "$BG_PID" ] && ! kill -0 "$BG_PID" 2>/dev/null; then
      cat "$out.out" >&2 || true
      fail "the run ended before reaching $rows trajectory lines (had $n)"
    fi
    [ $(($(date +%s) - t0)) -lt "$timeout" ] || fail "no $rows trajectory lines within $timeout s (had $n)"
    sleep 0.02
  done
  log "the run is at trajectory line $n"
}

# pid_of OUT NAME: the pid of process NAME (world, planner, robot_3) of run OUT.
pid_of() {
  local out=$1 name=$2 f
  for f in "$out.logs/pids" "$out/logs/pids"; do
    [ -f "$f" ] && awk -v n="$name" '$1 == n { print $2; found = 1 } END { exit !found }' "$f" && return 0
  done
  fail "no pid of $name in the pids file of $out"
}

# wait_for_pid NAME OUT TIMEOUT_S: waits until NAME appears in the pids file.
wait_for_pid() {
  local out=$1 name=$2 timeout=$3
  for _ in $(seq 1 $((timeout * 10))); do
    grep -qs "^$name " "$out.logs/pids" && return 0
    sleep 0.1
  done
  fail "$name did not start within $timeout s"
}

# ------------------------------------------------------------------ checks
# same_file A B WHAT: byte-identical, or the first differing lines.
same_file() {
  local a=$1 b=$2 what=$3
  [ -f "$a" ] || fail "$what: missing $a"
  [ -f "$b" ] || fail "$what: missing $b"
  if cmp -s "$a" "$b"; then
    ok "$what: byte-identical ($(wc -l <"$a") lines)"
  else
    echo "$what differs: $(cmp "$a" "$b" 2>&1 | head -1)" >&2
    echo "first differing lines (diff $a $b | head -20):" >&2
    diff "$a" "$b" | head -20 >&2 || true
    fail "$what is not byte-identical"
  fi
}

# status_of OUT: "complete", "failed" or "absent".
status_of() {
  local out=$1
  if [ -f "$out/status.json" ]; then
    py "import json; print(json.load(open('$out/status.json'))['status'])"
  else
    echo absent
  fi
}

expect_complete() {
  local out=$1
  check "the run is complete ($out/status.json) and run_scenario.sh exited 0"
  [ "$RC" -eq 0 ] || fail "run_scenario.sh exited $RC"  # the clean-up shows the logs
  [ "$(status_of "$out")" = complete ] || fail "status is $(status_of "$out")"
  grep -q "world: exit 0" "$out.out" || fail "world did not exit 0: $(grep 'world:' "$out.out")"
  ok "complete, world exit 0"
}

# exit_of OUT NAME: NAME's exit code as run_scenario.sh reports it.
exit_of() {
  local out=$1 name=$2
  grep -oE "(^| )$name: (exit|stopped) \(?[0-9]+" "$out.out" | grep -oE '[0-9]+$' | tail -n 1
}

py() { /usr/bin/python3 -c "$@"; }

# no_match FILE PATTERN WHAT: FILE exists, is readable and has no line
# matching the extended regex PATTERN. (`grep -q P F && fail` passes when F
# is missing: grep's exit 2 reads as "no match".)
no_match() {
  local file=$1 pattern=$2 what=$3 rc=0
  [ -f "$file" ] || fail "$what: $file is missing"
  grep -qE -- "$pattern" "$file" || rc=$?
  case $rc in
    0) fail "$what: $(grep -E -- "$pattern" "$file" | head -3)" ;;
    1) ;;
    *) fail "$what: cannot read $file (grep exit $rc)" ;;
  esac
}

# json_get FILE EXPR: EXPR evaluated with d = the JSON document.
json_get() { py "import json; d = json.load(open('$1')); print($2)"; }

# scenario_get FILE EXPR: EXPR evaluated with s = the scenario YAML.
scenario_get() { py "import yaml; s = yaml.safe_load(open('$1')); print($2)"; }

# rows_expected SCENARIO: trajectory lines (with the header) of a run in
# which no robot leaves: samples 0..K for navigation runs, 0..K-1 otherwise.
rows_expected() {
  py "
import yaml
s = yaml.safe_load(open('$1'))
k = round(s['duration_s'] / s.get('sample_time_s', 0.01))
n = len(s['robots'])
print(1 + n * (k + 1 if s.get('kind', 'navigation') == 'navigation' else k))"
}

# rows_implied SCENARIO: trajectory lines (with the header) the scenario
# implies, faults included: K = duration / sample time samples; a navigation
# run has samples 0..K, the others 0..K-1; a robot that leaves at time_s
# leaves at the first sample k with k dt >= time_s (docs/model.md, "Faults"):
# the step from sample k to k+1 is the first without it, so in a navigation
# run its last row is that of sample k (the state step k-1 ended in); in a
# tracking or integrated run sample k is recorded by step k, which it does
# not take, so its last row is that of sample k-1; every_n_steps keeps every
# n-th sample.
# Prints "LINES ACTIVE_AT_END SAMPLES" (SAMPLES: metrics.json's count).
rows_implied() {
  py "
import math, yaml
s = yaml.safe_load(open('$1'))
dt = s.get('sample_time_s', 0.01)
k = round(s['duration_s'] / dt)
last = k if s.get('kind', 'navigation') == 'navigation' else k - 1
every = (s.get('output') or {}).get('every_n_steps', 1)
leave = {}
for f in s.get('faults') or []:
    if f.get('kind', 'leave') == 'leave':
        step = math.ceil(f['time_s'] / dt - 1e-9)
        leave[f['robot_id']] = min(step, leave.get(f['robot_id'], step))
lines, active = 1, 0
for i, r in enumerate(s['robots']):
    nav = s.get('kind', 'navigation') == 'navigation'
    end = min(last + 1, leave.get(r.get('id', i + 1), last + (not nav)) + nav)  # samples 0..end-1
    lines += sum(1 for j in range(end) if j % every == 0)
    active += r.get('id', i + 1) not in leave or leave[r.get('id', i + 1)] > last
print(lines, active, last + 1)"
}

# no_rows_after OUT ROBOT T: robot ROBOT has no trajectory rows after T.
no_rows_after() {
  local out=$1 robot=$2 t=$3 n
  n=$(awk -F, -v r="$robot" -v t="$t" 'NR > 1 && $2 == r && $1 + 0 > t + 1e-9' "$out/trajectory.csv" | wc -l)
  [ "$n" -eq 0 ] || fail "robot $robot has $n trajectory rows after $t s"
  local last
  last=$(awk -F, -v r="$robot" 'NR > 1 && $2 == r { t = $1 } END { print t }' "$out/trajectory.csv")
  ok "robot $robot: no trajectory rows after $t s (last at $last s)"
}

# check_formation OUT N RADIUS_TOL GAP_TOL_DEG: at the last sample of
# trajectory.csv the N robots left form a regular N-gon about their centre
# copy, every radius within RADIUS_TOL (a fraction) of the predicted r* of
# metrics.json, every angular gap within GAP_TOL_DEG of 360/N; and
# metrics.json agrees (active_robots, max errors, converged_since_s).
check_formation() {
  local out=$1 n=$2 rtol=$3 gtol=$4
  py "
import csv, json, math, sys
out, n, rtol, gtol = '$out', $n, $rtol, $gtol
m = json.load(open(out + '/metrics.json'))['formation']
r_star = m['predicted_radius_m']
rows = list(csv.DictReader(open(out + '/trajectory.csv')))
t_end = rows[-1]['time_s']
last = [r for r in rows if r['time_s'] == t_end]
ids = [int(r['robot_id']) for r in last]
radii, angles = [], []
for r in last:
    dx = float(r['nav_x_m']) - float(r['centre_x_m'])
    dy = float(r['nav_y_m']) - float(r['centre_y_m'])
    radii.append(math.hypot(dx, dy))
    angles.append(math.degrees(math.atan2(dy, dx)) % 360)
angles.sort()
gaps = [(angles[(i + 1) % len(angles)] - angles[i]) % 360 for i in range(len(angles))]
radius_err = max(abs(x - r_star) for x in radii)
gap_err = max(abs(g - 360 / n) for g in gaps) if len(gaps) > 1 else 0
print(f'  at t = {t_end} s: robots {ids}, r* = {r_star:.6f} m (metrics.json), '
      f'radii {[round(x, 6) for x in radii]}, gaps {[round(g, 3) for g in gaps]} deg')
print(f'  max radius error {radius_err:.3g} m ({100 * radius_err / r_star:.3g} % of r*, allowed {100 * rtol:g} %), '
      f'max gap error {gap_err:.3g} deg (allowed {gtol:g}); metrics.json: {m[\"max_radius_error_m\"]:.3g} m, '
      f'{m[\"max_gap_error_deg\"]:.3g} deg, converged since {m[\"converged_since_s\"]} s')
bad = []
if len(last) != n: bad.append(f'{len(last)} robots at the end, expected {n}')
if m['active_robots'] != n: bad.append(f'metrics active_robots {m[\"active_robots\"]}, expected {n}')
if radius_err > rtol * r_star: bad.append('radius error too large')
if gap_err > gtol: bad.append('gap error too large')
if m['max_radius_error_m'] > rtol * r_star: bad.append('metrics.json max_radius_error_m too large')
if m['max_gap_error_deg'] > gtol: bad.append('metrics.json max_gap_error_deg too large')
if m['converged_since_s'] is None: bad.append('metrics.json: not converged at the end')
if bad:
    print('FAIL: ' + '; '.join(bad), file=sys.stderr)
    sys.exit(1)
" || fail "final formation of $out"
  ok "$n robots in formation: regular $n-gon about the centre at the predicted radius, within the tolerances"
}
