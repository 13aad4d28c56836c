#!/usr/bin/env bash
# Pacing benchmark: how closely a `run_scenario.sh --pace X` run follows the
# wall clock. For each X, one lockstep run of SCENARIO (default: Fig. 4 cut to
# 20 s of sim time) paced at X, and one unpaced run as the baseline; prints
#   pace X: stepping W s for D s of sim time: W / (D / X) = R (unpaced U s)
# where W is the world's own stepping wall time (metrics.json timing.wall_s).
# R = 1 means sim time kept exactly X times the wall clock; R > 1 that the
# run could not keep up with X (it is then as fast as unpaced); R < 1 cannot
# happen (sim time never runs ahead). Also checks each paced run's
# trajectory.csv against the unpaced one (the pace must not change it).
# Results as JSON lines to $RESULTS/pace.jsonl (bench/run_all.sh, report.py).
# Usage: bench/pace_bench.sh [SCENARIO] [PACES (default "1 10 100")]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}
results=${RESULTS:-/tmp/formation_bench_results}
py=/usr/bin/python3
mkdir -p "$results"
tmp=$(mktemp -d /tmp/formation_pace_bench.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
scenario=${1:-}
if [ -z "$scenario" ]; then
  scenario=$tmp/fig4_obstacle_alpha1_20s.yaml
  sed "s/^duration_s: .*/duration_s: 20.0/" "$root/scenarios/fig4_obstacle_alpha1.yaml" >"$scenario"
fi
paces=${2:-1 10 100}

run() {  # run OUT [--pace X]
  local out=$1
  shift
  BUILD_DIR=$build "$root/launch_scripts/run_scenario.sh" "$scenario" --out "$out" --no-plots "$@" >"$out.log" 2>&1 ||
    { tail -5 "$out.log" >&2; echo "pace_bench: run_scenario.sh $* failed" >&2; exit 1; }
}
run "$tmp/unpaced"
for x in $paces; do
  run "$tmp/pace_$x" --pace "$x"
  "$py" - "$scenario" "$tmp/pace_$x" "$tmp/unpaced" "$x" >>"$results/pace.jsonl" <<'PY'
import filecmp, json, sys, yaml
scenario, out, base, pace = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
duration = yaml.safe_load(open(scenario))["duration_s"]
wall = json.load(open(out + "/metrics.json"))["timing"]["wall_s"]
unpaced = json.load(open(base + "/metrics.json"))["timing"]["wall_s"]
print(json.dumps({"scenario": scenario.split("/")[-1], "pace": pace, "duration_s": duration,
                  "stepping_wall_s": wall, "target_wall_s": duration / pace,
                  "ratio": wall / (duration / pace), "unpaced_wall_s": unpaced,
                  "trajectory_same_as_unpaced": filecmp.cmp(out + "/trajectory.csv", base + "/trajectory.csv",
                                                            shallow=False)}))
PY
  tail -1 "$results/pace.jsonl" | "$py" -c "
import json, sys
r = json.loads(sys.stdin.read())
print(f\"pace {r['pace']:g}: stepping {r['stepping_wall_s']:.3f} s for {r['duration_s']:g} s of sim time: \"
      f\"{r['stepping_wall_s']:.3f} / ({r['duration_s']:g} / {r['pace']:g}) = {r['ratio']:.3f} \"
      f\"(unpaced {r['unpaced_wall_s']:.3f} s; trajectory {'identical' if r['trajectory_same_as_unpaced'] else 'DIFFERENT'})\")"
done
