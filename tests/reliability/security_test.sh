#!/usr/bin/env bash
# DDS Security tests (docs/security.md), one mode per ctest test:
#   material     make_security.sh for the test scenario's nodes and an
#                observer (the fixture of the others), a second, rogue set
#                from another CA; checks that a second run changes nothing
#                and that a bad node name is refused.
#   run          (1) the scenario with every process on its own identity
#                gives trajectory.csv and events.csv byte-identical to
#                formation_sim and to the plain multi-process run; prints
#                the wall time of both runs.
#   intruders    (2) during a secure run, a participant without security and
#                one with a certificate from another CA (named "world",
#                like the real one) read nothing and their samples reach no
#                node: trajectory unchanged, no rejected or unknown samples
#                in the node logs and metrics. Control: the same intruder
#                during a plain run does read the topics and its samples are
#                rejected by the nodes (so the check above can see them).
#   permissions  (3) every identity can create exactly the writers and
#                readers of its role, anything else is "Not Allowed By
#                Security" (security_probe); a certificate with someone
#                else's permissions, or from another CA, cannot even create
#                a participant.
# Usage: security_test.sh MODE. Environment: BUILD_DIR, SOURCE_DIR (both
# required), SECURITY_DIR (default BUILD_DIR/tests/reliability/security).
# Exit 77 (ctest skip) without openssl or Debian's security plugins; a
# failure instead with FORMATION_REQUIRE_ALL=1 (tests/prerequisites.sh).
set -euo pipefail
mode=${1:?usage: security_test.sh material|run|intruders|permissions}
build=${BUILD_DIR:?BUILD_DIR must point at the build directory}
src=${SOURCE_DIR:?SOURCE_DIR must point at the source tree}
sec=${SECURITY_DIR:-$build/tests/reliability/security}
scenario=$src/tests/reliability/scenarios/secure_integrated_n3.yaml
robots=(1 2 3)
probe=$build/tests/reliability/security_probe
loopback="file://$src/transport/config/loopback.xml"

fail() { echo "FAIL: $*" >&2; exit 1; }
# shellcheck source=../prerequisites.sh
source "$src/tests/prerequisites.sh"
skip() { missing_prerequisite "$@"; }
command -v openssl >/dev/null || skip "no openssl"
# shellcheck source=../../launch_scripts/secure_env.sh
. "$src/launch_scripts/secure_env.sh"
formation_secure_plugin_dir >/dev/null || skip "no DDS Security plugins (libddsc0debian)"
for b in world_node/world_node planner_node/planner_node robot_node/robot_node sim/formation_sim; do
  [ -x "$build/$b" ] || fail "missing $build/$b"
done

tmp=$(mktemp -d)
declare -a started=()
cleanup() {
  local p
  for p in "${started[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.2
  for p in "${started[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT

# A private DDS domain in $domain, locked as every run locks its domain
# (formation_launch lock-domain: held until we exit).
pick_domain() {
  local fd
  exec {fd}< <(exec "$build/launcher/formation_launch" lock-domain)
  read -r -u "$fd" domain || fail "no free DDS domain"
}

uri_for() {  # uri_for plain|DIR NODE
  if [ "$1" = plain ]; then echo "$loopback"; else formation_secure_uri "$1" "$2"; fi
}

# launch IDENTITIES OUTDIR: world, planner and every robot, each with its own
# CYCLONEDDS_URI (IDENTITIES: "plain" or a make_security.sh directory), as
# run_scenario.sh starts them; waits for the world (60 s at most), then for
# the others. Sets run_seconds (world start to world exit).
launch() {
  local ids=$1 out=$2 pids=() p rc t0 t1 id
  rm -rf "$out" "$out.logs"
  mkdir -p "$out.logs"
  local common=(--domain "$domain" --startup-timeout 30)
  t0=$(date +%s.%N)
  CYCLONEDDS_URI=$(uri_for "$ids" world) "$build/world_node/world_node" "$scenario" --out "$out" --no-plots \
    "${common[@]}" >"$out.logs/world.log" 2>&1 &
  local world=$!
  started+=("$world")
  CYCLONEDDS_URI=$(uri_for "$ids" planner) "$build/planner_node/planner_node" "$scenario" "${common[@]}" \
    >"$out.logs/planner.log" 2>&1 &
  pids+=($!)
  for id in "${robots[@]}"; do
    CYCLONEDDS_URI=$(uri_for "$ids" "robot_$id") "$build/robot_node/robot_node" "$scenario" --id "$id" \
      "${common[@]}" >"$out.logs/robot_$id.log" 2>&1 &
    pids+=($!)
  done
  started+=("${pids[@]}")
  for _ in $(seq 1 600); do kill -0 "$world" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$world" 2>/dev/null && { kill -TERM "$world"; fail "world_node ($ids) still running after 60 s"; }
  set +e
  wait "$world"
  rc=$?
  t1=$(date +%s.%N)
  for p in "${pids[@]}"; do
    for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -TERM "$p" 2>/dev/null
    wait "$p"
  done
  set -e
  run_seconds=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')
  if [ $rc -ne 0 ]; then
    tail -n 5 "$out.logs"/*.log >&2
    fail "world_node ($ids run) exited $rc"
  fi
}

same_run() {  # same_run DIR REF WHAT
  cmp -s "$1/trajectory.csv" "$2/trajectory.csv" || fail "$3: trajectory.csv differs from $2"
  cmp -s "$1/events.csv" "$2/events.csv" || fail "$3: events.csv differs from $2"
}

# Application-level traces of foreign samples: the nodes' "rejected ..."
# warnings and the world's per-robot counters.
foreign_traces() {  # foreign_traces RUN_DIR -> count
  local n m
  n=$(grep -h -E "\] warning: .*rejected" "$1.logs"/*.log 2>/dev/null | wc -l)
  m=$(grep -o -E '"(unknown_robot_samples|rejected_samples)": [0-9]+' "$1/metrics.json" | awk '{s += $2} END {print s + 0}')
  echo $((n + m))
}

case "$mode" in
  material)
    mkdir -p "$sec"
    "$src/launch_scripts/make_security.sh" "$sec/main" --scenario "$scenario" --nodes observer
    "$src/launch_scripts/make_security.sh" "$sec/rogue" --nodes world --quiet
    # Idempotent: a second run keeps every file as it is.
    (cd "$sec" && find . -type f | sort | xargs sha256sum) >"$tmp/before"
    "$src/launch_scripts/make_security.sh" "$sec/main" --scenario "$scenario" --nodes observer --quiet
    (cd "$sec" && find . -type f | sort | xargs sha256sum) >"$tmp/after"
    diff "$tmp/before" "$tmp/after" >&2 || fail "make_security.sh is not idempotent"
    set +e
    "$src/launch_scripts/make_security.sh" "$sec/main" --nodes "robot one" >"$tmp/bad" 2>&1
    rc=$?
    set -e
    [ $rc -eq 2 ] && grep -q "bad node name" "$tmp/bad" || fail "a bad node name was not refused (exit $rc)"
    grep -q "<subject_name>CN=robot_1,O=formation_control</subject_name>" "$sec/main/nodes/robot_1/permissions.xml" ||
      fail "robot_1's permissions do not name its certificate's subject"
    echo "ok: security material in $sec (main: world planner robot_1-3 observer; rogue: world)"
    ;;

  run)
    [ -d "$sec/main" ] || fail "no $sec/main (the security_material test makes it)"
    pick_domain
    "$build/sim/formation_sim" "$scenario" --out "$tmp/sim" --no-plots >/dev/null
    launch plain "$tmp/plain"
    plain_s=$run_seconds
    same_run "$tmp/plain" "$tmp/sim" "plain run"
    launch "$sec/main" "$tmp/secure"
    secure_s=$run_seconds
    same_run "$tmp/secure" "$tmp/sim" "secure run"
    [ "$(foreign_traces "$tmp/secure")" -eq 0 ] || fail "the secure run rejected samples"
    printf 'ok: secure run identical to formation_sim and to the plain run (domain %s)\n' "$domain"
    awk -v s="$secure_s" -v p="$plain_s" 'BEGIN {
      printf "cost: wall time %.2f s secure vs %.2f s plain (%+.0f %%), 300 samples, 3 robots\n", s, p, (s - p) * 100 / p }' 
    ;;

  intruders)
    [ -d "$sec/main" ] && [ -d "$sec/rogue" ] || fail "no $sec/main or $sec/rogue (the security_material test makes them)"
    pick_domain
    "$build/sim/formation_sim" "$scenario" --out "$tmp/sim" --no-plots >/dev/null
    intrude() {  # intrude NAME URI [--harmless]: in the background until killed
      CYCLONEDDS_URI=$2 "$probe" intruder --domain "$domain" --seconds 120 ${3:-} >"$tmp/$1.log" 2>&1 &
      eval "$1_pid=$!"
      started+=($!)
    }
    stop_intruder() {  # stop_intruder NAME LABEL: stops it, prints its report (not in a subshell: wait)
      local pid_var="$1_pid"
      kill -TERM "${!pid_var}" 2>/dev/null || true
      wait "${!pid_var}" || fail "intruder $1 failed: $(tail -n 3 "$tmp/$1.log")"
      echo "$2 $(grep "^intruder: received" "$tmp/$1.log")"
    }
    received() { sed -n 's/^intruder: total_received=//p' "$tmp/$1.log"; }

    # Control: without security the intruder is heard, and the nodes notice
    # (harmless samples only: the full set stalls a plain run, see docs/security.md).
    intrude control "$loopback" --harmless
    sleep 0.3
    launch plain "$tmp/plain"
    stop_intruder control "control (plain run):"
    [ "$(received control)" -gt 0 ] || fail "control: the intruder read nothing from a plain run"
    traces=$(foreign_traces "$tmp/plain")
    [ "$traces" -gt 0 ] || fail "control: the nodes did not notice the intruder's samples"
    echo "control: the nodes logged or counted $traces foreign samples"

    # Secure run: a participant without security, and an impostor "world" from another CA.
    intrude plain "$loopback"
    intrude rogue "$(formation_secure_uri "$sec/rogue" world)"
    sleep 0.3
    launch "$sec/main" "$tmp/secure"
    stop_intruder plain "no security:"
    stop_intruder rogue "rogue CA:   "
    for who in plain rogue; do
      [ -s "$tmp/$who.log" ] || fail "no log of intruder $who ($tmp/$who.log)"
      grep -E -q "most matched[^;]*[=/]0*[1-9]" "$tmp/$who.log" && fail "intruder $who matched a node's endpoint"
    done
    [ "$(received plain)" -eq 0 ] || fail "a participant without security read $(received plain) samples"
    [ "$(received rogue)" -eq 0 ] || fail "a participant from another CA read $(received rogue) samples"
    grep -q "wrote.* world_tick=[1-9]" "$tmp/plain.log" && grep -q "wrote.* world_tick=[1-9]" "$tmp/rogue.log" ||
      fail "the intruders did not even try to write"
    same_run "$tmp/secure" "$tmp/sim" "secure run with intruders"
    traces=$(foreign_traces "$tmp/secure")
    [ "$traces" -eq 0 ] || fail "the nodes saw $traces foreign samples during the secure run"
    grep -q "handshake.*failed\|Certificate not valid" "$tmp/rogue.log" ||
      echo "note: no handshake failure in the rogue intruder's log"
    echo "ok: neither intruder read or wrote anything the nodes saw (domain $domain)"
    ;;

  permissions)
    [ -d "$sec/main" ] && [ -d "$sec/rogue" ] || fail "no $sec/main or $sec/rogue (the security_material test makes them)"
    pick_domain
    check() {  # check NODE WRITES READS
      echo "== $1 may write ${2:--} and read ${3:--}"
      CYCLONEDDS_URI=$(formation_secure_uri "$sec/main" "$1") "$probe" permissions --domain "$domain" \
        --write "$2" --read "$3" 2>"$tmp/$1.err" || { cat "$tmp/$1.err" >&2; fail "$1's permissions"; }
    }
    all=world_tick,robot_output,obstacles,mission,ready
    check world world_tick,obstacles,ready robot_output,ready
    check planner mission,ready obstacles,ready
    check robot_1 robot_output,ready "$all"
    check observer ready "$all"
    # The observer's certificate with the planner's (validly signed) permissions.
    uri=$(formation_secure_uri "$sec/main" observer)
    CYCLONEDDS_URI=${uri//nodes\/observer\/permissions.p7s/nodes\/planner\/permissions.p7s} \
      "$probe" participant --domain "$domain" --expect-denied 2>/dev/null || fail "stolen permissions were accepted"
    # The rogue world's certificate and key against the real identity CA.
    uri=$(formation_secure_uri "$sec/main" world)
    uri=${uri//$sec\/main\/nodes\/world\/cert.pem/$sec\/rogue\/nodes\/world\/cert.pem}
    CYCLONEDDS_URI=${uri//$sec\/main\/nodes\/world\/key.pem/$sec\/rogue\/nodes\/world\/key.pem} \
      "$probe" participant --domain "$domain" --expect-denied 2>/dev/null || fail "a certificate from another CA was accepted"
    echo "ok: every identity gets exactly its role's endpoints; foreign permissions and certificates are refused"
    ;;

  *) fail "unknown mode $mode" ;;
esac
