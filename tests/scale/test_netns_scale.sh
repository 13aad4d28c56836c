#!/usr/bin/env bash
# A large team spread over several "hosts" by run_scenario.sh --netns: network
# namespaces joined by veth pairs to a bridge in a switch namespace,
# addresses 10.78.0.1..M/24 inside the namespaces only (nothing is added to
# the host's own network namespace). Each namespace has its own participant
# indices, so the run is not bounded by the indices of one domain on one
# address (at most 120 indices: higher ones would take the next domain's
# ports; formation_launch plan / docs/launcher.md).
#   test_netns_scale.sh [ROBOTS (default 192)] [EXCHANGE (default relay)] [HOSTS (default 3)]
# N robots on a circle (the benchmark family, formation_sim_bench
# --write-scenario), lockstep (paced to about 10 s of stepping), STEPS samples
# (env, default 30): the run must
# complete with trajectory.csv and events.csv byte-identical to
# formation_sim's, the robots in equal blocks in the namespaces (counted in
# each namespace while the run steps) and the world and the planner in the
# first. The exchange is proven, not assumed (relay and direct write the same
# bytes): metrics.json dds.exchange, each robot's "ready: ... exchange X"
# line, the discovery run_scenario.sh chose (hub for relay, mesh for direct)
# and, from formation_spy list in the first namespace while the run steps,
# every robot's tick reader and, with relay, not one robot_output reader on
# any robot (with direct every robot reads its peers' outputs).
# Everything is removed on exit.
# Skipped (exit 77) without root / CAP_NET_ADMIN / iproute2; fails instead
# with FORMATION_REQUIRE_ALL=1 (tests/prerequisites.sh).
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
# shellcheck source=../prerequisites.sh
source "$(dirname "${BASH_SOURCE[0]}")/../prerequisites.sh"
skip() { missing_prerequisite "$@"; }
robots=${1:-192} exchange=${2:-relay} n_hosts=${3:-3}
steps=${STEPS:-30}
# formation_spy listens SPY_S seconds for every robot's endpoints: a
# newcomer to a domain of 194 busy participants needs longer than one of 8.
spy_s=${SPY_S:-$((robots > 16 ? 20 : 4))}
# Paced (the same output: lockstep) so that the run steps long enough, 2.5
# spy_s (10 s for 4 s), for the processes to be counted in their namespaces
# and for formation_spy to listen while it steps.
pace=$(awk -v s="$steps" -v l="$spy_s" 'BEGIN { printf "%g", s / 100 / (2.5 * l) }')
# The per-step topics' liveliness lease: 10 s, not the default 1 s. With 194
# processes starting on two busy cores, liveliness was seen to lapse before
# the first step: a robot's writer, silent while the world waited for the
# others (the world then dropped that robot at step 1: the run complete but
# one robot short), and with 3 s the world's obstacle writer, as seen by the
# planner, which then left before 54 robots had its mission.
lease=${LEASE:-10}
# Start-up time-out: 150 s for a team beyond one host's worth (a start-up of
# more than 60 s was seen for 194 processes on the loaded machine), else 30 s.
startup=30; [ "$robots" -le 64 ] || startup=150
BENCH=$BUILD_DIR/bench/formation_sim_bench
[ -x "$BENCH" ] || fail "missing $BENCH (build with -DFORMATION_BUILD_BENCH=ON or tests on)"
[ "$(id -u)" -eq 0 ] || skip "needs root (CAP_NET_ADMIN) to create network namespaces"
command -v ip >/dev/null || skip "no 'ip' command (iproute2)"

# shellcheck source=../netns_hosts.sh
source "$(dirname "${BASH_SOURCE[0]}")/../netns_hosts.sh"
netns_remove_stale fsc
host_names=()
for i in $(seq 1 "$n_hosts"); do host_names+=("h$i"); done
netns_hosts "fsc$$" 10.78.0 "${host_names[@]}"
hosts=("${NETNS_HOSTS[@]}")

scenario=$WORK/circle_n$robots.yaml
duration=$(awk -v s="$steps" 'BEGIN { printf "%.2f", s / 100 }')
"$BENCH" --robots "$robots" --seconds "$duration" --write-scenario "$scenario" || fail "write-scenario"
"$SIM" "$scenario" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 || fail "formation_sim failed"

check "$robots robots ($exchange) over $n_hosts namespaces: every process where the plan puts it"
netns_list=$(IFS=,; echo "${hosts[*]}")
ex=(); [ "$exchange" = direct ] || ex=(--exchange "$exchange")
bg "$WORK/run.out" "$RUN_SCENARIO" "$scenario" --netns "$netns_list" "${ex[@]}" --out "$WORK/run" \
  --no-plots --startup-timeout "$startup" --timeout $((startup + 50)) --pace "$pace" --lease "$lease"
run=$BG
# Once every robot is ready the world steps: count the processes in each namespace then.
for _ in $(seq 1 1600); do
  grep -q "robots and the planner are ready" "$WORK/run.logs/world.log" 2>/dev/null && break
  kill -0 "$run" 2>/dev/null || break
  sleep 0.1
done
per_host=$(( (robots + n_hosts - 1) / n_hosts ))
# prog_of PID: PROG = the program a process runs (its first argument; bash
# builtins only: 194 forks would outlast the run).
prog_of() { PROG=""; { IFS= read -r -d '' PROG <"/proc/$1/cmdline"; } 2>/dev/null || true; }
counts=""
for i in "${!hosts[@]}"; do
  c=0 w=0
  for pid in $(ip netns pids "${hosts[$i]}"); do
    prog_of "$pid"
    case "${PROG##*/}" in
      robot_node) c=$((c + 1)) ;;
      world_node|planner_node) w=$((w + 1)) ;;
    esac
  done
  counts+="$c "
  want=$(( robots - i * per_host )); [ "$want" -le "$per_host" ] || want=$per_host
  [ "$want" -ge 0 ] || want=0
  want_w=0; [ "$i" -eq 0 ] && want_w=2
  [ "$c" -eq "$want" ] && [ "$w" -eq "$want_w" ] || {
    tail -n 5 "$WORK/run.out" >&2
    fail "namespace ${hosts[$i]}: $c robot_node and $w world/planner processes (want $want and $want_w)"
  }
done
ok "robot_node processes per namespace: $counts(world and planner in ${hosts[0]})"

check "formation_spy list in ${hosts[0]}: every robot's tick reader; robot_output readers on robots only with direct"
domain=$(sed -nE 's/^run_scenario: .* on DDS domain ([0-9]+).*/\1/p' "$WORK/run.out")
[ -n "$domain" ] || fail "no domain line in run_scenario.sh's output: $(head -3 "$WORK/run.out")"
# The configuration run_scenario.sh gives a world-side process (launch.xml):
# the first namespace's interface, every host's address probed, a free index.
max_index=$((per_host + 2 + 8)); [ "$max_index" -le 119 ] || max_index=119
ip netns exec "${hosts[0]}" env CYCLONEDDS_URI="file://$SRC/transport/config/launch.xml" \
  FORMATION_DDS_INTERFACE=fc0 FORMATION_DDS_INDEX=auto FORMATION_DDS_MAX_INDEX="$max_index" \
  FORMATION_DDS_PEERS="$(IFS=,; echo "${NETNS_ADDRS[*]}")" FORMATION_DDS_TOPICS=true \
  "$SPY" list --json --domain "$domain" --timeout "$spy_s" >"$WORK/list.json" 2>"$WORK/list.err" ||
  fail "formation_spy list exited $?: $(head -c 1000 "$WORK/list.err")"
kill -0 "$run" 2>/dev/null || fail "the run ended before formation_spy list did: what it saw may be a partial team"
py "
import json, sys
d = json.load(open('$WORK/list.json'))
robots, exchange = $robots, '$exchange'
procs = {p['key']: p['process'] for p in d['participants']}
n_robots = sum(1 for v in procs.values() if v == 'robot_node')
def readers(topic):
    for t in d['topics']:
        if t['name'] == topic:
            return [r for r in t['readers'] if procs.get(r['participant_key']) == 'robot_node']
    return []
tick = {r['participant_key'] for r in readers('formation/world_tick')}
output = {r['participant_key'] for r in readers('formation/robot_output')}
print(f'  {n_robots} robot_node participants, {len(tick)} with a tick reader, {len(output)} with a robot_output reader')
assert n_robots == robots and len(tick) == robots, 'formation_spy did not see every robot and its tick reader'
if exchange == 'relay':
    assert not output, 'relay: robots read robot_output'
else:
    assert len(output) == robots, 'direct: a robot without a robot_output reader'
" || fail "formation_spy list: not the endpoints of a $exchange run ($(wc -c <"$WORK/list.json") bytes of list.json)"
ok "the robots' readers are those of a $exchange run"

check "the run completes; trajectory.csv and events.csv byte-identical to formation_sim"
wait_pid "$run" $((startup + 60))
expect_rc 0 "$RC" "run_scenario.sh --netns"
log "$(grep -E '^run_scenario: .* on DDS domain' "$WORK/run.out")"
run_complete "$WORK/run"
same_file "$WORK/run/trajectory.csv" "$WORK/sim/trajectory.csv" "trajectory.csv vs formation_sim"
same_file "$WORK/run/events.csv" "$WORK/sim/events.csv" "events.csv vs formation_sim"
rows=$(($(wc -l <"$WORK/run/trajectory.csv") - 1))
[ "$rows" -eq $((robots * (steps + 1))) ] || fail "trajectory.csv has $rows rows, want $robots x $((steps + 1)) (samples 0 to $steps)"
ok "$rows rows ($robots robots x $((steps + 1)) samples), the same bytes as formation_sim"

check "the run used the $exchange exchange: metrics.json, every robot's ready line, the discovery"
py "
import json
x = json.load(open('$WORK/run/metrics.json'))['dds']['exchange']
assert x == '$exchange', x
" || fail "metrics.json dds.exchange is not $exchange"
ready=$(cat "$WORK"/run/logs/robot_*.log | grep -c "ready: .* exchange $exchange\$" || true)
[ "$ready" -eq "$robots" ] || fail "$ready of $robots robots logged 'ready: ... exchange $exchange'"
want_discovery=mesh; [ "$exchange" = relay ] && want_discovery=hub
line=$(grep -E '^run_scenario: .* on DDS domain' "$WORK/run.out")
if [ "$want_discovery" = hub ]; then
  [[ "$line" == *", discovery hub,"* ]] || fail "not discovery hub: $line"
else
  [[ "$line" != *", discovery "* ]] || fail "not discovery mesh: $line"
fi
ok "dds.exchange $exchange, $ready robots ready with exchange $exchange, discovery $want_discovery"
