#!/usr/bin/env bash
# Start-up of the DDS floor (bench/dds_floor.cpp, star exchange) with the two
# discovery plans side by side, per team size N: mesh (every process finds
# every other one, the nodes' loopback configuration) and hub (robots
# announce themselves only to the world: run_scenario.sh --discovery hub).
# With root each run gets a network namespace of its own, so that the UDP
# counters of /proc/net/snmp (datagrams received, receive-buffer drops) are
# the run's alone; without root they are the whole machine's (not shown).
# Usage: bench/startup_bench.sh [SIZES (default "16 32 64")] [PLANS (default
#        "mesh hub")]; FLOOR_TIMEOUT (default 40 s: a run not started by then
#        is reported failed). One JSON line per run on stdout, each with the
#        load average when it started.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
floor=${BUILD_DIR:-$root/build}/bench/formation_dds_floor
[ -x "$floor" ] || { echo "startup_bench: missing $floor" >&2; exit 2; }
sizes=${1:-16 32 64} plans=${2:-mesh hub} timeout=${FLOOR_TIMEOUT:-40}
own_ns=0 ns=""
if [ "$(id -u)" -eq 0 ] && ip netns add "fsb$$" 2>/dev/null; then
  ns=fsb$$ own_ns=1
  trap 'for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done; ip netns del "$ns"' EXIT
  ip -n "$ns" link set lo up
fi
# udp: InDatagrams RcvbufErrors of the namespace.
udp() { ip netns exec "$ns" awk '/^Udp:/ { if (++n == 2) print $2, $6 }' /proc/net/snmp; }
for n in $sizes; do
  for plan in $plans; do
    l=$(cut -d' ' -f1-3 /proc/loadavg)
    if [ $own_ns -eq 1 ]; then
      read -r in0 drop0 < <(udp)
      line=$(ip netns exec "$ns" "$floor" --robots "$n" --steps 100 --warmup 20 --exchange star \
        --discovery "$plan" --listeners --domain 7 --timeout "$timeout" 2>/dev/null) || true
      read -r in1 drop1 < <(udp)
      extra=", \"udp_in\": $((in1 - in0)), \"udp_rcvbuf_errors\": $((drop1 - drop0))"
    else
      line=$("$floor" --robots "$n" --steps 100 --warmup 20 --exchange star --discovery "$plan" \
        --listeners --timeout "$timeout" 2>/dev/null) || true
      extra=""
    fi
    [ -n "$line" ] || line="{\"robots\": $n, \"discovery\": \"$plan\", \"ok\": false}"
    echo "${line%\}}$extra, \"load\": \"$l\"}"
  done
done
