#!/usr/bin/env bash
# A user's Python law that fails at robot 2, sample 50, over DDS: the robot
# tells the world (robot_failure) and exits 1; the world ends the run failed
# with the robot's reason, which names the robot and carries the Python
# traceback. Checked: run_scenario.sh returns (nothing hangs: the ctest
# TIMEOUT and --timeout bound it), status.json failed with formation_sim's
# reason (the same text), the robot's log and the world's log give it,
# trajectory.csv and events.csv are formation_sim's byte for byte (what was
# recorded before the failure stays). NanLaw: the existing divergence check.
# RaisingController: a tracking controller that raises, in an integrated run.
# Usage: test_law_failure.sh RaisingLaw|WrongTypeLaw|NanLaw|RaisingController [direct|relay]
source "$(dirname "${BASH_SOURCE[0]}")/../../tests/integration/lib.sh"
source "$(dirname "${BASH_SOURCE[0]}")/law_scenarios.sh"
law=${1:?usage: test_law_failure.sh RaisingLaw|WrongTypeLaw|NanLaw|RaisingController [direct|relay]}
exchange=${2:-direct}
TEST_ARGS="$law ($exchange)"
cp "$(dirname "${BASH_SOURCE[0]}")/laws/faulty_law.py" "$WORK/faulty_law.py"
cp "$(dirname "${BASH_SOURCE[0]}")/laws/faulty_controller.py" "$WORK/faulty_controller.py"
scenario=$WORK/failing_$law.yaml
# Rows kept: a navigation law failing at sample 50 computes state 51, so
# samples 0..50 are recorded; a controller's torques of sample 50 are row
# 50's, so 0..49.
samples=51
if [[ $law == *Controller ]]; then
  samples=50
  controller_scenario "$scenario" "failing_$law" 3.0 1.0 "python:faulty_controller.py:$law" \
    "{'fail_robot': 2, 'fail_step': 50}"
else
  navigation_law_scenario "$scenario" "failing_$law" "python:faulty_law.py:$law" \
    "{fail_robot: 2, fail_step: 50}"
fi

check "formation_sim: the run fails, naming robot 2"
rc=0
"$SIM" "$scenario" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 || rc=$?
[ $rc -eq 1 ] || { cat "$WORK/sim.out" >&2; fail "formation_sim exited $rc, expected 1"; }
[ "$(status_of "$WORK/sim")" = failed ] || fail "formation_sim's status is $(status_of "$WORK/sim")"
reason=$(json_get "$WORK/sim/status.json" "d['reason']")
case "$law" in
  RaisingLaw) want=("robot 2: navigation law python:" "Traceback (most recent call last)"
                    "ZeroDivisionError: the law of robot 2 divides by zero at step 50") ;;
  WrongTypeLaw) want=("robot 2: navigation law python:" "returned 'not a force' (str), not a force") ;;
  NanLaw) want=("the run diverged: robot 2, step 51") ;;
  RaisingController) want=("robot 2: tracking controller python:" "compute() at sample 50"
                           "Traceback (most recent call last)"
                           "ZeroDivisionError: the controller of robot 2 divides by zero at step 50") ;;
  *) fail "unknown law $law" ;;
esac
for w in "${want[@]}"; do [[ $reason == *"$w"* ]] || fail "formation_sim's reason lacks '$w': $reason"; done
ok "$(head -1 <<<"$reason")"

run_mp "$scenario" "$WORK/mp" --exchange "$exchange" --timeout 60
check "over DDS ($exchange): failed with formation_sim's reason, in ${ELAPSED} s"
[ "$RC" -ne 0 ] || fail "run_scenario.sh exited 0"
[ "$RC" -ne 124 ] || fail "the run hung until --timeout"
[ "$(status_of "$WORK/mp")" = failed ] || { tail -20 "$WORK/mp.out" >&2; fail "status is $(status_of "$WORK/mp")"; }
mp_reason=$(json_get "$WORK/mp/status.json" "d['reason']")
[ "$mp_reason" = "$reason" ] || { tail -20 "$WORK/mp.out" >&2; fail "reason: $mp_reason"; }
ok "same reason"
check "the world's log names the robot, robot 2's log has the reason"
first=$(head -1 <<<"$reason")
grep -qF "[world] error: $first" "$WORK/mp/logs/world.log" || fail "world.log does not give the reason"
if [ "$law" != NanLaw ]; then
  grep -qF "[world] error: robot 2 failed at sample 50" "$WORK/mp/logs/world.log" || fail "world.log does not name robot 2"
  grep -qF "[robot_2] error: $first" "$WORK/mp/logs/robot_2.log" || fail "robot_2.log does not give the reason"
  grep -qF "${want[-1]}" "$WORK/mp/logs/robot_2.log" || fail "robot_2.log lacks '${want[-1]}'"
  [ "$(exit_of "$WORK/mp" robot_2)" = 1 ] || fail "robot_2 exited $(exit_of "$WORK/mp" robot_2), expected 1"
fi
ok "logged"
check "what was recorded before the failure is formation_sim's, byte for byte"
for f in trajectory.csv events.csv; do same_file "$WORK/sim/$f" "$WORK/mp/$f" "$f"; done
[ "$(($(wc -l <"$WORK/mp/trajectory.csv") - 1))" -eq $((samples * 4)) ] ||
  fail "$(($(wc -l <"$WORK/mp/trajectory.csv") - 1)) rows, expected samples 0..$((samples - 1)) of 4 robots"
ok "$((samples * 4)) rows"
check "no process of the run is left"
[ -z "$(live_node_pids "$WORK/mp")" ] || fail "still running: $(live_node_pids "$WORK/mp")"
ok "none"
