#!/usr/bin/env bash
# formation_spy against a real lockstep run (run_scenario.sh, fig4, 4 robots),
# from other processes, as from a second terminal:
#   - record --until-done, started before the run, stops by itself at its end;
#   - wait-for 4 succeeds while the run starts;
#   - list --json shows the world, planner and robot participants and the
#     five topics with their types;
#   - echo formation/robot_output --robot 2 --count 5: 5 JSON lines of robot 2;
#     echo formation/world_tick --robot 3 --count 2: ticks reduced to robot 3;
#   - a second recorder attached mid-run and stopped by SIGINT leaves complete
#     lines and a complete recording.json;
#   - the run is unchanged by all this: its trajectory.csv equals formation_sim's;
#   - rebuild from the recording gives the run's own trajectory.csv and events.csv;
#   - replay at rate 0 into a fresh domain while echo reads it back: the same ticks;
#   - a fresh robot_node --id 2 driven by replay --lockstep --skip-robot 2 answers
#     every tick with exactly the recorded outputs of robot 2 (its outputs, read
#     by an echo, compared with the recording by cmp, and replay's own summary).
# ROBOT2_SCENARIO: give that robot_node another scenario (to see the test fail).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# Fig. 4 for 200 s instead of 60: the checks against the live run (wait-for,
# echo, list, a recorder stopped by SIGINT) take a few seconds, and the
# lockstep run must still be going. Paced at 25x (8 s of wall time at least;
# the same trajectory): the recorder is a reader the world does not wait for,
# and the world's writers keep only their last sample, so a recorder that
# falls behind a run going as fast as the robots answer (~40x, less on a
# loaded machine) loses samples; a complete recording needs a run it can
# keep up with (docs/inspection.md).
steps=20000
scenario=$WORK/fig4_obstacle_alpha1_long.yaml
sed "s/^duration_s: .*/duration_s: $((steps / 100)).0/" "$SCENARIOS/fig4_obstacle_alpha1.yaml" >"$scenario"
grep -q "^duration_s: $((steps / 100)).0$" "$scenario" && grep -q "^sample_time_s: 0.01$" "$scenario" ||
  fail "cannot make the long Fig. 4 scenario"
take_domain domain
take_domain replay_domain
log "run on domain $domain, replay on domain $replay_domain"

"$SIM" "$scenario" --out "$WORK/sim" --no-plots -q >"$WORK/sim.out" 2>&1 || fail "formation_sim failed"

bg "$WORK/record.log" "$SPY" record "$WORK/rec" --domain "$domain" --until-done
record_pid=$BG
# The recorder is on the domain, its readers created, before the run starts
# (it records from tick 0): it says so on stderr (a fixed sleep was too short
# on a loaded machine).
for _ in $(seq 1 200); do
  grep -q "formation_spy record: recording" "$WORK/record.log" 2>/dev/null && break
  kill -0 "$record_pid" 2>/dev/null || fail "record exited: $(cat "$WORK/record.log")"
  sleep 0.05
done
grep -q "formation_spy record: recording" "$WORK/record.log" || fail "record did not start within 10 s"
sleep 0.3
bg "$WORK/run.out" "$RUN_SCENARIO" "$scenario" --out "$WORK/run" --no-plots --domain "$domain" --pace 25
run_pid=$BG

check "wait-for 4 (ready robots, live participants)"
"$SPY" wait-for 4 --domain "$domain" --timeout 40 >"$WORK/wait.out" 2>"$WORK/wait.err" || {
  cat "$WORK/wait.err" "$WORK/run.out" >&2
  fail "wait-for 4 exited $?"
}
log "wait-for: $(head -1 "$WORK/wait.out")"
[ "$(grep -c 'robot_[1-4]  robot_node\[' "$WORK/wait.out")" -eq 4 ] || fail "wait-for output: $(cat "$WORK/wait.out")"
ok "4 robots alive, each with its process and pid"

check "echo formation/robot_output --robot 2 --count 5: 5 JSON lines, robot_id 2"
"$SPY" echo formation/robot_output --robot 2 --count 5 --domain "$domain" >"$WORK/echo_out.jsonl" ||
  fail "echo exited $?"
py "
import json, sys
lines = open('$WORK/echo_out.jsonl').read().splitlines()
assert len(lines) == 5, f'{len(lines)} lines'
objs = [json.loads(l) for l in lines]
for o in objs:
    assert o['robot_id'] == 2, o
    assert isinstance(o['source_timestamp_ns'], int) and o['source_timestamp_ns'] > 0, o
    for f in ('step', 'time_s', 'nav_x_m', 'centre_vy_mps', 'inside_mask', 'batch_started'):
        assert f in o, f
steps = [o['step'] for o in objs]
assert steps == sorted(steps), steps
print('  steps', steps)
" || fail "echo robot_output lines: $(cat "$WORK/echo_out.jsonl")"
ok "5 samples of robot 2, in step order"

check "echo formation/world_tick --robot 3 --count 2: only robot 3's pose"
"$SPY" echo formation/world_tick --robot 3 --count 2 --domain "$domain" >"$WORK/echo_tick.jsonl" || fail "echo exited $?"
py "
import json
objs = [json.loads(l) for l in open('$WORK/echo_tick.jsonl')]
assert len(objs) == 2 and all([r['robot_id'] for r in o['robots']] == [3] for o in objs), objs
" || fail "echo world_tick: $(cat "$WORK/echo_tick.jsonl")"
ok "2 ticks, robots [3]"

check "list --json: world/planner/4 robots and the five topics with their types"
"$SPY" list --json --domain "$domain" --timeout 1 >"$WORK/list.json" || fail "list exited $?"
py "
import json, collections
d = json.load(open('$WORK/list.json'))
procs = collections.Counter(p['process'] for p in d['participants'])
assert procs['world_node'] == 1 and procs['planner_node'] == 1 and procs['robot_node'] == 4, procs
assert all(p['host'] and p['pid'] for p in d['participants']), d['participants']
want = {'formation/world_tick': 'formation_msgs::WorldTick', 'formation/robot_output': 'formation_msgs::RobotOutput',
        'formation/obstacles': 'formation_msgs::ObstacleSet', 'formation/mission': 'formation_msgs::Mission',
        'formation/ready': 'formation_msgs::Ready'}
topics = {t['name']: t for t in d['topics']}
for name, typ in want.items():
    t = topics[name]
    assert t['types'] == [typ], (name, t['types'])
    assert t['writers'] and t['readers'], name
ro = topics['formation/robot_output']
assert len(ro['writers']) == 4, len(ro['writers'])
q = ro['writers'][0]['qos']
assert q['reliability']['kind'] == 'reliable' and q['durability'] == 'volatile', q
assert q['history'] == {'kind': 'keep_last', 'depth': 32} and q['liveliness']['lease_duration_s'] == 1.0, q
assert topics['formation/mission']['writers'][0]['process'] == 'planner_node'
assert topics['formation/world_tick']['writers'][0]['process'] == 'world_node'
print('  participants', dict(procs), '; topics', sorted(topics))
" || fail "list: $(head -c 3000 "$WORK/list.json")"
"$SPY" list --domain "$domain" --timeout 0.5 >"$WORK/list.txt" || fail "list (table) exited $?"
grep -q "TOPIC formation/robot_output  type formation_msgs::RobotOutput  (4 writers" "$WORK/list.txt" ||
  fail "list table: $(cat "$WORK/list.txt")"
ok "participants, topics, types and QoS as expected (table too)"

check "a recorder attached mid-run, stopped with SIGINT: complete lines, complete index"
"$SPY" record "$WORK/rec_sigint" --domain "$domain" -q 2>"$WORK/rec_sigint.log" &
sigint_pid=$!
BG_PIDS+=("$sigint_pid")
sleep 0.7
kill -INT "$sigint_pid"
wait_pid "$sigint_pid" 10
expect_rc 0 "$RC" "record stopped by SIGINT"
py "
import json, glob
idx = json.load(open('$WORK/rec_sigint/recording.json'))
assert idx['complete'] and idx['stopped_by'] == 'signal', idx
n = 0
for t in idx['topics']:
    lines = open('$WORK/rec_sigint/' + t['file']).read()
    assert lines == '' or lines.endswith('\n'), t['file']
    rows = [json.loads(l) for l in lines.splitlines()]
    assert len([r for r in rows if 'sample' in r]) == t['samples'], t
    n += len(rows)
assert idx['topics'][0]['samples'] > 0, idx['topics'][0]
print(f'  {n} lines, ticks {idx[\"topics\"][0][\"samples\"]}')
" || fail "SIGINT recording"
ok "stopped_by signal, every line complete and counted"

check "the run completes undisturbed and equals formation_sim"
wait_pid "$run_pid" 90
expect_rc 0 "$RC" "run_scenario.sh"
run_complete "$WORK/run"
same_file "$WORK/run/trajectory.csv" "$WORK/sim/trajectory.csv" "run trajectory.csv vs formation_sim"

check "record --until-done stopped by itself after the world left"
wait_pid "$record_pid" 15
expect_rc 0 "$RC" "record"
py "
import json
idx = json.load(open('$WORK/rec/recording.json'))
assert idx['complete'] and idx['stopped_by'] == 'world_finished', idx
c = {t['name']: t['samples'] for t in idx['topics']}
# A stalled step makes the world repeat its tick and the robots their last
# outputs (docs/multiprocess.md, "Hostile input"): repeats are on the wire, so the recording
# may hold more samples than steps, but every step exactly once or more.
def distinct(name, key):
    lines = [json.loads(l) for l in open('$WORK/rec/' + name)]
    seen = [key(d['sample']) for d in lines if 'sample' in d]  # others: state changes
    return len(seen), len(set(seen))
ticks = distinct('formation_world_tick.jsonl', lambda s: s['step'])
outs = distinct('formation_robot_output.jsonl', lambda s: (s['robot_id'], s['step']))
assert ticks[0] == c['formation/world_tick'] and outs[0] == c['formation/robot_output'], (ticks, outs, c)
assert ticks[1] == $steps and outs[1] == 4 * $steps, (ticks, outs)
assert c['formation/mission'] == 1 and c['formation/obstacles'] == 1, c
print('  samples', c, 'distinct ticks', ticks[1], 'distinct outputs', outs[1])
" || fail "recording index: $(cat "$WORK/rec/recording.json")"
ok "all $steps ticks and $((4 * steps)) robot outputs recorded"

check "rebuild RECORDING --scenario --out: the run's own trajectory.csv and events.csv"
"$SPY" rebuild "$WORK/rec" --scenario "$scenario" --out "$WORK/rebuilt" --no-plots 2>"$WORK/rebuild.err" ||
  { cat "$WORK/rebuild.err" >&2; fail "rebuild exited $?"; }
run_complete "$WORK/rebuilt"
same_file "$WORK/rebuilt/trajectory.csv" "$WORK/run/trajectory.csv" "rebuilt trajectory.csv vs the run's"
same_file "$WORK/rebuilt/events.csv" "$WORK/run/events.csv" "rebuilt events.csv vs the run's"

check "replay --rate 0 into domain $replay_domain while echo reads it back"
bg "$WORK/replay_echo.err" sh -c "'$SPY' echo formation/world_tick --domain $replay_domain --timeout 20 >'$WORK/replay_echo.jsonl'"
echo_pid=$BG
"$SPY" replay "$WORK/rec" --rate 0 --domain "$replay_domain" --min-readers 1 --topics formation/world_tick \
  --linger 0.2 2>"$WORK/replay.err" || { cat "$WORK/replay.err" >&2; fail "replay exited $?"; }
log "$(cat "$WORK/replay.err")"
wait_pid "$echo_pid" 20
expect_rc 0 "$RC" "echo of the replay (ends when the replay's writer leaves)"
py "
import json
rec = [json.loads(l)['sample'] for l in open('$WORK/rec/formation_world_tick.jsonl') if '\"sample\"' in l]
got = [json.loads(l) for l in open('$WORK/replay_echo.jsonl')]
for g in got: g.pop('source_timestamp_ns')
assert len(got) == len(rec), (len(got), len(rec))
assert got == rec, 'samples differ'
print(f'  {len(got)} ticks echoed, identical to the recording')
" || fail "replayed ticks"
ok "replay reproduces the recorded ticks"

check "a fresh robot_node --id 2 against the recorded traffic: replay --lockstep --skip-robot 2"
# What the new robot_2 publishes, read by an echo of our own (not the
# replay's summary): compared with the recording below, file against file.
# No --count: a robot repeats its last outputs when a step stalls, so the
# echo reads until robot_2's writer leaves (it exits after the replay).
# A domain of its own (nothing left of the replay above on it), and the
# robot probes the same participant indices as formation_spy (101).
take_domain lockstep_domain
bg "$WORK/robot2_echo.err" sh -c "'$SPY' echo formation/robot_output --robot 2 --domain $lockstep_domain --timeout 30 >'$WORK/robot2_echo.jsonl'"
robot_echo_pid=$BG
bg "$WORK/robot2.log" "$BUILD_DIR/robot_node/robot_node" "${ROBOT2_SCENARIO:-$scenario}" --id 2 --domain "$lockstep_domain" --startup-timeout 30 --max-participants 101
robot_pid=$BG
# --timeout 30: the robot may take its whole --startup-timeout to be ready under load.
"$SPY" replay "$WORK/rec" --rate 0 --lockstep --skip-robot 2 --domain "$lockstep_domain" --linger 0.2 --timeout 30 \
  2>"$WORK/replay_robot.err" || { cat "$WORK/replay_robot.err" "$WORK/robot2.log" >&2; fail "replay --lockstep exited $?"; }
log "$(tail -n 1 "$WORK/replay_robot.err")"
wait_pid "$robot_echo_pid" 30
expect_rc 0 "$RC" "echo of the new robot_2's outputs"
py "
import json
rec = [json.loads(l)['sample'] for l in open('$WORK/rec/formation_robot_output.jsonl') if '\"sample\"' in l]
rec = [s for s in rec if s['robot_id'] == 2]
got = [json.loads(l) for l in open('$WORK/robot2_echo.jsonl')]
for g in got: g.pop('source_timestamp_ns')
# Repeats (a stalled step makes a robot resend its last outputs) are the
# same sample again: one per step.
rec = list({s['step']: s for s in rec}.values())
got = list({s['step']: s for s in got}.values())
for name, samples in (('recorded', rec), ('replayed', got)):
    with open('$WORK/robot2_' + name + '.txt', 'w') as f:
        for s in sorted(samples, key=lambda s: s['step']): f.write(json.dumps(s, sort_keys=True) + '\n')
" || fail "cannot read the robot_2 outputs"
[ "$(wc -l <"$WORK/robot2_recorded.txt")" -eq "$steps" ] || fail "the recording has $(wc -l <"$WORK/robot2_recorded.txt") outputs of robot 2, expected $steps"
same_file "$WORK/robot2_recorded.txt" "$WORK/robot2_replayed.txt" "robot_2's outputs (recorded run vs fresh robot_node under replay)"
grep -q "$steps outputs of the skipped robots, $steps identical to the recording, 0 different" "$WORK/replay_robot.err" ||
  fail "replay --lockstep: $(cat "$WORK/replay_robot.err")"
wait_pid "$robot_pid" 20
expect_rc 0 "$RC" "robot_node --id 2 against the replay"
ok "the new robot_2 answered all $steps ticks with the recorded outputs, bit for bit"

check "replay --clock reception --lockstep when the recorder took the set-up samples after tick 0"
# A recorder that joins late takes the mission, the obstacles and the
# announcements as historical data, possibly after its first ticks: the
# replay must still hand them out before tick 0.
mkdir -p "$WORK/rec_late"
py "
import json, os, shutil
src, dst = '$WORK/rec', '$WORK/rec_late'
for f in os.listdir(src):
    if not f.endswith('.jsonl'): shutil.copy(os.path.join(src, f), dst)
ticks = [json.loads(l) for l in open(os.path.join(src, 'formation_world_tick.jsonl'))]
late = min(t['t_s'] for t in ticks if 'sample' in t and t['sample']['step'] == 0) + 0.05
for f in os.listdir(src):
    if not f.endswith('.jsonl'): continue
    with open(os.path.join(src, f)) as i, open(os.path.join(dst, f), 'w') as o:
        for l in i:
            j = json.loads(l)
            if f in ('formation_mission.jsonl', 'formation_obstacles.jsonl', 'formation_ready.jsonl') and 'sample' in j:
                j['t_s'] = max(j['t_s'], late)
            o.write(json.dumps(j) + '\n')
" || fail "cannot write the late-set-up recording"
take_domain late_domain
bg "$WORK/robot2_late.log" "$BUILD_DIR/robot_node/robot_node" "${ROBOT2_SCENARIO:-$scenario}" --id 2 --domain "$late_domain" --startup-timeout 30
robot_pid=$BG
"$SPY" replay "$WORK/rec_late" --clock reception --rate 0 --lockstep --skip-robot 2 --domain "$late_domain" --linger 0.2 \
  --timeout 30 2>"$WORK/replay_late.err" || { cat "$WORK/replay_late.err" "$WORK/robot2_late.log" >&2; fail "replay --clock reception --lockstep exited $?"; }
grep -q "$steps outputs of the skipped robots, $steps identical to the recording, 0 different" "$WORK/replay_late.err" ||
  fail "replay --clock reception --lockstep: $(cat "$WORK/replay_late.err")"
wait_pid "$robot_pid" 20
expect_rc 0 "$RC" "robot_node --id 2 against the late-set-up replay"
ok "all $steps outputs identical with the set-up samples taken after tick 0"
