# "Hosts" made of network namespaces, for the tests that spread a run over
# several of them (tests/scale, tests/inspection): a switch namespace with a
# bridge, and one namespace per host joined to it by a veth pair, with an
# address on the same /24. Sourced after tests/inspection/lib.sh (log, skip,
# and the exit trap that calls extra_cleanup). Needs root (CAP_NET_ADMIN).
#
#   netns_remove_stale PREFIX   namespaces PREFIX<PID>... of an earlier run
#                               whose PID is gone (a test killed by a ctest
#                               time-out, which cannot be trapped)
#   netns_hosts TAG SUBNET NAME...
#                               switch TAGx (bridge br0), hosts TAG<NAME>
#                               with fc0 = SUBNET.1, SUBNET.2, ... in the
#                               order of the names; skips the test if the
#                               first namespace or the bridge cannot be
#                               made. Sets NETNS (every namespace, removed
#                               on exit), NETNS_HOSTS and NETNS_ADDRS (the
#                               hosts' namespaces and addresses, in order).

netns_remove_stale() {
  local prefix=$1 ns pid
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^${prefix}[0-9]+" || true); do
    pid=${ns#"$prefix"}
    pid=${pid%%[!0-9]*}
    kill -0 "$pid" 2>/dev/null || { ip netns del "$ns" 2>/dev/null && log "removed stale namespace $ns"; }
  done
}

NETNS=()
extra_cleanup() {
  local ns pid
  for ns in "${NETNS[@]}"; do
    for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$pid" 2>/dev/null || true; done
  done
  for ns in "${NETNS[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
  log "removed network namespaces ${NETNS[*]}"
}

netns_hosts() {
  local tag=$1 subnet=$2 sw=${1}x name ns i=0
  shift 2
  ip netns add "$sw" 2>"$WORK/ip.err" || skip "cannot create a network namespace: $(cat "$WORK/ip.err")"
  NETNS+=("$sw")
  ip -n "$sw" link add br0 type bridge 2>"$WORK/ip.err" || skip "cannot create a bridge: $(cat "$WORK/ip.err")"
  ip -n "$sw" link set br0 up
  NETNS_HOSTS=() NETNS_ADDRS=()
  for name in "$@"; do
    i=$((i + 1))
    ns=$tag$name
    ip netns add "$ns"
    NETNS+=("$ns")
    ip -n "$ns" link set lo up
    ip -n "$ns" link add fc0 type veth peer name "p$name" netns "$sw"
    ip -n "$ns" addr add "$subnet.$i/24" dev fc0
    ip -n "$ns" link set fc0 up
    ip -n "$sw" link set "p$name" master br0
    ip -n "$sw" link set "p$name" up
    NETNS_HOSTS+=("$ns")
    NETNS_ADDRS+=("$subnet.$i")
  done
  log "namespaces ${NETNS_HOSTS[*]} on ${NETNS_ADDRS[0]}-${NETNS_ADDRS[-1]} (bridge br0 in $sw)"
}
