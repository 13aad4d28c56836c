#!/usr/bin/env bash
# Builds the node programs (world_node, robot_node, planner_node) and
# formation_sim (and formation_launch, which run_scenario.sh runs) with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DFORMATION_SANITIZE=address,undefined) into a build directory of their
# own, for the faults.sanitized.* tests (docs/testing.md, "Sanitized
# nodes"): only these four programs and the libraries they link, not the
# tests or the tools. A later call rebuilds only what changed.
# Usage: build_sanitized.sh DIR
# Environment: SANITIZE (default address,undefined), JOBS (default nproc),
# SANITIZE_NICE (default 10: the build runs beside the timed tests).
set -euo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
dir=${1:?usage: build_sanitized.sh DIR}
generator=()
if [ ! -f "$dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
mkdir -p "$dir"
t0=$SECONDS
nice -n "${SANITIZE_NICE:-10}" cmake -S "$src" -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DFORMATION_SANITIZE="${SANITIZE:-address,undefined}" -DFORMATION_BUILD_TESTS=OFF \
  -DFORMATION_BUILD_BENCH=OFF -DFORMATION_BUILD_FUZZ=OFF -DFORMATION_BUILD_PYTHON=OFF >"$dir/configure.log" 2>&1 ||
  { cat "$dir/configure.log" >&2; echo "FAIL: configure of $dir" >&2; exit 1; }
nice -n "${SANITIZE_NICE:-10}" cmake --build "$dir" -j"${JOBS:-$(nproc)}" \
  --target world_node robot_node planner_node formation_sim formation_launch
for b in world_node/world_node robot_node/robot_node planner_node/planner_node sim/formation_sim launcher/formation_launch; do
  [ -x "$dir/$b" ] || { echo "FAIL: $dir/$b was not built" >&2; exit 1; }
done
echo "build_sanitized: $dir (-fsanitize=${SANITIZE:-address,undefined}) built in $((SECONDS - t0)) s"
