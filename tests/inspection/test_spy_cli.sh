#!/usr/bin/env bash
# formation_spy without a run: --help of every subcommand, the documented exit
# codes of bad command lines, timeouts and bad recordings, and a foreign DDS
# application (ddsperf) whose topic echo must report with its type name and
# refuse to decode (exit 4).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
take_domain domain
log "domain $domain"

check "--help of formation_spy and of every subcommand: exit 0, with the exit codes"
for sub in "" list echo wait-for record rebuild replay; do
  # shellcheck disable=SC2086
  "$SPY" $sub --help >"$WORK/help.txt" 2>&1 || fail "formation_spy $sub --help exited $?"
  grep -q "Exit codes: 0 done" "$WORK/help.txt" || fail "formation_spy $sub --help does not document the exit codes"
done
ok "7 help texts"

rc_of() { RC=0; "$@" >"$WORK/out.txt" 2>"$WORK/err.txt" || RC=$?; }

check "bad command lines: exit 2"
rc_of "$SPY"; expect_rc 2 "$RC" "no subcommand"
rc_of "$SPY" list --bogus; expect_rc 2 "$RC" "unknown option"
rc_of "$SPY" echo; expect_rc 2 "$RC" "echo without a topic"
rc_of "$SPY" wait-for 0; expect_rc 2 "$RC" "wait-for 0"
rc_of "$SPY" echo formation/mission --robot 1 --domain "$domain"; expect_rc 2 "$RC" "--robot on a topic without robot ids"
grep -q "carry no robot id" "$WORK/err.txt" || fail "message: $(cat "$WORK/err.txt")"
rc_of "$SPY" record "$WORK/r" --topics formation/nope --domain "$domain"; expect_rc 2 "$RC" "record --topics with an unknown topic"
ok "exit 2 with a message"

check "timeouts: exit 3 with what was seen"
rc_of "$SPY" wait-for 2 --domain "$domain" --timeout 0.5
expect_rc 3 "$RC" "wait-for on an empty domain"
grep -q "0 of 2 robots alive" "$WORK/err.txt" || fail "wait-for message: $(cat "$WORK/err.txt")"
rc_of "$SPY" echo formation/world_tick --domain "$domain" --timeout 0.5
expect_rc 3 "$RC" "echo of a project topic nobody writes"
grep -q "no writer of 'formation/world_tick' on domain $domain" "$WORK/err.txt" || fail "echo message: $(cat "$WORK/err.txt")"
rc_of "$SPY" echo some/topic --domain "$domain" --timeout 0.5
expect_rc 3 "$RC" "echo of a topic that is not there"
grep -q "topic 'some/topic' not found on domain $domain" "$WORK/err.txt" || fail "echo message: $(cat "$WORK/err.txt")"
ok "exit 3: $(cat "$WORK/err.txt")"

check "recordings: a directory that is not one (exit 1), an existing one is not overwritten (exit 2)"
mkdir -p "$WORK/empty"
rc_of "$SPY" rebuild "$WORK/empty" --scenario "$SCENARIOS/fig2_n4_alpha1.yaml" --out "$WORK/rb"
expect_rc 1 "$RC" "rebuild of a non-recording"
grep -q "is not a recording" "$WORK/err.txt" || fail "message: $(cat "$WORK/err.txt")"
rc_of "$SPY" replay "$WORK/empty" --domain "$domain"
expect_rc 1 "$RC" "replay of a non-recording"
rc_of "$SPY" record "$WORK/rec" --domain "$domain" --duration 0.2 -q
expect_rc 0 "$RC" "record --duration 0.2 on an empty domain"
py "import json; d = json.load(open('$WORK/rec/recording.json')); assert d['complete'] and d['stopped_by'] == 'duration', d"
rc_of "$SPY" record "$WORK/rec" --domain "$domain" --duration 0.2 -q
expect_rc 2 "$RC" "record into an existing recording"
rc_of "$SPY" rebuild "$WORK/rec" --scenario "$SCENARIOS/fig2_n4_alpha1.yaml" --out "$WORK/rb"
expect_rc 1 "$RC" "rebuild of a recording without ticks"
grep -q "no formation/world_tick samples" "$WORK/err.txt" || fail "message: $(cat "$WORK/err.txt")"
[ ! -e "$WORK/rb" ] || [ "$(py "import json; print(json.load(open('$WORK/rb/status.json'))['status'])")" = failed ] ||
  fail "a failed rebuild left a complete run directory"
ok "exit 1 / 2 with a message"

check "a foreign DDS application (ddsperf pub): list shows it, echo reports the type and exits 4"
if ! command -v ddsperf >/dev/null; then
  # The checks above passed, but this one cannot run: the test is a skip
  # (or a failure with FORMATION_REQUIRE_ALL=1), never a pass.
  # shellcheck source=../prerequisites.sh
  source "$SRC/tests/prerequisites.sh"
  missing_prerequisite "ddsperf (Debian: cyclonedds-tools) for the foreign-application check"
fi
bg "$WORK/ddsperf.log" env CYCLONEDDS_URI=file://$LOOPBACK_XML ddsperf -i "$domain" -D 20 pub 10Hz
"$SPY" list --json --domain "$domain" --timeout 1 >"$WORK/list.json" || fail "list exited $?"
py "
import json
d = json.load(open('$WORK/list.json'))
assert [p['process'] for p in d['participants']] == ['ddsperf'], d['participants']
t = {t['name']: t for t in d['topics']}
assert t['DDSPerfRDataKS']['types'] == ['KeyedSeq'] and not t['DDSPerfRDataKS']['project_topic'], t.keys()
" || fail "list of ddsperf: $(head -c 2000 "$WORK/list.json")"
rc_of "$SPY" echo DDSPerfRDataKS --domain "$domain" --timeout 5
expect_rc 4 "$RC" "echo of ddsperf's topic"
grep -q "topic 'DDSPerfRDataKS' is on domain $domain with type 'KeyedSeq' (1 writer, 0 readers), but its samples cannot be decoded" \
  "$WORK/err.txt" || fail "message: $(cat "$WORK/err.txt")"
ok "$(cat "$WORK/err.txt")"
