#!/usr/bin/env bash
# Real-time mode: a short navigation scenario paced by the wall clock, with
# robot_2 frozen (SIGSTOP) for FREEZE_S (default 0.5 s, within the 2 s lease)
# after the first second. The run completes with nobody lost and every robot
# exit 0; metrics.json says dds.clock "realtime"; the world counted robot_2's
# outputs that missed their tick (at least half the ticks of the freeze) and
# held its last output meanwhile, so the trajectory differs from
# formation_sim's; the trajectory still has a row per robot per sample and
# the run took at least its simulated duration of wall time.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
scenario=$SCENARIOS/fig2_n4_alpha1.yaml
out=$WORK/run
duration=$(scenario_get "$scenario" "s['duration_s']")
dt=$(scenario_get "$scenario" "s['sample_time_s']")
n=$(scenario_get "$scenario" "len(s['robots'])")
frozen_s=${FREEZE_S:-0.5}
victim=2

run_sim "$scenario" "$WORK/sim"
start_run "$scenario" "$out" --realtime --lease 2
wait_for_rows "$out" "$(py "print(1 + $n * (round(1.0 / $dt) + 1))")" 60
pid=$(pid_of "$out" "robot_$victim")
kill -STOP "$pid"
t_stop=$(date +%s.%N)
sleep "$frozen_s"
kill -CONT "$pid"
stopped_s=$(awk -v a="$t_stop" -v b="$(date +%s.%N)" 'BEGIN { printf "%.3f", b - a }')
log "robot_$victim (pid $pid) stopped for $stopped_s s"
wait_run
expect_complete "$out"

check "nobody lost, every process exit 0"
[ "$(json_get "$out/metrics.json" "len(d['dds']['lost'])")" -eq 0 ] || fail "lost: $(json_get "$out/metrics.json" "d['dds']['lost']")"
for name in planner $(seq -f "robot_%g" 1 "$n"); do
  [ "$(exit_of "$out" "$name")" = 0 ] || fail "$name: exit '$(exit_of "$out" "$name")'"
done
ok "none lost, all exit 0"

check "metrics.json: dds.clock is realtime; robot_$victim's late samples cover the freeze"
[ "$(json_get "$out/metrics.json" "d['dds']['clock']")" = realtime ] || fail "dds.clock: $(json_get "$out/metrics.json" "d['dds']['clock']")"
py "
import json, sys
d = json.load(open('$out/metrics.json'))
robots = {r['robot_id']: r['late_samples'] for r in d['dds']['robots']}
# Every tick of the freeze misses its deadline (the world holds robot_$victim's
# last output): at least half of them, whatever the load.
least = int(0.5 * $stopped_s / $dt)
print(f'  late samples per robot: {robots}; robot $victim frozen {$stopped_s} s = {round($stopped_s / $dt)} ticks, at least {least} late')
bad = []
if sorted(robots) != list(range(1, $n + 1)): bad.append(f'robots {sorted(robots)}')
if any(not isinstance(v, int) or v < 0 for v in robots.values()): bad.append('a count that is not a non-negative integer')
if robots.get($victim, 0) < least: bad.append(f'robot $victim: {robots.get($victim)} late samples, fewer than {least}')
if bad: print('FAIL: ' + '; '.join(bad), file=sys.stderr); sys.exit(1)" || fail "late samples"
ok "late samples counted"

check "the world held robot_$victim's last output: the trajectory differs from formation_sim's"
[ -f "$WORK/sim/trajectory.csv" ] && [ -f "$out/trajectory.csv" ] || fail "missing trajectory.csv"
! cmp -s "$WORK/sim/trajectory.csv" "$out/trajectory.csv" || fail "identical to formation_sim's despite a frozen robot"
ok "differs"

check "the trajectory has one row per robot per sample"
expected=$(rows_expected "$scenario")
[ "$(wc -l <"$out/trajectory.csv")" -eq "$expected" ] || fail "$(wc -l <"$out/trajectory.csv") lines, expected $expected"
ok "$expected lines"

# Paced by the wall clock: the run cannot take less than its duration.
check "the run took at least its simulated duration ($duration s) of wall time"
wall=$(json_get "$out/metrics.json" "d['timing']['wall_s']")
py "import sys; sys.exit(0 if $wall >= 0.99 * $duration else 1)" || fail "wall time $wall s"
ok "wall time $wall s (metrics.json timing)"
[ -z "$(live_node_pids "$out")" ] || fail "node processes still running: $(live_node_pids "$out" | tr "\n" " ")"
