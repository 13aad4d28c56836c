# Shared helpers of the fault tests (docs/faults.md), on top of the
# integration tests' helpers (tests/integration/lib.sh: start_run, wait_run,
# pid_of, same_file, check_formation, clean-up of every node process).
# shellcheck source=../../integration/lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../integration/lib.sh"
SPY=$BUILD_DIR/tools/formation_spy/formation_spy

# skip WHAT: a missing prerequisite (tests/prerequisites.sh): exit 77, or a
# failure with FORMATION_REQUIRE_ALL=1.
# shellcheck source=../../prerequisites.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../prerequisites.sh"
skip() { missing_prerequisite "$@"; }

# Extra clean-up steps (functions) run before the integration clean-up, in
# order; the exit code of the test is kept.
EXTRA_CLEANUP=()
# No `set -e` in the clean-up: with it, `(exit $rc)` of a failed test ended
# the script right there, before the integration clean-up (no stray nodes
# killed, no logs shown, no FAILED line).
_faults_cleanup() {
  local rc=$? f
  set +e
  for f in "${EXTRA_CLEANUP[@]}"; do "$f" || true; done
  (exit $rc)
  _cleanup
}
trap _faults_cleanup EXIT

# stop_launcher PID: stops a run_scenario.sh started in the background by a
# test (SIGTERM, 5 s, then SIGKILL); its nodes are reaped by the clean-up's
# sweep of the pids files (RUN_DIRS).
stop_launcher() {
  local pid=$1
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  log "clean-up: stopping run_scenario.sh ($pid)"
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null || true
}

# domain_of OUT TIMEOUT_S: the DDS domain run_scenario.sh picked for OUT
# (it prints it once the processes are started).
domain_of() {
  local out=$1 timeout=$2 d=""
  for _ in $(seq 1 $((timeout * 20))); do
    d=$(grep -oE 'on DDS domain [0-9]+' "$out.out" 2>/dev/null | grep -oE '[0-9]+$' || true)
    [ -n "$d" ] && break
    sleep 0.05
  done
  [ -n "$d" ] || fail "run_scenario.sh did not print its DDS domain within $timeout s"
  echo "$d"
}

# proc_state PID: the state letter of /proc/PID/stat (R, S, T, Z, ...).
proc_state() { sed -e 's/^.*) //' "/proc/$1/stat" 2>/dev/null | cut -d' ' -f1; }

# wait_for_log FILE PATTERN TIMEOUT_S: waits until FILE has a line matching
# the extended regex PATTERN; prints the seconds waited.
wait_for_log() {
  local file=$1 pattern=$2 timeout=$3 t0
  t0=$(date +%s.%N)
  while ! grep -qE "$pattern" "$file" 2>/dev/null; do
    py "import sys; sys.exit(0 if $(date +%s.%N) - $t0 < $timeout else 1)" ||
      fail "no line matching '$pattern' in $file within $timeout s"
    sleep 0.02
  done
  awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }'
}

# wait_gone PID TIMEOUT_S WHAT: waits until process PID has ended (it may
# not be our child); prints the seconds waited.
wait_gone() {
  local pid=$1 timeout=$2 what=$3 t0
  t0=$(date +%s.%N)
  while kill -0 "$pid" 2>/dev/null && [ "$(proc_state "$pid")" != Z ]; do
    py "import sys; sys.exit(0 if $(date +%s.%N) - $t0 < $timeout else 1)" ||
      fail "$what (pid $pid) still running $timeout s later"
    sleep 0.05
  done
  awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }'
}

# rows_at SCENARIO T_S: trajectory lines (header included) of a navigation
# run up to simulated time T_S.
rows_at() {
  local n dt
  n=$(scenario_get "$1" "len(s['robots'])")
  dt=$(scenario_get "$1" "s['sample_time_s']")
  py "print(1 + $n * (round($2 / $dt) + 1))"
}

# expect_lost OUT ROBOT LEASE_S: the world dropped ROBOT once, through
# liveliness, within 3 leases of its last output (events.csv, metrics.json).
expect_lost() {
  local out=$1 victim=$2 lease=$3 event latency
  check "events.csv: robot_left of robot $victim by liveliness (the only departure); metrics.json: detected within 3 leases"
  event=$(grep ",$victim,robot_left," "$out/events.csv" || true)
  [ -n "$event" ] || { cat "$out/events.csv" >&2; fail "no robot_left event for robot $victim"; }
  [[ $event == *",robot_left,liveliness"* ]] || fail "detail is not liveliness: $event"
  [ "$(grep -c ',robot_left,' "$out/events.csv")" -eq 1 ] || fail "more than one robot_left: $(grep ',robot_left,' "$out/events.csv")"
  latency=$(json_get "$out/metrics.json" "[l['detection_latency_s'] for l in d['dds']['lost'] if l['robot_id'] == $victim][0]")
  py "import sys; sys.exit(0 if 0 <= $latency < 3 * $lease else 1)" || fail "detection latency $latency s (lease $lease s)"
  [ "$(json_get "$out/metrics.json" "len(d['dds']['lost'])")" -eq 1 ] || fail "more than one robot lost: $(json_get "$out/metrics.json" "d['dds']['lost']")"
  T_LEFT=${event%%,*}
  ok "$event; detection latency $latency s (lease $lease s)"
}

# expect_exits OUT CODE NAME...: run_scenario.sh reported exit CODE for each NAME.
expect_exits() {
  local out=$1 code=$2 name
  shift 2
  for name in "$@"; do
    [ "$(exit_of "$out" "$name")" = "$code" ] || fail "$name: exit '$(exit_of "$out" "$name")', expected $code"
  done
}

# no_stray OUT...: no node process of these runs is left.
no_stray() {
  local out stray=""
  for out in "$@"; do stray+=$(live_node_pids "$out"); done
  [ -z "$stray" ] || fail "node processes still running: $stray"
}
