# Your first scenario (docs/scenarios.md, "Your first scenario"): the
# repaired integrated run of the paper's Section V, with five robots instead
# of four, the centre pushed more to the east and a second obstacle on the
# way. Everything not written here comes from the file named by extends:.
#   build/sim/formation_sim examples/scenarios/first_scenario.yaml --print-scenario
#   build/sim/formation_sim examples/scenarios/first_scenario.yaml
extends: ../../scenarios/integrated_alpha3_obstacle.yaml
name: first_scenario
description: >
  integrated_alpha3_obstacle (the repaired scheme) with five robots, the
  centre force turned towards the east and a circular obstacle on the way.
duration_s: 120.0
# A mapping merges key by key: centre.position_m and law.kind stay.
centre:
  law: {force_N: [7.0, 4.0]}
# A list replaces the inherited one: the obstacle of the base is repeated.
obstacles:
  - {id: 1, shape: rectangle, centre_m: [16.0, 19.4], half_extent_m: [3.0, 3.0], influence_m: 3.0}
  - {id: 2, shape: circle, centre_m: [30.0, 16.0], radius_m: 2.0, influence_m: 3.0}
robots:
  - {id: 1, position_m: [5.0, 5.0]}
  - {id: 2, position_m: [2.0, 4.0]}
  - {id: 3, position_m: [4.0, 4.0]}
  - {id: 4, position_m: [5.0, 1.0]}
  - {id: 5, position_m: [1.0, 1.0]}
