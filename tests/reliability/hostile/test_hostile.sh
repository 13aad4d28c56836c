#!/usr/bin/env bash
# Hostile input on a run's DDS domain (docs/multiprocess.md, "Hostile input"; docs/security.md), with rogue_publisher.
#
#   test_hostile.sh rogue [direct|relay]: during a lockstep run (in that
#     exchange; default direct) the rogue publishes every kind of bad sample
#     at a steady rate (rogue_publisher.cpp lists them), malformed relayed
#     states in ticks among them. The run completes; trajectory.csv and
#     events.csv are formation_sim's byte for byte (in relay: the world
#     relayed none of the rogue's robot outputs); the world's metrics.json
#     (dds.rejections) and each robot's exit summary count every category
#     the rogue sent on the topics that node reads (> 0 each; a relay robot
#     reads no robot_output); the oversized writers matched the nodes'
#     readers (Cyclone drops those samples before the application).
#   test_hostile.sh flood: the rogue writes as fast as its writers accept on
#     every topic for ~20 s during a real-time run; VmRSS of world_node,
#     planner_node and every robot_node, sampled from /proc, stays bounded.
#
# The rogue joins once the run is stepping: without DDS Security, whoever
# announces a name first owns it ("first come binds", README "Hostile
# input"), so a rogue that announces "world" before the world does wins.
# Environment: BUILD_DIR (the build tree), ROGUE (rogue_publisher).
source "$(dirname "${BASH_SOURCE[0]}")/../../integration/lib.sh"
mode=${1:?usage: test_hostile.sh rogue|flood [direct|relay]}
exchange=${2:-direct}
TEST_ARGS="$mode ($exchange)"
ROGUE=${ROGUE:-$BUILD_DIR/tests/reliability/hostile/rogue_publisher}
[ -x "$ROGUE" ] || fail "missing $ROGUE"
scenario=$IT_SCENARIOS/integrated_alpha3_obstacle_short.yaml
ids=$(scenario_get "$scenario" "','.join(str(r['id']) for r in s['robots'])")
ROGUE_PID=""
# stop_rogue: SIGTERM, up to 5 s to exit, then SIGKILL (never an unbounded wait).
stop_rogue() {
  if [ -n "$ROGUE_PID" ]; then
    kill -TERM "$ROGUE_PID" 2>/dev/null || true
    for _ in $(seq 1 50); do kill -0 "$ROGUE_PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$ROGUE_PID" 2>/dev/null || true
    wait "$ROGUE_PID" 2>/dev/null || true
    ROGUE_PID=""
  fi
}
trap 'rc=$?; set +e; stop_rogue; (exit $rc); _cleanup' EXIT  # set +e: `(exit 1)` must not end the trap

# run_domain OUT: the DDS domain run_scenario.sh took (from its first line).
run_domain() {
  local out=$1 d=""
  for _ in $(seq 1 100); do
    d=$(grep -oE 'on DDS domain [0-9]+' "$out.out" 2>/dev/null | grep -oE '[0-9]+$' | head -1) && [ -n "$d" ] && break
    sleep 0.1
  done
  [ -n "$d" ] || fail "run_scenario.sh did not say its domain"
  echo "$d"
}

start_rogue() {  # start_rogue DOMAIN ARGS...
  local domain=$1
  shift
  "$ROGUE" --domain "$domain" --robots "$ids" --report "$WORK/rogue.json" "$@" >"$WORK/rogue.out" 2>&1 &
  ROGUE_PID=$!
  log "rogue_publisher started (pid $ROGUE_PID): --domain $domain --robots $ids $*"
}

case "$mode" in
rogue)
  run_sim "$scenario" "$WORK/sim"
  t_start=$(date +%s.%N)
  # Paced at 10x (3 s at least, the same trajectory): the rogue must run
  # for a while during the run, which unpaced (a relay run especially) can
  # take less than a second.
  start_run "$scenario" "$WORK/mp" --exchange "$exchange" --pace 10
  domain=$(run_domain "$WORK/mp")
  wait_for_rows "$WORK/mp" 2 60
  start_rogue "$domain" --rate-hz 200 --seconds 60
  wait_run
  elapsed=$(awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  stop_rogue
  expect_complete "$WORK/mp"
  check "the rogue's samples had no effect: output == formation_sim's, byte for byte"
  same_file "$WORK/sim/trajectory.csv" "$WORK/mp/trajectory.csv" trajectory.csv
  same_file "$WORK/sim/events.csv" "$WORK/mp/events.csv" events.csv
  check "every category the rogue sent was rejected and counted by the nodes that read it"
  # Expected reasons per topic: (node, topic, reason) for what the rogue
  # sends (rogue_publisher.cpp); each count must be > 0.
  py "
import glob, json, re, sys
work, out, relay = '$WORK', '$WORK/mp', '$exchange' == 'relay'
rogue = json.load(open(work + '/rogue.json'))
print(f'  rogue: {rogue[\"rounds\"]} rounds, last step seen {rogue[\"last_step_seen\"]}')
# The rogue really ran during the run: rounds at 200 Hz for at least a
# second, and it saw the run stepping (it aims its steps at the current one).
if rogue['rounds'] < 200 or rogue['last_step_seen'] <= 0:
    print(f'FAIL: the rogue did not run during the run: {rogue[\"rounds\"]} rounds, last step seen {rogue[\"last_step_seen\"]}', file=sys.stderr); sys.exit(1)
counts = {}
counts['world'] = json.load(open(out + '/metrics.json'))['dds']['rejections']
for log in sorted(glob.glob(out + '/logs/robot_*.log')):
    name = log.split('/')[-1][:-4]
    line = [l for l in open(log) if 'rejected samples: ' in l]
    if not line:
        print(f'FAIL: {name}: no rejection summary in {log}', file=sys.stderr); sys.exit(1)
    per = {}
    for part in line[-1].split('rejected samples: ', 1)[1].strip().split('; '):
        if part == 'none': continue
        topic, rest = part.split(': ', 1)
        per[topic] = {m.group(1): int(m.group(2)) for m in re.finditer(r'([^,]+?) (\d+)(?:, |$)', rest)}
    counts[name] = per
T, O, B, M, R = 'formation/world_tick', 'formation/robot_output', 'formation/obstacles', 'formation/mission', 'formation/ready'
robot_expect = {T: ['non-finite pose', 'non-finite time', 'step from the past', 'step from the future', 'impostor',
                    'relayed state of an unknown robot', 'relayed state twice', 'non-finite relayed state',
                    'relayed state of another step'],
                O: ['non-finite value', 'robot id out of range', 'step from the past', 'step from the future', 'impostor'],
                B: ['non-finite obstacle', 'impostor'], M: ['non-finite value', 'impostor'], R: ['impostor']}
world_expect = {O: robot_expect[O], R: ['impostor']}
if relay:
    if json.load(open(out + '/metrics.json'))['dds']['exchange'] != 'relay':
        print('FAIL: the run did not use exchange relay', file=sys.stderr); sys.exit(1)
    # A relay robot has no robot_output reader: nothing of the rogue's arrives to count.
    for per in [v for k, v in counts.items() if k != 'world']:
        if per.get(O):
            print(f'FAIL: a relay robot counted robot_output samples: {per[O]}', file=sys.stderr); sys.exit(1)
    del robot_expect[O]
bad = []
for node, per in sorted(counts.items()):
    expect = world_expect if node == 'world' else robot_expect
    for topic, reasons in expect.items():
        for reason in reasons:
            n = per.get(topic, {}).get(reason, 0)
            if n <= 0: bad.append(f'{node}: {topic} \"{reason}\" not counted')
    print(f'  {node}: ' + '; '.join(f'{t}: ' + ', '.join(f'{r} {n}' for r, n in sorted(v.items())) for t, v in sorted(per.items())))
over = [w for w in rogue['writers'] if w['category'] == 'oversized']
for w in over:
    print(f'  oversized on {w[\"topic\"]}: written {w[\"written\"]}, refused {w[\"failed\"]}, matched readers (max) {w[\"max_matched_readers\"]}')
    if w['written'] <= 0 or w['max_matched_readers'] <= 0:
        bad.append(f'oversized writer on {w[\"topic\"]} wrote nothing or matched no reader')
if bad:
    print('FAIL: ' + '; '.join(bad), file=sys.stderr); sys.exit(1)
" || fail "rejection counters"
  ok "every category counted (> 0) at every node reading its topic; oversized samples reached the readers' side and changed nothing"
  check "rejections are logged rate-limited, not once per sample"
  total=$(py "import json; d = json.load(open('$WORK/mp/metrics.json'))['dds']['rejections']; print(sum(sum(v.values()) for v in d.values()))")
  lines=$(grep -c "rejected" "$WORK/mp/logs/world.log" || true)
  # One line per (topic, reason) at its first occurrence, then at most one a
  # second per (topic, reason): bounded by reasons * (1 + wall seconds).
  limit=$(awk -v e="$elapsed" 'BEGIN { printf "%d", 8 * (1 + e + 1) }')
  log "world: $total rejected samples, $lines warning lines (limit $limit)"
  [ "$lines" -le "$limit" ] || fail "world logged $lines rejection lines for $total samples"
  [ "$total" -gt "$lines" ] || fail "fewer rejected samples ($total) than warning lines ($lines): the counters are not exercised"
  ok "world: $lines warning lines for $total rejected samples"
  ;;
flood)
  # A real-time run of the short scenario cut to 26 s: the flood (20 s) falls
  # inside it whatever the load, which a lockstep run could not promise.
  sed 's/^duration_s: .*/duration_s: 26.0/' "$scenario" >"$WORK/flood.yaml"
  start_run "$WORK/flood.yaml" "$WORK/mp" --realtime
  domain=$(run_domain "$WORK/mp")
  wait_for_rows "$WORK/mp" 2 60
  start_rogue "$domain" --flood --seconds 20
  # VmRSS of every node, every 0.5 s while the rogue floods.
  : >"$WORK/rss.txt"
  t0=$(date +%s.%N)
  while kill -0 "$ROGUE_PID" 2>/dev/null; do
    t=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
    while read -r name pid; do
      kb=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
      [ -n "$kb" ] && echo "$t $name $kb" >>"$WORK/rss.txt"
    done <"$WORK/mp.logs/pids"
    sleep 0.5
  done
  wait "$ROGUE_PID" || fail "rogue_publisher failed: $(tail -n 3 "$WORK/rogue.out")"
  ROGUE_PID=""
  wait_run
  expect_complete "$WORK/mp"
  check "memory stays bounded under the flood (VmRSS, last third of the flood vs the first third)"
  # Why 4 MB: every reader's history is bounded (qos.hpp: KEEP_LAST 8 with
  # resource limits; a few hundred bytes a sample, i.e. < 100 kB per reader
  # for the team's instances, 4096 Ready instances < 1 MB), the writers the
  # nodes drop are bounded sets (1024 handles), and the rogue's ~25 writers
  # are matched in the first second. What the flood can still grow is
  # Cyclone's receive buffers and the allocator's arenas, which reach their
  # size in the first seconds and are then reused: a few MB. A history that
  # kept every sample would grow by tens of MB over the flood (the rogue
  # writes thousands of samples a second).
  py "
import collections, json, sys
rows = [l.split() for l in open('$WORK/rss.txt')]
by = collections.defaultdict(list)
for t, name, kb in rows: by[name].append((float(t), int(kb)))
rogue = json.load(open('$WORK/rogue.json'))
print(f'  rogue: {rogue[\"rounds\"]} rounds of {len(rogue[\"writers\"])} samples in 20 s')
limit_kb = 4 * 1024
bad = []
for name, s in sorted(by.items()):
    if len(s) < 9: bad.append(f'{name}: only {len(s)} RSS samples'); continue
    third = len(s) // 3
    first, last = max(k for _, k in s[:third]), max(k for _, k in s[-third:])
    print(f'  {name}: {len(s)} samples, max RSS first third {first / 1024:.1f} MB, last third {last / 1024:.1f} MB, growth {(last - first) / 1024:+.2f} MB (limit {limit_kb / 1024:.0f} MB)')
    if last - first > limit_kb: bad.append(f'{name} grew by {(last - first) / 1024:.1f} MB')
if bad: print('FAIL: ' + '; '.join(bad), file=sys.stderr); sys.exit(1)
" || fail "memory growth under the flood"
  ok "every node's RSS bounded under the flood"
  check "the flood reached every node: each counted samples it rejected (world metrics.json dds.rejections, robots' and planner's 'rejected samples:' at exit)"
  py "
import glob, json, re, sys
out = '$WORK/mp'
rogue = json.load(open('$WORK/rogue.json'))
bad = []
if rogue['rounds'] <= 0: bad.append('the rogue wrote no round')
world = json.load(open(out + '/metrics.json'))['dds']['rejections']
totals = {'world': sum(sum(v.values()) for v in world.values())}
logs = sorted(glob.glob(out + '/logs/robot_*.log')) + [out + '/logs/planner.log']
for log in logs:
    name = log.split('/')[-1][:-4]
    lines = [l for l in open(log) if 'rejected samples: ' in l]
    if not lines:
        bad.append(f'{name}: no rejected samples line at exit'); continue
    totals[name] = sum(int(n) for n in re.findall(r' (\d+)(?:, |; |$)', lines[-1].split('rejected samples: ', 1)[1].strip()))
n_robots = len(glob.glob(out + '/logs/robot_*.log'))
if n_robots != len('$ids'.split(',')): bad.append(f'{n_robots} robot logs for robots $ids')
print('  rejected samples per node:', totals)
bad += [f'{name} counted no rejected sample' for name, n in totals.items() if n <= 0]
if bad: print('FAIL: ' + '; '.join(bad), file=sys.stderr); sys.exit(1)
" || fail "the flood did not reach every node"
  ok "every node rejected and counted the flood's samples"
  ;;
*) fail "unknown mode $mode (rogue or flood)" ;;
esac
