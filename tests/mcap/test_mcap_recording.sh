#!/usr/bin/env bash
# MCAP recordings against a real lockstep run (run_scenario.sh --pace 4,
# Fig. 4, 4 robots, 20 s of sim time) and an independent MCAP reader (@mcap/core,
# read_mcap.mjs):
#   - `record --format mcap` and a JSON-lines `record`, both live, both
#     stopping by themselves at the end of the run;
#   - the live MCAP file opens in @mcap/core (indexed and streamed, CRCs
#     checked): one json/jsonschema channel per project topic named after
#     its DDS type, message counts per channel = the recorder's own index and
#     the file's statistics, ticks/outputs = the JSON-lines recording's;
#   - rebuild from the MCAP file = the run's trajectory.csv and events.csv;
#   - convert of the JSON-lines recording to MCAP: @mcap/core sees exactly
#     the JSON-lines records per topic, and the rebuild is identical too;
#   - convert back to JSON lines: the same samples in the same order;
#   - replay of the live MCAP file (reception times: MCAP keeps no source
#     timestamps) into a fresh domain, read back by echo: the JSON-lines
#     recording's ticks; a fresh robot_node --id 2 under replay --lockstep
#     --skip-robot 2 of the MCAP file answers every tick with exactly the
#     recorded outputs of robot 2;
#   - truncated and corrupt MCAP files: rebuild, convert and replay exit 1
#     with a clear message (rebuild and convert write nothing).
source "$(dirname "${BASH_SOURCE[0]}")/../inspection/lib.sh"
HERE=$SRC/tests/mcap
# Fig. 4 for 20 s instead of 60: the first obstacle-zone events are at ~9 s,
# so events.csv is not trivial, and the files stay small (~5 MB).
scenario=$WORK/fig4_obstacle_alpha1_20s.yaml
sed "s/^duration_s: .*/duration_s: 20.0/" "$SCENARIOS/fig4_obstacle_alpha1.yaml" >"$scenario"
grep -q "^duration_s: 20.0$" "$scenario" || fail "cannot make the 20 s Fig. 4 scenario"

check "the independent reader is installed (tests/mcap/install_js.sh)"
"$HERE/install_js.sh" || fail "install_js.sh failed (node, npm, the npm registry?)"
read_mcap() { node "$HERE/read_mcap.mjs" "$@"; }
ok "@mcap/core $(node -p "require('$HERE/node_modules/@mcap/core/package.json').version")"

take_domain domain
log "run on domain $domain"
bg "$WORK/rec_mcap.log" "$SPY" record --format mcap "$WORK/live.mcap" --domain "$domain" --until-done
mcap_pid=$BG
bg "$WORK/rec_jsonl.log" "$SPY" record "$WORK/rec" --domain "$domain" --until-done
jsonl_pid=$BG
sleep 0.3  # both recorders are on the domain before the run (they record from tick 0)
# --pace 4 (5 s instead of ~0.7 s): the recorders are ordinary readers that
# the world does not wait for; on a loaded 2-core machine a fast run can
# outrun them, and a lost sample makes the rebuild fail. The output is the same.
"$RUN_SCENARIO" "$scenario" --out "$WORK/run" --no-plots --domain "$domain" --pace 4 >"$WORK/run.out" 2>&1 ||
  { tail -n 20 "$WORK/run.out" >&2; fail "run_scenario.sh exited $?"; }
run_complete "$WORK/run"

check "both recorders stopped by themselves after the world left"
wait_pid "$mcap_pid" 20
expect_rc 0 "$RC" "record --format mcap"
wait_pid "$jsonl_pid" 20
expect_rc 0 "$RC" "record (JSON lines)"
ok "exit 0, 0"

# compare_counts MCAP_SUMMARY EXPECTED_JSON: the channels of the file (as
# read_mcap.mjs printed them) against {topic: [type, samples, state_changes]}.
compare_counts() {
  py "
import json, sys
got = json.load(open('$1'))
want = json.load(open('$2'))
ch = {c['topic']: c for c in got['channels']}
states = sum(w[2] for w in want.values())
topics = set(want) | ({'formation_spy/instance_state'} if states else set())
assert set(ch) == topics, (sorted(ch), sorted(topics))
for topic, (typ, samples, _) in want.items():
    c = ch[topic]
    assert (c['message_encoding'], c['schema_encoding'], c['schema_name']) == ('json', 'jsonschema', typ), c
    assert c['messages'] == samples == c['statistics_count'], (topic, c, samples)
if states:
    assert ch['formation_spy/instance_state']['messages'] == states, (ch['formation_spy/instance_state'], states)
assert got['message_count'] == got['statistics_message_count'] == sum(c['messages'] for c in got['channels']), got
assert got['metadata'] == ['formation_spy recording'], got['metadata']
assert got['log_time_ordered'], 'log times out of order'
assert got['chunk_count'] >= 1, got
print('  ' + ', '.join(f'{t}: {ch[t][\"messages\"]}' for t in sorted(ch)) + f'; {got[\"chunk_count\"]} chunks')
"
}

# The recorder's own index, from the file's metadata (formation_spy's reader:
# convert to JSON lines and read recording.json).
check "the live MCAP file in @mcap/core: channels, schemas, counts = the recorder's index"
read_mcap "$WORK/live.mcap" >"$WORK/live.summary.json" || fail "@mcap/core rejected the live file"
"$SPY" convert "$WORK/live.mcap" "$WORK/live_back" 2>"$WORK/convert1.err" || { cat "$WORK/convert1.err" >&2; fail "convert exited $?"; }
py "
import json
idx = json.load(open('$WORK/live_back/recording.json'))
assert idx['complete'] and idx['stopped_by'] == 'world_finished', idx
json.dump({t['name']: [t['type'], t['samples'], t['state_changes']] for t in idx['topics']}, open('$WORK/live.want.json', 'w'))
"
compare_counts "$WORK/live.summary.json" "$WORK/live.want.json" || fail "live MCAP file: $(cat "$WORK/live.summary.json")"
py "
import json
got = {c['topic']: c['messages'] for c in json.load(open('$WORK/live.summary.json'))['channels']}
for name in ('world_tick', 'robot_output'):
    n = sum(1 for l in open('$WORK/rec/formation_' + name + '.jsonl') if '\"sample\"' in l)
    assert got['formation/' + name] == n, (name, got['formation/' + name], n)
pub = json.load(open('$WORK/live.summary.json'))['first_publish_ns']
assert pub['formation/world_tick'] == '0' and pub['formation/robot_output'] == '0', pub  # sim time of step 0
print('  ticks and outputs as in the JSON-lines recording of the same run; publish time = sim time')
" || fail "live MCAP vs JSON lines"
ok "the live file reads independently, with the recorder's counts"

check "rebuild from the live MCAP file: the run's trajectory.csv and events.csv"
[ "$(wc -l <"$WORK/run/events.csv")" -gt 1 ] || fail "the run has no events: a weak comparison"
"$SPY" rebuild "$WORK/live.mcap" --scenario "$scenario" --out "$WORK/rebuilt_live" --no-plots 2>"$WORK/rebuild1.err" ||
  { cat "$WORK/rebuild1.err" >&2; fail "rebuild exited $?"; }
run_complete "$WORK/rebuilt_live"
same_file "$WORK/rebuilt_live/trajectory.csv" "$WORK/run/trajectory.csv" "rebuilt (live MCAP) trajectory.csv vs the run's"
same_file "$WORK/rebuilt_live/events.csv" "$WORK/run/events.csv" "rebuilt (live MCAP) events.csv vs the run's"

check "replay of the live MCAP file --rate 0 into a fresh domain while echo reads it back"
take_domain replay_domain
bg "$WORK/replay_echo.err" sh -c "'$SPY' echo formation/world_tick --domain $replay_domain --timeout 20 >'$WORK/replay_echo.jsonl'"
echo_pid=$BG
"$SPY" replay "$WORK/live.mcap" --rate 0 --domain "$replay_domain" --min-readers 1 --topics formation/world_tick \
  --linger 0.2 2>"$WORK/replay.err" || { cat "$WORK/replay.err" >&2; fail "replay exited $?"; }
log "$(tr '\n' ' ' <"$WORK/replay.err")"
grep -q "no source timestamps (MCAP): ordered and paced by reception time" "$WORK/replay.err" ||
  fail "replay did not say it runs on reception times: $(cat "$WORK/replay.err")"
wait_pid "$echo_pid" 20
expect_rc 0 "$RC" "echo of the replay (ends when the replay's writer leaves)"
py "
import json
rec = [json.loads(l)['sample'] for l in open('$WORK/rec/formation_world_tick.jsonl') if '\"sample\"' in l]
got = [json.loads(l) for l in open('$WORK/replay_echo.jsonl')]
for g in got: g.pop('source_timestamp_ns')
assert len(got) == len(rec) > 0, (len(got), len(rec))
assert got == rec, 'samples differ'
print(f'  {len(got)} ticks echoed, identical to the JSON-lines recording of the run')
" || fail "replayed ticks"
ok "replay of the MCAP file reproduces the recorded ticks"

check "a fresh robot_node --id 2 against the MCAP file: replay --lockstep --skip-robot 2"
steps=$(py "
import json
print(len({json.loads(l)['sample']['step'] for l in open('$WORK/rec/formation_world_tick.jsonl') if '\"sample\"' in l}))
")
[ "$steps" -ge 2000 ] || fail "the recording has $steps ticks (20 s at 0.01 s: 2000 expected)"
# A domain of its own (nothing left of the replay above on it), and the
# robot probes the same participant indices as formation_spy (101).
take_domain lockstep_domain
bg "$WORK/robot2.log" "$BUILD_DIR/robot_node/robot_node" "$scenario" --id 2 --domain "$lockstep_domain" \
  --startup-timeout 30 --max-participants 101
robot_pid=$BG
# --timeout 30: the robot may take its whole --startup-timeout to be ready under load.
"$SPY" replay "$WORK/live.mcap" --rate 0 --lockstep --skip-robot 2 --domain "$lockstep_domain" --linger 0.2 --timeout 30 \
  2>"$WORK/replay_robot.err" || { cat "$WORK/replay_robot.err" "$WORK/robot2.log" >&2; fail "replay --lockstep exited $?"; }
log "$(tail -n 1 "$WORK/replay_robot.err")"
grep -q "$steps outputs of the skipped robots, $steps identical to the recording, 0 different" "$WORK/replay_robot.err" ||
  fail "replay --lockstep: $(cat "$WORK/replay_robot.err")"
wait_pid "$robot_pid" 20
expect_rc 0 "$RC" "robot_node --id 2 against the replay"
ok "the new robot_2 answered all $steps ticks with the MCAP file's outputs, bit for bit"

check "convert JSON lines -> MCAP: @mcap/core sees every JSON-lines record"
"$SPY" convert "$WORK/rec" "$WORK/conv.mcap" 2>"$WORK/convert2.err" || { cat "$WORK/convert2.err" >&2; fail "convert exited $?"; }
read_mcap "$WORK/conv.mcap" >"$WORK/conv.summary.json" || fail "@mcap/core rejected the converted file"
py "
import json
idx = json.load(open('$WORK/rec/recording.json'))
want = {}
for t in idx['topics']:
    lines = [json.loads(l) for l in open('$WORK/rec/' + t['file'])]
    want[t['name']] = [t['type'], sum('sample' in l for l in lines), sum('sample' not in l for l in lines)]
json.dump(want, open('$WORK/conv.want.json', 'w'))
"
compare_counts "$WORK/conv.summary.json" "$WORK/conv.want.json" || fail "converted MCAP file: $(cat "$WORK/conv.summary.json")"
ok "counts per channel = the JSON-lines files' lines"
"$SPY" rebuild "$WORK/conv.mcap" --scenario "$scenario" --out "$WORK/rebuilt_conv" --no-plots 2>"$WORK/rebuild2.err" ||
  { cat "$WORK/rebuild2.err" >&2; fail "rebuild exited $?"; }
same_file "$WORK/rebuilt_conv/trajectory.csv" "$WORK/run/trajectory.csv" "rebuilt (converted MCAP) trajectory.csv vs the run's"
same_file "$WORK/rebuilt_conv/events.csv" "$WORK/run/events.csv" "rebuilt (converted MCAP) events.csv vs the run's"

check "convert MCAP -> JSON lines: the same records in the same order"
"$SPY" convert "$WORK/conv.mcap" "$WORK/back" 2>"$WORK/convert3.err" || { cat "$WORK/convert3.err" >&2; fail "convert exited $?"; }
py "
import json
idx = json.load(open('$WORK/rec/recording.json'))
for t in idx['topics']:
    a = [json.loads(l) for l in open('$WORK/rec/' + t['file'])]
    b = [json.loads(l) for l in open('$WORK/back/' + t['file'])]
    assert len(a) == len(b), (t['name'], len(a), len(b))
    for x, y in zip(a, b):
        assert x.get('sample') == y.get('sample') and x.get('key') == y.get('key'), (t['name'], x, y)
        assert x.get('instance_state') == y.get('instance_state'), (x, y)
        assert abs(x['t_s'] - y['t_s']) < 1e-6, (x['t_s'], y['t_s'])
print('  every topic: same samples, keys and states; reception times within 1 us')
" || fail "JSON lines -> MCAP -> JSON lines"
ok "round trip"

check "truncated and corrupt MCAP files: exit 1, a clear message, nothing written"
size=$(stat -c %s "$WORK/live.mcap")
head -c $((size / 2)) "$WORK/live.mcap" >"$WORK/half.mcap"
head -c $((size - 1)) "$WORK/live.mcap" >"$WORK/short1.mcap"
head -c 8 "$WORK/live.mcap" >"$WORK/magic_only.mcap"
cp "$WORK/live.mcap" "$WORK/flipped.mcap"
# One changed byte in the middle of the data (inside a chunk's records).
printf '\x00' | dd of="$WORK/flipped.mcap" bs=1 seek=$((size / 3)) conv=notrunc status=none
cmp -s "$WORK/flipped.mcap" "$WORK/live.mcap" && printf '\x01' | dd of="$WORK/flipped.mcap" bs=1 seek=$((size / 3)) conv=notrunc status=none
head -c 3000 /dev/urandom >"$WORK/noise.mcap"
for bad in half short1 magic_only flipped noise; do
  for cmd in rebuild convert replay; do
    rc=0
    if [ $cmd = rebuild ]; then
      "$SPY" rebuild "$WORK/$bad.mcap" --scenario "$scenario" --out "$WORK/out_$bad" --no-plots 2>"$WORK/$bad.$cmd.err" || rc=$?
    elif [ $cmd = convert ]; then
      "$SPY" convert "$WORK/$bad.mcap" "$WORK/out_$bad" 2>"$WORK/$bad.$cmd.err" || rc=$?
    else
      "$SPY" replay "$WORK/$bad.mcap" --rate 0 --domain "$replay_domain" --linger 0 2>"$WORK/$bad.$cmd.err" || rc=$?
    fi
    [ "$rc" -eq 1 ] || fail "$cmd $bad.mcap exited $rc: $(cat "$WORK/$bad.$cmd.err")"
    grep -qE "truncated MCAP|corrupt MCAP|not a recording" "$WORK/$bad.$cmd.err" || fail "$cmd $bad.mcap: $(cat "$WORK/$bad.$cmd.err")"
    ls -d "$WORK/out_$bad"* >/dev/null 2>&1 && fail "$cmd $bad.mcap left $(ls -d "$WORK/out_$bad"*)"
  done
  log "$bad.mcap: $(head -1 "$WORK/$bad.rebuild.err")"
  # The independent reader rejects them as well (it is no weaker a check).
  if read_mcap "$WORK/$bad.mcap" >/dev/null 2>&1; then fail "@mcap/core accepted $bad.mcap"; fi
done
ok "every damaged file rejected by rebuild, convert and replay (rebuild, convert: no output)"
