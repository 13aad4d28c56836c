#!/usr/bin/env bash
# The main job: installs, builds, and runs the paper's scenarios, writing a
# run directory with metrics and plots for each under runs/paper/.
# Usage: launch_scripts/run_paper.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$root/runs/paper}
"$root/launch_scripts/build.sh"
build_dir=${BUILD_DIR:-$root/build}
mkdir -p "$out"
scenarios=(fig2_n3_alpha1 fig2_n4_alpha1 fixed_centre_alpha3 fig3_swarm_alpha1 swarm_alpha3 fig4_obstacle_alpha1)
for name in "${scenarios[@]}"; do
  "$build_dir/sim/formation_sim" "$root/scenarios/$name.yaml" --out "$out/$name"
done
echo
echo "Plots:"
ls -1 "$out"/*/plots/*.png 2>/dev/null || echo "  (none: see the warnings above)"
