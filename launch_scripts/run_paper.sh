#!/usr/bin/env bash
# The main job: installs what is missing, builds, and reproduces the paper.
#   - the integrated three-layer system (Figs. 7-9) as a multi-process run:
#     one robot_node per robot, a world_node and a planner_node over DDS;
#   - the navigation-layer figures (Figs. 2-4) and the tracker (Fig. 5) in
#     the single-process simulator, plus the integrated scheme as printed
#     for comparison.
# Every run directory (metrics.json, trajectory.csv, plots/*.png) goes
# under OUT_DIR (default runs/paper/).
# Usage: launch_scripts/run_paper.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$root/runs/paper}
# Builds only the programs it runs and the launcher (no tests, fuzzers, benchmarks or
# tools): a few minutes on a fresh 2-core machine.
"$root/launch_scripts/build.sh" --target formation_sim --target world_node \
  --target robot_node --target planner_node --target formation_launch
build_dir=${BUILD_DIR:-$root/build}
export BUILD_DIR=$build_dir
mkdir -p "$out"

echo "== Figs. 7-9: integrated system, one process per robot (lockstep over DDS)"
"$root/launch_scripts/run_scenario.sh" "$root/scenarios/integrated_alpha3_obstacle.yaml" \
  --out "$out/integrated_alpha3_obstacle" --force

echo "== Figs. 2-5 and the printed integrated scheme: single-process simulator"
for name in fig2_n3_alpha1 fig2_n4_alpha1 fixed_centre_alpha3 fig3_swarm_alpha1 swarm_alpha3 \
            fig4_obstacle_alpha1 point_stabilisation forward_tracking fig5_reverse_tracking \
            integrated_alpha3_obstacle_paper integrated_alpha3_malfunction; do
  "$build_dir/sim/formation_sim" "$root/scenarios/$name.yaml" --out "$out/$name" --quiet
  echo "  $name -> $out/$name"
done

echo
echo "Plots:"
ls -1 "$out"/*/plots/*.png 2>/dev/null || echo "  (none: see the warnings above)"
