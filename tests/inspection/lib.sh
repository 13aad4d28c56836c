# Shared helpers of the formation_spy tests (sourced by every test_*.sh).
# Environment: BUILD_DIR (default <source>/build): formation_spy, the nodes and
# formation_sim. KEEP_WORK=1 keeps the work directory of a passing test too.
set -euo pipefail

SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
export BUILD_DIR=${BUILD_DIR:-$SRC/build}
RUN_SCENARIO=$SRC/launch_scripts/run_scenario.sh
SPY=$BUILD_DIR/tools/formation_spy/formation_spy
SIM=$BUILD_DIR/sim/formation_sim
LAUNCH=$BUILD_DIR/launcher/formation_launch
SCENARIOS=$SRC/scenarios
LOOPBACK_XML=$SRC/transport/config/loopback.xml
# A test that does not use formation_spy sets LIB_WITHOUT_SPY=1 before sourcing this.
needed=("$SIM" "$LAUNCH" "$BUILD_DIR/world_node/world_node" "$BUILD_DIR/robot_node/robot_node" \
        "$BUILD_DIR/planner_node/planner_node")
[ "${LIB_WITHOUT_SPY:-0}" = 1 ] || needed+=("$SPY")
for b in "${needed[@]}"; do
  [ -x "$b" ] || { echo "FAIL: missing $b (build with -DFORMATION_BUILD_DDS=ON)" >&2; exit 1; }
done
WORK=$(mktemp -d "${TMPDIR:-/tmp}/formation_spy_test.$(basename "$0" .sh).XXXXXX")
T0=$(date +%s.%N)

log() { echo "[$(awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%6.2f", b - a }') s] $*"; }
check() { echo "CHECK: $*"; }
ok() { echo "  ok: $*"; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
py() { /usr/bin/python3 -c "$@"; }

# Background processes this test started (killed by pid on exit, never by name).
BG_PIDS=()
bg() {  # bg LOGFILE COMMAND...: starts COMMAND in the background, sets BG (its pid)
  local logfile=$1
  shift
  env --default-signal=INT "$@" >"$logfile" 2>&1 &
  BG=$!
  BG_PIDS+=("$BG")
}

# sweep_run_pids: kills (SIGKILL) every node process still running of the
# runs this test started: the pids files run_scenario.sh writes
# (OUT.logs/pids, OUT/logs/pids) anywhere under $WORK, each pid checked to
# still be a node (pids are reused). A launcher that had to be SIGKILLed
# cannot stop its nodes itself.
sweep_run_pids() {
  local f name pid
  while IFS= read -r f; do
    while read -r name pid; do
      [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || continue
      tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -qE '(world|robot|planner)_node' || continue
      echo "clean-up: killing stray $name (pid $pid, $f)"
      kill -KILL "$pid" 2>/dev/null || true
    done <"$f"
  done < <(find "$WORK" -path '*logs/pids' -type f 2>/dev/null)
}

_cleanup() {
  local rc=$? pid
  trap - EXIT INT TERM
  for pid in "${BG_PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${BG_PIDS[@]}"; do
    for _ in $(seq 1 30); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  done
  sweep_run_pids
  wait 2>/dev/null || true
  if declare -F extra_cleanup >/dev/null; then extra_cleanup || true; fi
  if [ $rc -eq 0 ] && [ "${KEEP_WORK:-0}" != 1 ]; then
    rm -rf "$WORK"
  elif [ $rc -ne 77 ]; then
    echo "work directory kept: $WORK"
  else
    rm -rf "$WORK"
  fi
  case $rc in
    0) echo "PASS: $(basename "$0" .sh) (${SECONDS} s)" ;;
    77) echo "SKIPPED: $(basename "$0" .sh)" ;;
    *) echo "FAILED (exit $rc): $(basename "$0" .sh)" ;;
  esac
  exit $rc
}
trap _cleanup EXIT
trap 'echo "interrupted" >&2; exit 143' INT TERM

# take_domain VAR: a free DDS domain in VAR, locked as every run locks its
# domain (formation_launch lock-domain holds it while this shell holds the
# pipe: until this test exits).
take_domain() {
  local fd d
  exec {fd}< <(exec "$LAUNCH" lock-domain)
  read -r -u "$fd" d || fail "no free DDS domain"
  printf -v "$1" '%s' "$d"
}

# wait_pid PID TIMEOUT_S: waits for a background process; sets RC (its exit
# code), fails the test if it is still running after TIMEOUT_S.
wait_pid() {
  local pid=$1 timeout=$2
  for _ in $(seq 1 $((timeout * 20))); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.05
  done
  kill -0 "$pid" 2>/dev/null && fail "process $pid still running after $timeout s"
  RC=0
  wait "$pid" || RC=$?
}

# expect_rc WANT RC WHAT
expect_rc() {
  [ "$2" -eq "$1" ] || fail "$3: exit $2, expected $1"
}

# same_file A B WHAT
same_file() {
  local a=$1 b=$2 what=$3
  [ -f "$a" ] || fail "$what: missing $a"
  [ -f "$b" ] || fail "$what: missing $b"
  if cmp -s "$a" "$b"; then
    ok "$what: byte-identical ($(wc -l <"$a") lines)"
  else
    echo "$what differs: $(cmp "$a" "$b" 2>&1 | head -1)" >&2
    diff "$a" "$b" | head -20 >&2 || true
    fail "$what is not byte-identical"
  fi
}

# run_complete OUT: the run directory OUT is complete.
run_complete() {
  [ -f "$1/status.json" ] || fail "no $1/status.json"
  [ "$(py "import json; print(json.load(open('$1/status.json'))['status'])")" = complete ] ||
    fail "run $1 is not complete: $(cat "$1/status.json")"
}
