#!/usr/bin/env bash
# Runs a scenario as a multi-process system: one world_node, one
# planner_node and one robot_node per robot, talking over Cyclone DDS on a
# private domain over loopback. Builds nothing (see launch_scripts/build.sh).
#
# Usage: launch_scripts/run_scenario.sh SCENARIO [options]
#   --out DIR           run directory (default runs/<scenario file name>)
#   --realtime          pace by the wall clock (default: lockstep, deterministic)
#   --domain N          DDS domain id (default: the first free one from 1 up)
#   --lease S           liveliness lease [s] (default 1)
#   --startup-timeout S how long processes wait for each other (default 30)
#   --no-plots          skip the plots
#   --log-level L       trace, debug, info, warn, error (default info)
#   --only LIST         start only these processes on this host, e.g.
#                       world,planner,robot_1 (the others run elsewhere or
#                       not at all; default: all)
#   -h, --help          this text
# Environment: BUILD_DIR (default build/), CYCLONEDDS_URI (default: a
# loopback-only configuration made by the nodes themselves).
#
# The run directory gets logs/ with one log per process and pids (name pid),
# written as the processes start, in DIR.logs/ while the run is going on.
# Ctrl-C (or any failure) stops exactly the processes this script started.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$root/build}

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; }
die() { echo "run_scenario: $*" >&2; exit 2; }

scenario="" out="" domain="" realtime=0 lease=1 startup=30 plots=1 log_level=info only=""
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --realtime) realtime=1; shift ;;
    --domain) domain=${2:?--domain needs a number}; shift 2 ;;
    --lease) lease=${2:?--lease needs seconds}; shift 2 ;;
    --startup-timeout) startup=${2:?--startup-timeout needs seconds}; shift 2 ;;
    --no-plots) plots=0; shift ;;
    --log-level) log_level=${2:?--log-level needs a level}; shift 2 ;;
    --only) only=${2:?--only needs a list}; shift 2 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) [ -z "$scenario" ] || die "one scenario only (got '$scenario' and '$1')"; scenario=$1; shift ;;
  esac
done
[ -n "$scenario" ] || { usage >&2; exit 2; }
[ -f "$scenario" ] || die "no such scenario file: $scenario"
for b in world_node planner_node robot_node; do
  [ -x "$build_dir/$b/$b" ] || die "missing $build_dir/$b/$b: build first (launch_scripts/build.sh)"
done
name=$(basename "$scenario" .yaml)
out=${out:-$root/runs/$name}

# A bad scenario is rejected before anything is created or started:
# world_node --check prints FILE:LINE:COLUMN: KEY: problem.
"$build_dir/world_node/world_node" "$scenario" --check --log-level "$log_level" ||
  die "bad scenario: $scenario (nothing started)"

# Robot ids from the (valid) scenario.
mapfile -t ids < <(/usr/bin/python3 - "$scenario" <<'PY'
import sys, yaml
try:
    doc = yaml.safe_load(open(sys.argv[1]))
    for i, r in enumerate(doc.get("robots") or []):
        print(r.get("id", i + 1))
except Exception as e:
    print(f"run_scenario: cannot read robots from {sys.argv[1]}: {e}", file=sys.stderr)
PY
)
[ ${#ids[@]} -gt 0 ] || die "no robots in $scenario"

# A private DDS domain: the first one whose lock we can take (held until we exit).
lockdir=${TMPDIR:-/tmp}/formation_dds_domains
mkdir -p "$lockdir"
if [ -z "$domain" ]; then
  for d in $(seq 1 230); do
    exec {lockfd}>"$lockdir/$d.lock"
    if flock -n "$lockfd"; then domain=$d; break; fi
    exec {lockfd}>&-
  done
  [ -n "$domain" ] || die "no free DDS domain"
fi

logs="$out.logs"
rm -rf "$logs"
mkdir -p "$logs" "$(dirname "$out")"
# An older run directory at $out stays until the world commits this run's
# (renames $out.partial to $out): tell the two apart by the inode.
out_before=$(stat -c %i "$out" 2>/dev/null || true)
committed() { [ -d "$out" ] && [ "$(stat -c %i "$out")" != "$out_before" ]; }
# Logs go into the run directory once the world has committed it.
move_logs() {
  if committed && [ "$logs" != "$out/logs" ]; then
    rm -rf "$out/logs"
    mv "$logs" "$out/logs"
    logs="$out/logs"
  fi
}
common=(--domain "$domain" --lease "$lease" --startup-timeout "$startup" --log-level "$log_level")
rt=(); [ $realtime -eq 1 ] && rt=(--realtime)

declare -A pids=()
alive() { local n; for n in "${!pids[@]}"; do kill -0 "${pids[$n]}" 2>/dev/null && return 0; done; return 1; }
cleanup() {
  local rc=$? n
  trap - EXIT INT TERM
  # SIGTERM (the nodes leave the domain cleanly; an interrupted world marks
  # the run failed), up to 1 s to go, then SIGKILL.
  for n in "${!pids[@]}"; do kill -TERM "${pids[$n]}" 2>/dev/null || true; done
  for _ in $(seq 1 20); do alive || break; sleep 0.05; done
  for n in "${!pids[@]}"; do kill -KILL "${pids[$n]}" 2>/dev/null || true; done
  wait 2>/dev/null || true
  move_logs
  exit $rc
}
trap cleanup EXIT
trap 'echo "run_scenario: interrupted" >&2; exit 130' INT TERM

wanted() { [ -z "$only" ] || [[ ",$only," == *",$1,"* ]]; }

start() {  # start NAME COMMAND...
  local name=$1; shift
  wanted "$name" || return 0
  "$@" >"$logs/$name.log" 2>&1 &
  pids[$name]=$!
  echo "$name ${pids[$name]}" >>"$logs/pids"
}

world_args=("$scenario" --out "$out" "${common[@]}" "${rt[@]}")
[ $plots -eq 0 ] && world_args+=(--no-plots)
start world "$build_dir/world_node/world_node" "${world_args[@]}"
start planner "$build_dir/planner_node/planner_node" "$scenario" "${common[@]}"
for id in "${ids[@]}"; do
  start "robot_$id" "$build_dir/robot_node/robot_node" "$scenario" --id "$id" "${common[@]}" "${rt[@]}"
done
if [ -z "$only" ]; then
  echo "run_scenario: $name on DDS domain $domain: world, planner and ${#ids[@]} robots (logs: $logs)"
else
  echo "run_scenario: $name on DDS domain $domain: $(cut -d' ' -f1 "$logs/pids" 2>/dev/null | tr '\n' ' ')only (logs: $logs)"
fi

# The world decides the run: wait for it (or, without a local world, for
# everything), then give the others a moment.
set +e
if [ -n "${pids[world]:-}" ]; then
  wait "${pids[world]}"
  world_rc=$?
  unset 'pids[world]'
  summary=("world: exit $world_rc")
else
  world_rc=0
  summary=("world: not started here")
  for n in "${!pids[@]}"; do wait "${pids[$n]}" || world_rc=$?; done
fi
for n in planner $(printf 'robot_%s ' "${ids[@]}"); do
  pid=${pids[$n]:-}
  [ -n "$pid" ] || continue
  for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null; wait "$pid"; rc=$?
    summary+=("$n: stopped ($rc)")
  else
    wait "$pid"; rc=$?
    summary+=("$n: exit $rc")
  fi
  unset "pids[$n]"
done
set -e

move_logs
echo "run_scenario: ${summary[*]}"
if committed && [ -f "$out/status.json" ]; then
  echo "run_scenario: $(cat "$out/status.json" | tr -d '\n ') -> $out"
fi
grep -h -E "\] (warning|error):" "$logs"/*.log 2>/dev/null | head -20 || true
exit $world_rc
