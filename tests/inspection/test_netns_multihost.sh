#!/usr/bin/env bash
# A run spread over three "hosts": network namespaces joined by veth pairs to a
# bridge in a fourth (switch) namespace, addresses 10.77.0.1-3/24 inside the
# namespaces only (nothing is added to the host's own network namespace), each
# host with its own UTS namespace and hostname:
#   host w (10.77.0.1): world + planner      run_scenario.sh --only world,planner
#   host a (10.77.0.2): robot_1, robot_2     run_scenario.sh --only robot_1,robot_2
#   host b (10.77.0.3): robot_3, robot_4     run_scenario.sh --only robot_3,robot_4
# (fig4, lockstep) all with CYCLONEDDS_URI = transport/config/multihost.xml (unicast to the
# listed peers, multicast off, interface by name). formation_spy on host w
# sees the robots of the other hosts (wait-for, list). The lockstep
# trajectory.csv must be byte-identical to formation_sim's (which the loopback
# run equals too). Everything is removed on exit.
# Skipped (exit 77) without root / CAP_NET_ADMIN / iproute2 / unshare; fails
# instead with FORMATION_REQUIRE_ALL=1 (tests/prerequisites.sh).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# shellcheck source=../prerequisites.sh
source "$(dirname "${BASH_SOURCE[0]}")/../prerequisites.sh"
skip() { missing_prerequisite "$@"; }
scenario=$SCENARIOS/fig4_obstacle_alpha1.yaml  # 6000 steps: long enough to look at
domain=7  # private to these namespaces: no other process can be on it
[ "$(id -u)" -eq 0 ] || skip "needs root (CAP_NET_ADMIN) to create network namespaces"
command -v ip >/dev/null || skip "no 'ip' command (iproute2)"
command -v unshare >/dev/null || skip "no 'unshare' command (util-linux)"

# shellcheck source=../netns_hosts.sh
source "$(dirname "${BASH_SOURCE[0]}")/../netns_hosts.sh"
netns_remove_stale fsp
tag=fsp$$
netns_hosts "$tag" 10.77.0 w a b
peers=$(IFS=,; echo "${NETNS_ADDRS[*]}")

export CYCLONEDDS_URI="file://$SRC/transport/config/multihost.xml"
export FORMATION_DDS_INTERFACE=fc0 FORMATION_DDS_PEERS=$peers
# host_cmd H: HOST = the command prefix that runs a command on host H (its
# network namespace, and its own UTS namespace with hostname fc-H).
host_cmd() {
  # shellcheck disable=SC2016
  HOST=(ip netns exec "$tag$1" unshare --uts sh -c 'hostname "$0" && exec "$@"' "fc-$1")
}

"$SIM" "$scenario" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 || fail "formation_sim failed"

common=(--domain "$domain" --no-plots --startup-timeout 30)
host_cmd a
bg "$WORK/robots_a.out" "${HOST[@]}" "$RUN_SCENARIO" "$scenario" --only robot_1,robot_2 --out "$WORK/robots_a" "${common[@]}"
robots_a=$BG
host_cmd b
bg "$WORK/robots_b.out" "${HOST[@]}" "$RUN_SCENARIO" "$scenario" --only robot_3,robot_4 --out "$WORK/robots_b" "${common[@]}"
robots_b=$BG
host_cmd w
bg "$WORK/world.out" "${HOST[@]}" "$RUN_SCENARIO" "$scenario" --only world,planner --out "$WORK/run" "${common[@]}"
world=$BG

check "formation_spy on host w: wait-for 4, list shows the robots on hosts fc-a and fc-b, echo reads robot 4"
"${HOST[@]}" "$SPY" wait-for 4 --domain "$domain" --timeout 40 -q >"$WORK/wait.out" 2>"$WORK/wait.err" || {
  cat "$WORK/wait.err" "$WORK"/*.out >&2
  fail "wait-for 4 across hosts"
}
log "$(tr '\n' ' ' <"$WORK/wait.out")"
"${HOST[@]}" "$SPY" list --json --domain "$domain" --timeout 1 >"$WORK/list.json" || fail "list exited $?"
py "
import json, collections
d = json.load(open('$WORK/list.json'))
where = collections.Counter((p['host'], p['process']) for p in d['participants'])
print('  participants', dict(where))
assert where[('fc-w', 'world_node')] == 1 and where[('fc-w', 'planner_node')] == 1, where
assert where[('fc-a', 'robot_node')] == 2 and where[('fc-b', 'robot_node')] == 2, where
for p in d['participants']:
    if p['host'] != 'fc-w':
        assert '10.77.0.' in p['properties'].get('__NetworkAddresses', ''), p
" || fail "list across hosts: $(head -c 2000 "$WORK/list.json")"
ok "6 participants on 3 hosts"
"${HOST[@]}" "$SPY" echo formation/robot_output --robot 4 --count 3 --domain "$domain" >"$WORK/echo.jsonl" ||
  fail "echo across hosts exited $?"
py "
import json
o = [json.loads(l) for l in open('$WORK/echo.jsonl')]
assert len(o) == 3 and all(x['robot_id'] == 4 for x in o), o
" || fail "echo across hosts: $(cat "$WORK/echo.jsonl")"
ok "echo on host w of robot 4 (host b): 3 samples"

check "the three run_scenario.sh exit 0; the world's run is complete"
wait_pid "$world" 90
expect_rc 0 "$RC" "world host"
wait_pid "$robots_a" 30
expect_rc 0 "$RC" "robots host a"
wait_pid "$robots_b" 30
expect_rc 0 "$RC" "robots host b"
run_complete "$WORK/run"
ok "complete"

check "lockstep across hosts: trajectory.csv byte-identical to formation_sim (= the loopback run)"
same_file "$WORK/run/trajectory.csv" "$WORK/sim/trajectory.csv" "3-host trajectory.csv vs formation_sim"
same_file "$WORK/run/events.csv" "$WORK/sim/events.csv" "3-host events.csv vs formation_sim"
