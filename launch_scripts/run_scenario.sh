#!/usr/bin/env bash
# Runs a scenario as a multi-process system: one world_node, one
# planner_node and one robot_node per robot, talking over Cyclone DDS on a
# private domain over loopback. Builds nothing (see launch_scripts/build.sh).
#
# Usage: launch_scripts/run_scenario.sh SCENARIO [options]
#   --out DIR           run directory (default runs/<scenario file name>)
#   --realtime          pace by the wall clock (default: lockstep, deterministic)
#   --pace X            lockstep (deterministic, the same output), but sim time
#                       never runs ahead of X times the wall clock (1: real time)
#   --exchange M        how robots get their peers' states, over the scenario's
#                       network.exchange: direct (each reads every peer's
#                       robot_output) or relay (the world relays the states of
#                       step k-1 in tick k; lockstep only, not with --realtime)
#   --domain N          DDS domain id (default: the first free one from 1 up;
#                       with discovery hub or --netns at most about 100: fixed
#                       participant indices must stay below the ephemeral ports)
#   --lease S           liveliness lease [s] (default 1)
#   --startup-timeout S how long processes wait for each other (default 30)
#   --timeout S         the longest the run may take [s] (default: startup
#                       timeout + 120 + duration_s x 4 in lockstep, x 1 with
#                       --realtime, x 1/X with --pace X; none with --view
#                       in lockstep: the page may pause the run); then it is
#                       stopped and the script exits 124
#   --view [PORT]       live view: start formation_spy serve on the run's domain
#                       (default port 8765) before the run, print the URL to
#                       open (http://127.0.0.1:PORT/), stop it with the run
#                       (docs/viewer.md)
#   --no-plots          skip the plots
#   --log-level L       trace, debug, info, warn, error (default info)
#   --discovery D       how the processes find each other on the DDS domain:
#                       mesh (every process finds every other one), hub (robots
#                       announce themselves only to the world and the planner:
#                       all a relay run needs; its discovery grows with N, not
#                       N^2), auto (default: hub for a relay run, else mesh);
#                       docs/dds.md, "Start-up of large teams"
#   --netns LIST        spread the run over these network namespaces, one
#                       "host" each (comma-separated names; each namespace has
#                       one global IPv4 address, on an interface that reaches
#                       the others): world and planner in the first, the
#                       robots in equal blocks over all of them, each host
#                       with its own participant indices (needs root)
#   --only LIST         start only these processes on this host, e.g.
#                       world,planner,robot_1 (the others run elsewhere or
#                       not at all; default: all)
#   --secure DIR        DDS Security (docs/security.md): every process with its
#                       own identity from DIR (launch_scripts/make_security.sh
#                       DIR --scenario SCENARIO); nothing starts if one is missing
#   -h, --help          this text
# Environment: BUILD_DIR (default build/), CYCLONEDDS_URI (default: a
# loopback-only configuration made by the nodes themselves; with discovery hub
# or --netns, transport/config/launch.xml with each process's own index, peers
# and interface; with --secure, transport/config/loopback.xml or launch.xml;
# the security element goes on top of either). A CYCLONEDDS_URI set by the
# caller is used as it is (then discovery auto is mesh; hub and --netns refuse it).
#
# The run directory gets logs/ with one log per process and pids (name pid),
# written as the processes start, in DIR.logs/ while the run is going on.
# Ctrl-C (or any failure) stops exactly the processes this script started.
# A process killed by a signal is named with it ("robot_2: killed by
# SIGSEGV"); one whose signal dumps a core leaves it in the logs
# (core.NAME.PID; cores are enabled, ulimit -c) with gdb's backtrace appended
# to its log (docs/faults.md, "A node that crashes").
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$root/build}

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; }
die() { echo "run_scenario: $*" >&2; exit 2; }

scenario="" out="" domain="" realtime=0 pace="" exchange="" lease=1 startup=30 timeout="" plots=1 log_level=info only="" secure="" view_port="" discovery=auto netns=""
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --realtime) realtime=1; shift ;;
    --pace) pace=${2:?--pace needs a factor, e.g. 1 for real time}; shift 2 ;;
    --exchange) exchange=${2:?--exchange needs direct or relay}; shift 2 ;;
    --domain) domain=${2:?--domain needs a number}; shift 2 ;;
    --lease) lease=${2:?--lease needs seconds}; shift 2 ;;
    --startup-timeout) startup=${2:?--startup-timeout needs seconds}; shift 2 ;;
    --timeout) timeout=${2:?--timeout needs seconds}; shift 2 ;;
    --no-plots) plots=0; shift ;;
    --log-level) log_level=${2:?--log-level needs a level}; shift 2 ;;
    --only) only=${2:?--only needs a list}; shift 2 ;;
    --discovery) discovery=${2:?--discovery needs mesh, hub or auto}; shift 2 ;;
    --netns) netns=${2:?--netns needs a comma-separated list of network namespaces}; shift 2 ;;
    --secure) secure=${2:?--secure needs the directory made by make_security.sh}; shift 2 ;;
    --view)
      if [[ "${2:-}" =~ ^[0-9]+$ ]]; then view_port=$2; shift 2; else view_port=8765; shift; fi ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) [ -z "$scenario" ] || die "one scenario only (got '$scenario' and '$1')"; scenario=$1; shift ;;
  esac
done
[ -n "$scenario" ] || { usage >&2; exit 2; }
if [ -n "$pace" ]; then
  [ $realtime -eq 0 ] || die "--pace and --realtime exclude each other: --pace X paces a deterministic lockstep run, --realtime runs on the wall clock"
  [[ "$pace" =~ ^[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]] && awk "BEGIN { exit !($pace > 0) }" ||
    die "--pace needs a positive number (got '$pace')"
fi
[ -f "$scenario" ] || die "no such scenario file: $scenario"
case "$exchange" in
  ""|direct|relay) ;;
  *) die "--exchange needs direct or relay (got '$exchange')" ;;
esac
[ "$exchange" != relay ] || [ $realtime -eq 0 ] ||
  die "--exchange relay and --realtime exclude each other: the world relays the states of step k-1 in tick k, a lockstep exchange (--pace X paces it by the wall clock)"
if [ -n "$view_port" ]; then
  [ "$view_port" -ge 1 ] && [ "$view_port" -le 65535 ] || die "--view: port must be 1-65535 (got $view_port)"
  [ -z "$secure" ] || die "--view and --secure exclude each other (the bridge has no identity of its own)"
  [ -x "$build_dir/tools/formation_spy/formation_spy" ] ||
    die "--view needs $build_dir/tools/formation_spy/formation_spy: build first (launch_scripts/build.sh)"
fi
is_number() { [[ "$1" =~ ^[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]] && awk "BEGIN { exit !($1 > 0) }"; }
is_number "$lease" || die "--lease needs a positive number of seconds (got '$lease')"
is_number "$startup" || die "--startup-timeout needs a positive number of seconds (got '$startup')"
if [ -n "$timeout" ]; then
  [[ "$timeout" =~ ^[0-9]+$ ]] && [ "$timeout" -gt 0 ] || die "--timeout needs a positive whole number of seconds (got '$timeout')"
else
  # duration_s as written at the top level of the file (the loader refuses
  # a second one); the loader's default otherwise.
  duration=$(awk '/^duration_s:/ { print $2; exit }' "$scenario")
  is_number "${duration:-x}" || duration=10
  timeout=$(awk -v s="$startup" -v d="$duration" -v rt=$realtime -v p="${pace:-0}" \
    'BEGIN { f = rt ? 1 : (p > 0 ? 1 / p : 4); printf "%d", s + 120 + d * f + 0.999 }')
  # --view: the page can pause the run (docs/viewer.md#run-control) for as
  # long as the user likes; no default time limit then.
  [ -n "$view_port" ] && [ "$realtime" = 0 ] && timeout=315360000
fi
# Grace for the others once the world has ended: three leases and a second.
grace_us=$(awk -v l="$lease" 'BEGIN { printf "%d", (3 * l + 1) * 1e6 }')
for b in world_node planner_node robot_node; do
  [ -x "$build_dir/$b/$b" ] || die "missing $build_dir/$b/$b: build first (launch_scripts/build.sh)"
done
name=$(basename "$scenario" .yaml)
out=${out:-$root/runs/$name}

# A bad scenario is rejected before anything is created or started
# (world_node prints FILE:LINE:COLUMN: KEY: problem); a valid one gives the
# robot ids, one per line.
rt=(); [ $realtime -eq 1 ] && rt=(--realtime)
ex=(); [ -n "$exchange" ] && ex=(--exchange "$exchange")
ids_text=$("$build_dir/world_node/world_node" "$scenario" --list-robots --log-level "$log_level" "${rt[@]}" "${ex[@]}") ||
  die "bad scenario or options: $scenario (nothing started)"
mapfile -t ids <<<"$ids_text"
[ -n "${ids[0]:-}" ] || ids=()
[ ${#ids[@]} -gt 0 ] || die "no robots in $scenario"

wanted() { [ -z "$only" ] || [[ ",$only," == *",$1,"* ]]; }

# --- Discovery plan: which host (network namespace) each process runs on,
# its participant index there and where it announces itself
# (transport/config/launch.xml; docs/dds.md, "Start-up of large teams").
case "$discovery" in mesh|hub|auto) ;; *) die "--discovery needs mesh, hub or auto (got '$discovery')" ;; esac
# A relay run: --exchange relay, or network.exchange: relay in the scenario
# (validated by the loader above; read here only to choose the discovery:
# block or flow style; a form not recognised here leaves discovery mesh,
# which a relay run works with too, only slower to start).
relay_run=0
if [ "${exchange:-}" = relay ]; then
  relay_run=1
elif [ -z "${exchange:-}" ] && awk '/^network:/ { n = 1; if ($0 ~ /exchange:[ ]*["'"'"']?relay/) f = 1; next }
    /^[^ #]/ { n = 0 } n && /^[ ]+exchange:[ ]*["'"'"']?relay/ { f = 1 } END { exit !f }' "$scenario"; then
  relay_run=1
fi
user_uri=${CYCLONEDDS_URI:-}
if [ "$discovery" = auto ]; then
  discovery=mesh
  [ $relay_run -eq 1 ] && [ -z "$user_uri" ] && discovery=hub
fi
[ "$discovery" = mesh ] || [ $relay_run -eq 1 ] ||
  die "--discovery hub needs a relay run (--exchange relay): direct robots read every peer's output, so they must discover each other"
hosts=() host_addr=() host_dev=()
if [ -n "$netns" ]; then
  [ -z "$only" ] || die "--netns and --only exclude each other (--netns places every process itself)"
  [ -z "$view_port" ] || die "--netns and --view exclude each other (the bridge would listen inside the first namespace)"
  IFS=, read -r -a hosts <<<"$netns"
  for h in "${hosts[@]}"; do
    # The namespace's one global IPv4 address and its interface.
    line=$(ip -n "$h" -o -4 addr show scope global 2>/dev/null | head -n 1) ||
      die "--netns: cannot read the addresses of network namespace '$h' (does it exist? root?)"
    read -r _ dev _ cidr _ <<<"$line"
    [ -n "${cidr:-}" ] || die "--netns: network namespace '$h' has no global IPv4 address"
    host_addr+=("${cidr%/*}") host_dev+=("$dev")
  done
fi
n_hosts=${#hosts[@]}; [ "$n_hosts" -gt 0 ] || n_hosts=1
plan=0
if [ "$discovery" = hub ] || [ -n "$netns" ]; then
  [ -z "$user_uri" ] || die "--discovery hub and --netns make every process's configuration: unset CYCLONEDDS_URI"
  plan=1
fi
declare -A host_of=() index_of=()
host_of[world]=0 index_of[world]=0 host_of[planner]=0 index_of[planner]=1
per_host=$(( (${#ids[@]} + n_hosts - 1) / n_hosts ))
for p in "${!ids[@]}"; do
  host_of[robot_${ids[$p]}]=$((p / per_host))
  index_of[robot_${ids[$p]}]=$((2 + p % per_host))
done
host_of[view]=0 index_of[view]=$((2 + per_host))
# Indices above 119 would take the next domain's ports (7400 + 250 * domain + 10 + 2 * index).
[ $plan -eq 0 ] || [ $((per_host + 2)) -le 119 ] ||
  die "${#ids[@]} robots need $((per_host + 3)) participant indices on one host (at most 120: spread them with --netns)"
max_index=$((per_host + 2 + 8)); [ $max_index -le 119 ] || max_index=119
all_peers=127.0.0.1
[ -z "$netns" ] || all_peers=$(IFS=,; echo "${host_addr[*]}")
# dds_env NAME: DDS_ENV=(VAR=value ...), the configuration of process NAME
# (no subshell: it runs once per process while the others start).
dds_env() {
  local name=$1 h=${host_of[$1]} dev=lo peers=$all_peers topics=true port hub
  [ -z "$netns" ] || dev=${host_dev[$h]}
  if [ "$discovery" = hub ] && [[ "$name" == robot_* ]]; then
    # Only the world's and the planner's discovery ports (indices 0 and 1 on the first host).
    hub=${host_addr[0]:-127.0.0.1}
    port=$((7400 + 250 * domain + 10))
    peers="$hub:$port,$hub:$((port + 2))" topics=false
  fi
  DDS_ENV=("CYCLONEDDS_URI=file://$root/transport/config/launch.xml" "FORMATION_DDS_INTERFACE=$dev"
    "FORMATION_DDS_INDEX=${index_of[$name]}" "FORMATION_DDS_MAX_INDEX=$max_index"
    "FORMATION_DDS_TOPICS=$topics" "FORMATION_DDS_PEERS=$peers")
}

# --secure: every process's CYCLONEDDS_URI (the base configuration plus its
# own Domain/Security element), all made before anything starts, so that a
# missing identity stops the run here with the name of the missing file.
declare -A secure_uri=()
if [ -n "$secure" ]; then
  # shellcheck source=secure_env.sh
  . "$root/launch_scripts/secure_env.sh"
  secure_base=${CYCLONEDDS_URI:-}
  [ $plan -eq 0 ] || secure_base="file://$root/transport/config/launch.xml"
  # Looked up once (dpkg -L is slow), not once per process.
  FORMATION_SECURITY_PLUGIN_DIR=$(formation_secure_plugin_dir) || die "--secure: no DDS Security plugins"
  export FORMATION_SECURITY_PLUGIN_DIR
  for n in world planner $(printf 'robot_%s ' "${ids[@]}"); do
    wanted "$n" || continue
    secure_uri[$n]=$(formation_secure_uri "$secure" "$n" "$secure_base") ||
      die "--secure $secure: no usable identity for $n (nothing started; make it with launch_scripts/make_security.sh $secure --scenario $scenario)"
  done
fi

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
# Fixed participant indices (discovery hub, --netns) bind their ports or fail:
# keep them below the kernel's ephemeral range, where any socket of the host
# may hold a port at random (auto indices just move on to the next one).
if [ $plan -eq 1 ]; then
  ephemeral_low=$(cut -f1 /proc/sys/net/ipv4/ip_local_port_range 2>/dev/null || echo 32768)
  top_port=$((7400 + 250 * domain + 10 + 2 * max_index + 1))
  [ "$top_port" -lt "$ephemeral_low" ] ||
    die "DDS domain $domain: the participant indices 0-$max_index of discovery $discovery use ports up to $top_port, inside the ephemeral range from $ephemeral_low; use --domain $(( (ephemeral_low - 7411 - 2 * max_index) / 250 )) or lower"
fi

logs="$out.logs"
rm -rf "$logs"
mkdir -p "$logs" "$(dirname "$out")"
touch "$logs/.t0"  # a core newer than this is of this run (find_core)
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

declare -A pids=()
alive() { local n; for n in "${!pids[@]}"; do kill -0 "${pids[$n]}" 2>/dev/null && return 0; done; return 1; }
cleanup() {
  local rc=$? n
  trap - EXIT INT TERM
  # SIGTERM (the nodes leave the domain cleanly; an interrupted world marks
  # the run failed) with SIGCONT (a stopped process acts on nothing else),
  # up to 1 s to go, then SIGKILL; the wait is bounded by the SIGKILL.
  for n in "${!pids[@]}"; do kill -TERM "${pids[$n]}" 2>/dev/null || true; kill -CONT "${pids[$n]}" 2>/dev/null || true; done
  for _ in $(seq 1 20); do alive || break; sleep 0.05; done
  for n in "${!pids[@]}"; do kill -KILL "${pids[$n]}" 2>/dev/null || true; done
  wait 2>/dev/null || true
  move_logs
  exit $rc
}
trap cleanup EXIT
trap 'echo "run_scenario: interrupted" >&2; exit 130' INT TERM

# A node that dies by a signal leaves a core and gdb's backtrace in its log
# (docs/faults.md, "A node that crashes"): cores on (as large as the hard
# limit allows), and the kernel's core pattern read once, to find the core
# afterwards. A plain pattern ("core", the kernel's default) writes it into
# the node's working directory, this script's; it is moved into the logs.
# A pipe to systemd-coredump is read back with coredumpctl; any other pipe
# keeps the core out of reach (as root: sysctl -w kernel.core_pattern=core).
ulimit -S -c unlimited 2>/dev/null || ulimit -S -c "$(ulimit -H -c)" 2>/dev/null || true
core_pattern=$(cat /proc/sys/kernel/core_pattern 2>/dev/null || echo core)
core_uses_pid=$(cat /proc/sys/kernel/core_uses_pid 2>/dev/null || echo 0)
core_cwd=$PWD
declare -A exe_of=()

start() {  # start NAME COMMAND...
  local name=$1; shift
  wanted "$name" || return 0
  local prefix=()
  # ip netns exec execs the command in the namespace: the pid is the node's.
  [ -z "$netns" ] || prefix=(ip netns exec "${hosts[${host_of[$name]}]}")
  DDS_ENV=()
  [ $plan -eq 0 ] || dds_env "$name"
  [ -z "$secure" ] || DDS_ENV+=("CYCLONEDDS_URI=${secure_uri[$name]}")
  [ ${#DDS_ENV[@]} -eq 0 ] || prefix+=(env "${DDS_ENV[@]}")
  "${prefix[@]}" "$@" >"$logs/$name.log" 2>&1 &
  pids[$name]=$!
  exe_of[$name]=$1
  echo "$name ${pids[$name]}" >>"$logs/pids"
}

# --view: the bridge joins the domain first and the run starts only once it
# listens, so it sees every tick; a viewer that connects later still gets the
# obstacles and the mission (kept by the bridge) and the latest state.
if [ -n "$view_port" ]; then
  start view "$build_dir/tools/formation_spy/formation_spy" serve --domain "$domain" --port "$view_port" \
    --scenario "$scenario"
  for _ in $(seq 1 100); do
    grep -q "open http://" "$logs/view.log" 2>/dev/null && break
    kill -0 "${pids[view]}" 2>/dev/null || break
    sleep 0.05
  done
  grep -q "open http://" "$logs/view.log" 2>/dev/null ||
    die "--view: formation_spy serve did not start (nothing else started): $(tail -n 3 "$logs/view.log")"
  echo "run_scenario: live view: open http://127.0.0.1:$view_port/ (Foxglove/Lichtblick: ws://127.0.0.1:$view_port)"
fi

world_args=("$scenario" --out "$out" "${common[@]}" "${rt[@]}" "${ex[@]}")
[ $plots -eq 0 ] && world_args+=(--no-plots)
[ -n "$pace" ] && world_args+=(--pace "$pace")
start world "$build_dir/world_node/world_node" "${world_args[@]}"
start planner "$build_dir/planner_node/planner_node" "$scenario" "${common[@]}"
for id in "${ids[@]}"; do
  start "robot_$id" "$build_dir/robot_node/robot_node" "$scenario" --id "$id" "${common[@]}" "${rt[@]}" "${ex[@]}"
done
security=""; [ -n "$secure" ] && security=" with DDS Security ($secure)"
where=""
[ "$discovery" = mesh ] || where+=", discovery $discovery"
[ -z "$netns" ] || where+=", over network namespaces $netns (${per_host} robots each at most)"
if [ -z "$only" ]; then
  echo "run_scenario: $name on DDS domain $domain$security$where: world, planner and ${#ids[@]} robots (logs: $logs)"
else
  echo "run_scenario: $name on DDS domain $domain$security: $(cut -d' ' -f1 "$logs/pids" 2>/dev/null | tr '\n' ' ')only (logs: $logs)"
fi

# The world decides the run: wait for it (or, without a local world, for
# everything), for at most --timeout seconds. Then every other process gets
# a grace period of a few leases to end by itself (robots leave within about
# a lease once the world is gone), then SIGTERM with SIGCONT (a process
# stopped by SIGSTOP acts on nothing else), 2 s later SIGKILL. No wait here
# is without a bound; who had to be stopped is said in the summary.
set +e
# Polled every 0.1 s for every process: no subshells (bash builtins only).
now_us() { NOW_US=${EPOCHREALTIME/./}; }
running() {  # running PID; sets PSTATE to the state letter of /proc/PID/stat (R, S, T, Z, ...)
  local stat
  PSTATE=""
  read -r stat 2>/dev/null <"/proc/$1/stat" || return 1
  stat=${stat##*) }
  PSTATE=${stat%% *}
  [ "$PSTATE" != Z ] && [ "$PSTATE" != X ]
}
secs() { awk -v us="$1" 'BEGIN { printf "%.1f", us / 1e6 }'; }
# find_core NAME PID: the core of process NAME (pid PID), moved (or, from
# systemd-coredump, written) to $logs/core.NAME.PID; prints that path, or
# nothing (with the reason on stderr).
find_core() {
  local name=$1 pid=$2 dest="$logs/core.$1.$2" pattern candidate newest=""
  case $core_pattern in
    '|'*systemd-coredump*)
      command -v coredumpctl >/dev/null || { echo "core_pattern pipes to systemd-coredump but there is no coredumpctl" >&2; return 0; }
      for _ in $(seq 1 50); do  # systemd-coredump stores it a moment after the death
        coredumpctl --no-pager -q dump "$pid" -o "$dest" >/dev/null 2>&1 && { echo "$dest"; return 0; }
        sleep 0.1
      done
      echo "coredumpctl has no core of pid $pid" >&2; return 0 ;;
    '|'*)
      echo "core_pattern pipes cores to ${core_pattern%% *} (as root: sysctl -w kernel.core_pattern=core)" >&2
      return 0 ;;
  esac
  # %p/%P: the pid; %% a percent sign; any other specifier (%e is the name of
  # the crashing thread, %t the time...): anything.
  pattern=${core_pattern//%%/$'\001'}
  pattern=${pattern//%p/$pid}
  pattern=${pattern//%P/$pid}
  pattern=$(sed -E 's/%./*/g' <<<"$pattern")
  pattern=${pattern//$'\001'/%}
  [[ $core_pattern == *%p* || $core_pattern == *%P* || $core_uses_pid != 1 ]] || pattern+=".$pid"
  [[ $pattern == /* ]] || pattern="$core_cwd/$pattern"
  for candidate in $pattern; do  # the newest match, written after the process started
    [ -f "$candidate" ] && [ "$candidate" -nt "$logs/.t0" ] || continue
    [ -z "$newest" ] || [ "$candidate" -nt "$newest" ] && newest=$candidate
  done
  [ -n "$newest" ] || { echo "no core at $pattern (core_pattern '$core_pattern', ulimit -c $(ulimit -c))" >&2; return 0; }
  mv -f "$newest" "$dest" 2>/dev/null || dest=$newest
  echo "$dest"
}
# report_death NAME PID RC: after a process that was not stopped by this
# script has ended with RC: if a signal killed it, says which; if that
# signal dumps a core, appends gdb's
# backtrace of its core to its log (all threads; the crashing one first),
# the crashing thread's also on stderr. Sets DEATH_NOTE (for the summary).
report_death() {
  local name=$1 pid=$2 rc=$3 sig core bt
  DEATH_NOTE=""
  # Bash reaps its children at once, so their wait status is gone: an exit
  # code above 128 is a death by signal (code - 128), except 130, which a
  # node returns by itself when SIGINT or SIGTERM stopped it (it handles both).
  [ "$rc" -gt 128 ] && [ "$rc" -ne 130 ] || return 0
  sig=SIG$(kill -l $((rc - 128)) 2>/dev/null || echo $((rc - 128)))
  DEATH_NOTE=" (killed by $sig)"
  case $sig in  # the signals whose default action dumps a core (signal(7))
    SIGQUIT|SIGILL|SIGTRAP|SIGABRT|SIGBUS|SIGFPE|SIGSEGV|SIGSYS|SIGXCPU|SIGXFSZ) ;;
    *) echo "run_scenario: $name: killed by $sig (pid $pid, exit $rc)" >&2; return 0 ;;
  esac
  core=$(find_core "$name" "$pid" 2>"$logs/.core.err")
  if [ -z "$core" ]; then
    echo "run_scenario: $name: killed by $sig (pid $pid, exit $rc, core dumped; $(cat "$logs/.core.err"))" >&2
  elif ! command -v gdb >/dev/null; then
    echo "run_scenario: $name: killed by $sig (pid $pid, exit $rc); core: $core (no gdb for a backtrace)" >&2
  else
    bt=$(timeout 60 gdb -nx -q -batch -ex 'set pagination off' -ex 'echo --- the crashing thread:\n' -ex bt \
      -ex 'echo --- every thread:\n' -ex 'thread apply all bt' "${exe_of[$name]}" "$core" 2>&1)
    # Named by file name: the logs move into the run directory at the end.
    { echo "---- run_scenario: killed by $sig; gdb backtrace of $(basename "$core") ($(basename "${exe_of[$name]}")):"
      echo "$bt"
      echo "---- end of the backtrace"; } >>"$logs/$name.log"
    echo "run_scenario: $name: killed by $sig (pid $pid, exit $rc); core: $(basename "$core") beside its log; backtrace in its log; the crashing thread:" >&2
    awk '/^--- the crashing thread:/ { on = 1; next } /^--- every thread:/ { exit } on && /^#/' <<<"$bt" | head -n 25 >&2
  fi
  rm -f "$logs/.core.err"
}
now_us
deadline_us=$((NOW_US + timeout * 1000000))
timed_out=0 summary=() local_world=0
if [ -n "${pids[world]:-}" ]; then
  local_world=1
  world_pid=${pids[world]}
  stopped_since=""
  while running "$world_pid"; do
    now_us
    if [ "$NOW_US" -gt "$deadline_us" ]; then timed_out=1; break; fi
    # A world stopped by SIGSTOP after everyone else has gone cannot finish.
    if [ "$PSTATE" = T ]; then
      others=0
      for n in "${!pids[@]}"; do [ "$n" = world ] || ! running "${pids[$n]}" || others=1; done
      if [ $others -eq 0 ]; then
        stopped_since=${stopped_since:-$NOW_US}
        if [ $((NOW_US - stopped_since)) -gt "$grace_us" ]; then timed_out=2; break; fi
      else
        stopped_since=""
      fi
    else
      stopped_since=""
    fi
    sleep 0.1
  done
  if [ $timed_out -eq 0 ]; then
    wait "$world_pid"
    world_rc=$?
    report_death world "$world_pid" "$world_rc"
    summary=("world: exit $world_rc$DEATH_NOTE")
    unset 'pids[world]'
  else
    world_rc=124
    if [ $timed_out -eq 1 ]; then
      echo "run_scenario: the world has not finished within --timeout $timeout s: stopping the run" >&2
    else
      echo "run_scenario: the world is stopped (SIGSTOP) and every other process has ended: stopping the run" >&2
    fi
  fi
else
  world_rc=0
  summary=("world: not started here")
  while :; do
    others=0
    for n in "${!pids[@]}"; do
      [ "$n" = view ] && continue  # the bridge runs until the run is over
      ! running "${pids[$n]}" || others=1
    done
    [ $others -eq 1 ] || break
    now_us
    if [ "$NOW_US" -gt "$deadline_us" ]; then
      timed_out=1 world_rc=124
      echo "run_scenario: the processes have not finished within --timeout $timeout s: stopping them" >&2
      break
    fi
    sleep 0.1
  done
fi

# The others: a grace period (none after a timeout), then TERM + CONT, then KILL.
now_us
[ $timed_out -eq 0 ] && grace_end_us=$((NOW_US + grace_us)) || grace_end_us=$NOW_US
order=(); [ -n "${pids[world]:-}" ] && order=(world)
order+=(planner $(printf 'robot_%s ' "${ids[@]}"))
while now_us && [ "$NOW_US" -lt "$grace_end_us" ]; do
  others=0
  for n in "${order[@]}"; do [ -z "${pids[$n]:-}" ] || ! running "${pids[$n]}" || others=1; done
  [ $others -eq 1 ] || break
  sleep 0.05
done
declare -A how=()
for n in "${order[@]}"; do
  pid=${pids[$n]:-}
  [ -n "$pid" ] && running "$pid" || continue
  [ "$PSTATE" = T ] && how[$n]="stopped (SIGSTOP), " || how[$n]=""
  if [ $timed_out -eq 0 ]; then
    how[$n]+="still running $(secs "$grace_us") s after the world ended"
  else
    how[$n]+="still running when the run was stopped"
  fi
  kill -TERM "$pid" 2>/dev/null
  kill -CONT "$pid" 2>/dev/null
  how[$n]+=": SIGTERM"
done
now_us
term_end_us=$((NOW_US + 2000000))
while [ ${#how[@]} -gt 0 ] && now_us && [ "$NOW_US" -lt "$term_end_us" ]; do
  others=0
  for n in "${!how[@]}"; do ! running "${pids[$n]}" || others=1; done
  [ $others -eq 1 ] || break
  sleep 0.05
done
for n in "${!how[@]}"; do
  if running "${pids[$n]}"; then
    kill -KILL "${pids[$n]}" 2>/dev/null
    how[$n]+=", SIGKILL 2 s later"
  fi
done
for n in "${order[@]}"; do
  pid=${pids[$n]:-}
  [ -n "$pid" ] || continue
  wait "$pid"; rc=$?  # bounded: it has ended, or had SIGKILL
  if [ -n "${how[$n]:-}" ]; then
    summary+=("$n: stopped ($rc)")
    echo "run_scenario: $n (pid $pid) ${how[$n]}; exit $rc" >&2
  else
    report_death "$n" "$pid" "$rc"
    summary+=("$n: exit $rc$DEATH_NOTE")
  fi
  # Without a local world, the script's exit code is that of the processes.
  [ $local_world -eq 1 ] || [ $timed_out -ne 0 ] || [ "$rc" -eq 0 ] || world_rc=$rc
  unset "pids[$n]"
done
if [ -n "${pids[view]:-}" ]; then  # the bridge goes with the run: TERM, up to 2 s, then KILL
  kill -TERM "${pids[view]}" 2>/dev/null
  for _ in $(seq 1 40); do running "${pids[view]}" || break; sleep 0.05; done
  running "${pids[view]}" && kill -KILL "${pids[view]}" 2>/dev/null
  wait "${pids[view]}"; rc=$?
  summary+=("view: stopped ($rc)")
  unset 'pids[view]'
fi
set -e

rm -f "$logs/.t0"
move_logs
echo "run_scenario: ${summary[*]}"
if committed && [ -f "$out/status.json" ]; then
  echo "run_scenario: $(cat "$out/status.json" | tr -d '\n ') -> $out"
  # A run directory that is not complete is a failed run, whatever an exit code said.
  if [ "$world_rc" -eq 0 ] && ! grep -qE '"status": *"complete"' "$out/status.json"; then
    echo "run_scenario: the run is not complete: exit 1" >&2
    world_rc=1
  fi
fi
grep -h -E "\] (warning|error):" "$logs"/*.log 2>/dev/null | head -20 || true
exit $world_rc
