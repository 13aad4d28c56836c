#!/usr/bin/env bash
# What a crash leaves (docs/faults.md, "Crash records"), lockstep, five
# robots, lease 0.5 s, the world stopped at about 5 simulated seconds:
#   kill    SIGKILL of the world: RUN_DIR.partial/ (no status.json, so
#           never mistaken for a finished run) with scenario.yaml and the
#           CSV files cut where the last stdio buffer ended (every complete
#           line a well-formed row, none past the kill), and RUN_DIR.logs/
#           with every process's log and the pids; no RUN_DIR. The robots log
#           "world_node lost"; run_scenario.sh says "world: exit 137".
#   over    the same with a completed older run at RUN_DIR (run_scenario.sh
#           --force): that one is left exactly as it was (same inode, same files, status complete), the
#           crashed run beside it as RUN_DIR.partial/.
#   term    SIGTERM of the world: it cleans up: RUN_DIR with status.json
#           {"status": "failed", "reason": "interrupted by a signal"},
#           logs in RUN_DIR/logs, no RUN_DIR.partial.
# Usage: test_crash_record.sh kill|over|term
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
mode=${1:?usage: test_crash_record.sh kill|over|term}
[[ $mode =~ ^(kill|over|term)$ ]] || fail "mode must be kill, over or term (got '$mode')"
TEST_ARGS=$mode
# kill_robot_n5 cut to 60 s: the world is stopped at 5 s; only the older
# complete run of mode "over" runs to the end, and its length is not what
# that mode checks. (Not shorter: a crashed run's rows must end before
# 40 s, below, which a run that went on to its end would break.)
scenario=$(cut_scenario "$IT_SCENARIOS/kill_robot_n5.yaml" 60.0)
out=$WORK/run
lease=0.5
n=$(scenario_get "$scenario" "len(s['robots'])")
stop_time=5

if [ "$mode" = over ]; then
  run_mp "$scenario" "$out" --lease "$lease"
  expect_complete "$out"
  old_inode=$(stat -c %i "$out")
  (cd "$out" && find . -type f | sort | xargs sha256sum) >"$WORK/old.sums"
  log "an older complete run at $out (inode $old_inode, $(wc -l <"$WORK/old.sums") files)"
fi

# Mode over runs into the older run's directory: --force (without it
# run_scenario.sh refuses, exit 2, nothing started).
force=(); [ "$mode" = over ] && force=(--force)
start_run "$scenario" "$out" --lease "$lease" "${force[@]}"
wait_for_rows "$out" "$(rows_at "$scenario" "$stop_time")" 60
pid=$(pid_of "$out" world)
signal=KILL
[ "$mode" = term ] && signal=TERM
kill -"$signal" "$pid"
log "sent SIG$signal to the world (pid $pid)"
wait_run
check "run_scenario.sh exits non-zero and reports the world's end"
[ "$RC" -ne 0 ] || fail "run_scenario.sh exited 0"
expected_rc=137
[ "$mode" = term ] && expected_rc=130
grep -q "world: exit $expected_rc" "$out.out" || fail "no 'world: exit $expected_rc' in: $(grep 'world:' "$out.out")"
ok "exit $RC; $(grep -o 'world: exit [0-9]*' "$out.out")"
no_stray "$out"

if [ "$mode" = term ]; then
  check "RUN_DIR marked failed with the reason; no RUN_DIR.partial; logs inside"
  [ ! -e "$out.partial" ] || fail "$out.partial left"
  [ "$(status_of "$out")" = failed ] || fail "status $(status_of "$out")"
  reason=$(json_get "$out/status.json" "d.get('reason', '')")
  [[ $reason == *interrupted* ]] || fail "reason: '$reason'"
  [ -f "$out/logs/world.log" ] && [ -f "$out/logs/pids" ] || fail "no logs in $out/logs"
  grep -q "interrupted by a signal" "$out/logs/world.log" || fail "the world's log does not say it was interrupted"
  ok "status failed: $reason; logs in $out/logs"
  exit 0
fi

check "the crashed run is RUN_DIR.partial/ whose status.json still says running, by the dead world; logs in RUN_DIR.logs/"
[ -d "$out.partial" ] || fail "no $out.partial"
[ -f "$out.partial/status.json" ] || fail "$out.partial has no status.json"
[ "$(json_get "$out.partial/status.json" "d['status']")" = running ] || fail "$out.partial/status.json: $(cat "$out.partial/status.json")"
writer=$(json_get "$out.partial/status.json" "d['pid']")
grep -q "^world $writer\$" "$out.logs/pids" || fail "status.json names pid $writer, not the world's ($(grep '^world ' "$out.logs/pids"))"
! kill -0 "$writer" 2>/dev/null || fail "the writer $writer named by status.json is still alive"
for f in scenario.yaml trajectory.csv events.csv; do [ -f "$out.partial/$f" ] || fail "no $f in $out.partial"; done
cmp -s "$scenario" "$out.partial/scenario.yaml" || fail "$out.partial/scenario.yaml is not the scenario"
[ -f "$out.logs/pids" ] || fail "no $out.logs/pids"
for name in world planner $(seq -f "robot_%g" 1 "$n"); do
  grep -q "^$name [0-9]" "$out.logs/pids" || fail "$name not in $out.logs/pids"
  [ -s "$out.logs/$name.log" ] || fail "empty or missing $out.logs/$name.log"
done
for i in $(seq 1 "$n"); do
  grep -q "world_node lost" "$out.logs/robot_$i.log" || fail "robot_$i's log does not say the world was lost"
done
ok "$(ls "$out.partial" | tr '\n' ' ')+ logs of world, planner, $n robots"

check "trajectory.csv of the crashed run: the header, then well-formed rows up to the kill (the last one may be cut)"
py "
import csv, sys
lines = open('$out.partial/trajectory.csv').read().split('\n')
header = lines[0].split(',')
assert header[0] == 'time_s' and header[1] == 'robot_id', header
cut = lines[-1] != ''  # the file does not end with a newline: the last row is cut
body = [l for l in lines[1:-1]]
times = []
for l in body:
    f = l.split(',')
    assert len(f) == len(header), f'{len(f)} fields, header has {len(header)}: {l}'
    times.append(float(f[0]))
assert times == sorted(times), 'time not increasing'
assert 0 < len(times), 'no complete row'
assert times[-1] >= $stop_time - 1 and times[-1] < 40, times[-1]
print(f'  {len(body)} complete rows up to t = {times[-1]} s' + (f', then a cut row of {len(lines[-1])} bytes' if cut else ''))
" || fail "trajectory.csv of $out.partial"
ok "readable"

if [ "$mode" = over ]; then
  check "the older complete run at RUN_DIR is untouched"
  [ "$(stat -c %i "$out")" = "$old_inode" ] || fail "$out was replaced"
  (cd "$out" && find . -type f | sort | xargs sha256sum) >"$WORK/new.sums"
  diff "$WORK/old.sums" "$WORK/new.sums" >&2 || fail "files of the older run changed"
  [ "$(status_of "$out")" = complete ] || fail "older run status $(status_of "$out")"
  ok "same inode $old_inode, same $(wc -l <"$WORK/new.sums") files, status complete"
else
  check "no RUN_DIR"
  [ ! -e "$out" ] || fail "$out exists (status $(status_of "$out"))"
  ok "absent"
fi
