# Scenarios of the Python-law tests over DDS (test_law_equivalence.sh,
# test_law_failure.sh), sourced after tests/integration/lib.sh (py,
# IT_SCENARIOS).

# navigation_law_scenario FILE NAME LAW PARAMS: Fig. 2's four robots
# (scenarios/fig2_n4_alpha1.yaml's start), 3 s at rest about the origin,
# with navigation.law LAW and its PARAMS (a YAML flow mapping).
navigation_law_scenario() {
  cat >"$1" <<YAML
name: $2
kind: navigation
duration_s: 3.0
sample_time_s: 0.01
substeps: 5
navigation:
  law: $3
  params: $4
centre:
  position_m: [0.0, 0.0]
  law: {kind: none}
robots:
  - {id: 1, position_m: [0.0, 2.0]}
  - {id: 2, position_m: [1.0, 2.0]}
  - {id: 3, position_m: [2.0, 0.0]}
  - {id: 4, position_m: [0.0, 1.0]}
YAML
}

# controller_scenario FILE NAME DURATION_S HOLD_S CONTROLLER PARAMS: the
# integration tests' integrated_backstepping_short.yaml cut to DURATION_S
# with a hold of HOLD_S, its tracking controller CONTROLLER with PARAMS (a
# Python dict literal).
controller_scenario() {
  py "
import yaml
s = yaml.safe_load(open('$IT_SCENARIOS/integrated_backstepping_short.yaml'))
s['name'] = '$2'
s['duration_s'] = $3
s['schedule']['hold_s'] = $4
s['tracking'] = {'controller': '$5', 'params': $6}
yaml.safe_dump(s, open('$1', 'w'), sort_keys=False)
"
}
