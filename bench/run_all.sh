#!/usr/bin/env bash
# Runs every benchmark of docs/benchmarks.md and rewrites it (tables, plots in
# docs/img/). Takes about 7 - 9.5 minutes on the 2-core reference machine (most
# of it the 33- and 65-process runs), plus bench/floor_exchanges.sh (4 minutes up to
# N = 32, minutes per run for the start-up of 65 and 97 processes) and the large-team
# benchmarks (bench/startup_bench.sh, bench/scale_bench.sh: about 5 minutes); needs a
# Release build with DDS and the benchmarks:
#
#   cmake -S . -B /tmp/build-perf -DFORMATION_BUILD_DDS=ON -DFORMATION_BUILD_BENCH=ON
#   cmake --build /tmp/build-perf -j2
#   BUILD_DIR=/tmp/build-perf bench/run_all.sh
#
# Environment: BUILD_DIR (default build/), QUICK=1 (fewer steps and
# repetitions, no 32/64-robot runs: a smoke test of the scripts in ~2 minutes).
# Results go to $RESULTS (default /tmp/formation_bench_results) as JSON lines,
# then bench/report.py writes docs/benchmarks.md from them.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}
results=${RESULTS:-/tmp/formation_bench_results}
quick=${QUICK:-0}
py=/usr/bin/python3
for b in sim/formation_sim bench/formation_sim_bench bench/formation_dds_floor sweep/formation_sweep \
         world_node/world_node robot_node/robot_node planner_node/planner_node; do
  [ -x "$build/$b" ] || { echo "run_all: missing $build/$b (build with -DFORMATION_BUILD_DDS=ON)" >&2; exit 2; }
done
rm -rf "$results"
mkdir -p "$results"
start=$(date +%s)
log() { echo "[run_all $(( $(date +%s) - start ))s] $*"; }

# Machine.
{
  echo "{\"nproc\": $(nproc), \"cpu\": \"$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')\","
  echo " \"date\": \"$(date -u +%Y-%m-%dT%H:%M:%SZ)\", \"kernel\": \"$(uname -r)\","
  echo " \"commit\": \"$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$root" diff --quiet 2>/dev/null || echo +changes)\","
  echo " \"load_at_start\": \"$(cut -d' ' -f1-3 /proc/loadavg)\","
  echo " \"isa\": \"$("$build/bench/formation_sim_bench" --robots 2 --seconds 0.01 | sed 's/.*"isa": "\([a-z0-9]*\)".*/\1/')\"}"
} >"$results/machine.json"

# A private DDS domain for the floor benchmark: the first free one from 230
# down, locked as run_scenario.sh locks its domains (held until we exit).
lockdir=${TMPDIR:-/tmp}/formation_dds_domains
mkdir -p "$lockdir"
domain=""
for d in $(seq 230 -1 120); do
  exec {lockfd}>"$lockdir/$d.lock"
  if flock -n "$lockfd"; then domain=$d; break; fi
  exec {lockfd}>&-
done
[ -n "$domain" ] || { echo "run_all: no free DDS domain" >&2; exit 2; }

# The single-process and the 4-robot measurements come first: the 33- and
# 65-process runs below leave this 2-core machine loaded for minutes.
runs=3 repeat=2; [ "$quick" = 1 ] && runs=1 repeat=1  # launches per N (floor), runs (real nodes)

# 1. The integrated paper scenario in lockstep (target: real-time factor >= 25).
log "integrated scenario, lockstep"
"$py" "$root/bench/node_bench.py" --build-dir "$build" --scenario "$root/scenarios/integrated_alpha3_obstacle.yaml" \
  --label integrated_alpha3_obstacle --repeat "$repeat" --out "$results/integrated_nodes.jsonl" >/dev/null ||
  log "integrated lockstep failed"

# 2. The single-process simulator: the integrated scenario with its default
#    output (target >= 2000x real time), and navigation teams N = 4..1000.
log "formation_sim"
tmp=$(mktemp -d /tmp/formation_bench_sim.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
reps=7; [ "$quick" = 1 ] && reps=2
for r in $(seq 1 $reps); do
  t0=$(date +%s.%N)
  "$build/sim/formation_sim" "$root/scenarios/integrated_alpha3_obstacle.yaml" --out "$tmp/int" --no-plots -q --force
  t1=$(date +%s.%N)
  "$py" - "$tmp/int/metrics.json" "$t0" "$t1" >>"$results/sim_integrated.jsonl" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
print(json.dumps({"wall_s": m["timing"]["wall_s"], "real_time_factor": m["timing"]["real_time_factor"],
                  "process_s": float(sys.argv[3]) - float(sys.argv[2])}))
PY
done
for spec in 4:60 16:30 64:10 250:2 1000:1; do
  n=${spec%%:*} s=${spec##*:}
  [ "$quick" = 1 ] && s=$("$py" -c "print(max(0.2, $s / 10))")
  for far in 0 3; do
    [ "$far" = 3 ] && [ "$n" -lt 250 ] && continue
    "$build/bench/formation_sim_bench" --robots "$n" --seconds "$s" --far-field "$far" --write-scenario "$tmp/c.yaml"
    "$build/sim/formation_sim" "$tmp/c.yaml" --out "$tmp/c" --no-plots -q --force
    "$py" - "$tmp/c/metrics.json" "$n" "$far" "$(stat -c %s "$tmp/c/trajectory.csv")" >>"$results/sim_teams.jsonl" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
n, far, size = int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
steps = round(m["duration_s"] / 0.01)
print(json.dumps({"robots": n, "far_field_m": far, "steps": steps, "wall_s": m["timing"]["wall_s"],
                  "real_time_factor": m["timing"]["real_time_factor"],
                  "robot_steps_per_s": n * steps / m["timing"]["wall_s"], "trajectory_bytes": size}))
PY
  done
done
# Core alone (no output), and the far-field option's error against the exact sums.
"$build/bench/formation_sim_bench" --robots 4,8,16,32,64,125,250,500,1000 --seconds $([ "$quick" = 1 ] && echo 0.2 || echo 1) \
  >"$results/core_teams.jsonl"
"$build/bench/formation_sim_bench" --robots 250,1000 --seconds $([ "$quick" = 1 ] && echo 0.5 || echo 5) --far-field 3 --compare \
  >"$results/far_field.jsonl"
"$build/bench/formation_sim_bench" --robots 1000 --seconds $([ "$quick" = 1 ] && echo 0.5 || echo 5) --far-field 1 --compare \
  >>"$results/far_field.jsonl"
# Larger motion: start 0.2 m inside r* (agents reach ~4 m/s).
"$build/bench/formation_sim_bench" --robots 250,1000 --seconds $([ "$quick" = 1 ] && echo 0.5 || echo 5) --far-field 3 --compare \
  --offset 0.2 >>"$results/far_field.jsonl"

# 3. The paper's alpha = 1 tuning search (Section III.B) as a sweep.
log "sweep"
sweep_cmd=("$build/sweep/formation_sweep" "$root/scenarios/fig2_n4_alpha1.yaml"
           --grid formation.k_sk=0.1:50:1 --grid formation.k_r=1:500:10 --set duration_s=5
           --out "$results/sweep_alpha1" --force)
t0=$(date +%s.%N)
"${sweep_cmd[@]}" >"$results/sweep.txt"
t1=$(date +%s.%N)
echo "{\"wall_s\": $("$py" -c "print($t1 - $t0)")}" >"$results/sweep.json"

# 4. For each N: the DDS floor (the lockstep exchange alone, with
#    waitsets and with listeners; the floor is the faster of the two) and
#      the real nodes (run_scenario.sh, lockstep), interleaved launch by
#      launch, so that both see the same state of this shared machine.
#      Steps / simulated seconds per N; the real nodes run 2 of the 3 rounds.
log "DDS floor and real nodes, interleaved"
sizes="1:6000:60 2:5000:30 4:3000:20 8:1500:10 16:2000:20 32:1000:10 64:60:1"
[ "$quick" = 1 ] && sizes="1:1220:12 2:1020:5 4:620:4 8:320:2 16:140:1"
real_n() {  # real_n N SECONDS: one run of the real nodes
  if [ "$1" = 1 ]; then  # a navigation scenario needs two robots; one robot tracking a reference
    "$py" "$root/bench/node_bench.py" --build-dir "$build" --scenario "$root/scenarios/forward_tracking.yaml" \
      --duration "$2" --label tracking_n1 --out "$results/nodes.jsonl" >/dev/null || log "real N=1 failed"
  else
    "$py" "$root/bench/node_bench.py" --build-dir "$build" --robots "$1" --seconds "$2" \
      --out "$results/nodes.jsonl" >/dev/null || log "real N=$1 failed"
  fi
}
for spec in $sizes; do
  IFS=: read -r n steps secs <<<"$spec"
  r=$runs rr=$repeat; [ "$n" -ge 32 ] && r=1 rr=1  # 33 and 65 processes on 2 cores: one round
  for round in $(seq 1 "$r"); do
    for mode in --waitsets --listeners; do
      "$build/bench/formation_dds_floor" --robots "$n" --steps "$steps" --warmup $(( steps / 10 + 10 )) \
        --runs 1 --domain "$domain" "$mode" >>"$results/dds_floor.jsonl" || log "floor N=$n $mode failed"
    done
    if [ "$round" -le "$rr" ]; then real_n "$n" "$secs"; fi
  done
done

# The floor without the peer exchange (robots read only the ticks): what
# relaying the peers' states through the world would give (docs: proposals).
for spec in 4:3000 8:1500 16:2000 32:1000; do
  n=${spec%%:*} steps=${spec##*:}
  [ "$quick" = 1 ] && steps=$(( steps / 5 + 20 ))
  "$build/bench/formation_dds_floor" --robots "$n" --steps "$steps" --warmup $(( steps / 10 + 10 )) \
    --runs 1 --domain "$domain" --no-peers --listeners >>"$results/dds_floor_no_peers.jsonl" || log "floor N=$n (no peers) failed"
done

# 4a. The floor of the direct, star and relay exchanges, N = 1 ... 96 (most of
#     it the start-up of 65 and 97 processes; QUICK: N <= 16).
log "DDS floor: direct, star and relay exchanges"
if [ "$quick" = 1 ]; then
  RESULTS=$results BUILD_DIR=$build "$root/bench/floor_exchanges.sh" "1:600 2:600 4:400 8:200 16:100" >/dev/null ||
    log "floor exchanges failed"
else
  RESULTS=$results BUILD_DIR=$build "$root/bench/floor_exchanges.sh" >/dev/null || log "floor exchanges failed"
fi

# 4b. Large teams: start-up with discovery mesh and hub side by side (the
#     floor; mesh is left out at 64 and above, where it did not start within
#     minutes), then the relay nodes against the star floor, N = 2 ... 96
#     (direct up to 32). About 5 minutes; QUICK: N <= 16.
log "large teams: start-up by discovery plan, relay nodes against the star floor"
if [ "$quick" = 1 ]; then
  BUILD_DIR=$build "$root/bench/startup_bench.sh" "8 16" "mesh hub" >"$results/startup.jsonl" || log "startup bench failed"
  RESULTS=$results BUILD_DIR=$build "$root/bench/scale_bench.sh" "2:400 8:200 16:100" >"$results/scale.md" ||
    log "scale bench failed"
else
  { BUILD_DIR=$build "$root/bench/startup_bench.sh" "16 32" "mesh hub"
    BUILD_DIR=$build "$root/bench/startup_bench.sh" "64 96" "hub"; } >"$results/startup.jsonl" ||
    log "startup bench failed"
  RESULTS=$results BUILD_DIR=$build "$root/bench/scale_bench.sh" >"$results/scale.md" || log "scale bench failed"
fi

# 4c. Pacing: --pace 1, 10, 100 against an unpaced run (Fig. 4 cut to 20 s;
#     QUICK: 5 s). About 25 s of wall time.
log "pacing"
if [ "$quick" = 1 ]; then
  sed "s/^duration_s: .*/duration_s: 5.0/" "$root/scenarios/fig4_obstacle_alpha1.yaml" >"$tmp/fig4_5s.yaml"
  RESULTS=$results BUILD_DIR=$build "$root/bench/pace_bench.sh" "$tmp/fig4_5s.yaml" "1 10" || log "pacing failed"
else
  RESULTS=$results BUILD_DIR=$build "$root/bench/pace_bench.sh" || log "pacing failed"
fi

# 5. The report.
log "laws in Python: formation_sim and one process per robot, C++ against Python"
quick_flag=()
[ "$quick" = 1 ] && quick_flag=(--quick)
BUILD_DIR=$build "$py" "$root/bench/python_laws.py" "${quick_flag[@]}" --write "$root/bench/notes/python_laws.md"

log "report"
mkdir -p "$root/docs/img"
cp "$results/sweep_alpha1/heatmap.png" "$root/docs/img/sweep_alpha1.png"
"$py" "$root/bench/report.py" "$results" "$root/docs/benchmarks.md" "$root/docs/img"
log "done: docs/benchmarks.md"
