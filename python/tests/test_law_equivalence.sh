#!/usr/bin/env bash
# A navigation law written in Python, in a file outside the repository
# (copied into the test's work directory): formation_sim and a lockstep
# multi-process run (run_scenario.sh: one robot_node per robot, each with
# its embedded interpreter) write the same trajectory.csv and events.csv,
# byte for byte. The law (laws/ring_law.py) keeps a module-level counter
# and fails if another robot's law object shares its module: formation_sim
# must give every robot its own copy of the module, as the robot_nodes have.
# controller: an integrated run whose tracking controller is the Python
# examples/laws/look_ahead.py (the paper's navigation law).
# Usage: test_law_equivalence.sh navigation|integrated|controller [direct|relay]
source "$(dirname "${BASH_SOURCE[0]}")/../../tests/integration/lib.sh"
source "$(dirname "${BASH_SOURCE[0]}")/law_scenarios.sh"
kind=${1:?usage: test_law_equivalence.sh navigation|integrated|controller [direct|relay]}
exchange=${2:-direct}
TEST_ARGS="$kind ($exchange)"
LAWS=$(cd "$(dirname "${BASH_SOURCE[0]}")/laws" && pwd)
mkdir -p "$WORK/elsewhere"
cp "$LAWS/ring_law.py" "$WORK/elsewhere/my_ring_law.py"
cp "$SRC/examples/laws/look_ahead.py" "$WORK/elsewhere/my_look_ahead.py"
scenario=$WORK/python_law_$kind.yaml
case "$kind" in
  navigation)
    navigation_law_scenario "$scenario" python_law_navigation python:elsewhere/my_ring_law.py:RingLaw \
      "{radius_m: 1.2, gain_Npm: 5.0}"
    ;;
  integrated)
    # The integrated short scenario of the equivalence tests, its navigation
    # law replaced by the Python one (the paper law's formation and
    # avoidance sections go: another law refuses them).
    py "
import yaml
s = yaml.safe_load(open('$IT_SCENARIOS/integrated_alpha3_obstacle_short.yaml'))
for k in ('formation', 'avoidance'): s.pop(k, None)
s['name'] = 'python_law_integrated'
s['navigation'] = {'law': 'python:$WORK/elsewhere/my_ring_law.py:RingLaw', 'params': {'radius_m': 3.0}}
yaml.safe_dump(s, open('$scenario', 'w'), sort_keys=False)
"
    ;;
  controller)
    # With the Python controller, cut to a 2 s hold and two batches.
    controller_scenario "$scenario" python_controller_integrated 8.0 2.0 \
      python:elsewhere/my_look_ahead.py:LookAhead "{'look_ahead_m': 0.3, 'omega_n_radps': 2.0}"
    ;;
  *) fail "kind must be navigation, integrated or controller" ;;
esac

check "formation_sim runs the Python law (one module copy per robot)"
run_sim "$scenario" "$WORK/sim"
[ "$(status_of "$WORK/sim")" = complete ] || fail "formation_sim's status is $(status_of "$WORK/sim")"
ok "complete"
run_mp "$scenario" "$WORK/mp" --exchange "$exchange"
expect_complete "$WORK/mp"
check "multi-process output == single-process output (byte for byte)"
for f in trajectory.csv events.csv; do same_file "$WORK/sim/$f" "$WORK/mp/$f" "$f"; done
# The agents for a navigation law, the robots for a controller.
if [ "$kind" = controller ]; then what=robot x=x_m y=y_m; else what=agent x=nav_x_m y=nav_y_m; fi
check "the law moved the ${what}s (not a run at rest)"
py "
import csv, math, sys
rows = list(csv.DictReader(open('$WORK/sim/trajectory.csv')))
first = {r['robot_id']: r for r in rows if float(r['time_s']) == 0.0}
last = {r['robot_id']: r for r in rows}
moved = min(math.hypot(float(last[i]['$x']) - float(first[i]['$x']),
                       float(last[i]['$y']) - float(first[i]['$y'])) for i in first)
print(f'  least distance moved by a $what: {moved:.3f} m')
sys.exit(0 if moved > 0.05 else 1)
" || fail "a $what did not move"
ok "moved"
check "every robot_node exited 0"
for n in $(scenario_get "$scenario" "' '.join('robot_%d' % r['id'] for r in s['robots'])"); do
  [ "$(exit_of "$WORK/mp" "$n")" = 0 ] || fail "$n exited $(exit_of "$WORK/mp" "$n")"
done
ok "all exit 0"
