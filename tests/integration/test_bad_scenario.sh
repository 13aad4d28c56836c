#!/usr/bin/env bash
# A bad scenario: run_scenario.sh exits non-zero with world_node's
# FILE:LINE:COLUMN: KEY: problem message, starts nothing and leaves no run
# directory (nor its logs).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# A value out of range, and a file that is not even YAML.
sed 's/^  alpha_m: 1.0 /  alpha_m: -1.0 /' "$SCENARIOS/fig2_n4_alpha1.yaml" >"$WORK/bad_value.yaml"
grep -q "alpha_m: -1.0" "$WORK/bad_value.yaml" || fail "could not make the bad scenario"
printf 'name: bad_syntax\nkind: navigation\nrobots: [\n' >"$WORK/bad_syntax.yaml"
line_value=$(grep -n "alpha_m: -1.0" "$WORK/bad_value.yaml" | cut -d: -f1)

for bad in bad_value bad_syntax; do
  out=$WORK/run_$bad
  run_mp "$WORK/$bad.yaml" "$out"
  check "$bad.yaml: non-zero exit"
  [ "$RC" -ne 0 ] || fail "exit 0"
  ok "exit $RC"
  check "$bad.yaml: world_node's FILE:LINE:COLUMN message"
  case $bad in
    bad_value) pattern="$bad.yaml:$line_value:[0-9]+: formation.alpha_m: " ;;
    bad_syntax) pattern="$bad.yaml:[0-9]+:[0-9]+: " ;;
  esac
  grep -E "\[world\] error: .*$pattern" "$out.out" || { cat "$out.out" >&2; fail "no '$pattern' message from world_node"; }
  ok "message found"
  check "$bad.yaml: no run directory, no logs, nothing started"
  for d in "$out" "$out.partial" "$out.logs"; do [ ! -e "$d" ] || fail "$d exists"; done
  no_match "$out.out" "on DDS domain" "processes were started"
  ok "none"
done

# The exchange mode (scenario network.exchange, run_scenario.sh --exchange):
# an unknown one, and relay with the real-time clock, are refused before
# anything starts.
cp "$SCENARIOS/fig2_n4_alpha1.yaml" "$WORK/bad_exchange.yaml"
printf 'network: {exchange: star}\n' >>"$WORK/bad_exchange.yaml"
line_exchange=$(grep -n "^network:" "$WORK/bad_exchange.yaml" | cut -d: -f1)
sed 's/^network: .*/network: {exchange: relay}/' "$WORK/bad_exchange.yaml" >"$WORK/relay.yaml"
expect_refused() {  # expect_refused OUT PATTERN WHAT
  local out=$1 pattern=$2 what=$3
  check "$what: refused (exit 2) with '$pattern', nothing started"
  [ "$RC" -eq 2 ] || { cat "$out.out" >&2; fail "exit $RC"; }
  grep -qE -- "$pattern" "$out.out" || { cat "$out.out" >&2; fail "no '$pattern'"; }
  for d in "$out" "$out.partial" "$out.logs"; do [ ! -e "$d" ] || fail "$d exists"; done
  no_match "$out.out" "on DDS domain" "processes were started"
  ok "exit 2: $(grep -E -- "$pattern" "$out.out" | head -1 | sed 's/^.*\] //')"
}
run_mp "$WORK/bad_exchange.yaml" "$WORK/run_bad_exchange"
expect_refused "$WORK/run_bad_exchange" \
  "\[world\] error: .*bad_exchange.yaml:$line_exchange:[0-9]+: network.exchange: expected one of direct, relay, got star" \
  "network.exchange: star"
run_mp "$SCENARIOS/fig2_n4_alpha1.yaml" "$WORK/run_bad_option" --exchange star
expect_refused "$WORK/run_bad_option" "--exchange needs direct or relay" "--exchange star"
run_mp "$SCENARIOS/fig2_n4_alpha1.yaml" "$WORK/run_relay_rt" --exchange relay --realtime
expect_refused "$WORK/run_relay_rt" "--exchange relay and --realtime exclude each other" "--exchange relay --realtime"
run_mp "$WORK/relay.yaml" "$WORK/run_relay_scenario_rt" --realtime
expect_refused "$WORK/run_relay_scenario_rt" "\[world\] error: --realtime with exchange relay" \
  "a scenario with network.exchange relay, run with --realtime"
# Discovery hub binds fixed participant indices: a domain whose ports reach
# the kernel's ephemeral range is refused, naming the highest domain that fits.
ephemeral_low=$(cut -f1 /proc/sys/net/ipv4/ip_local_port_range)
if [ "$("$BUILD_DIR/launcher/formation_launch" port --domain 230 --index 0)" -ge "$ephemeral_low" ]; then
  run_mp "$SCENARIOS/fig2_n4_alpha1.yaml" "$WORK/run_hub_domain" --exchange relay --domain 230
  expect_refused "$WORK/run_hub_domain" "DDS domain 230: .* inside the ephemeral range from $ephemeral_low; use --domain [0-9]+ or lower" \
    "discovery hub on domain 230"
fi
# A team too stiff for its sample time (docs/model.md#the-held-exchange):
# the 64-robot team at 10 ms is refused at its sample_time_s, nothing started.
sed 's/^sample_time_s: 0.001$/sample_time_s: 0.01/' "$SCENARIOS/team64_alpha3.yaml" >"$WORK/stiff.yaml"
line_stiff=$(grep -n "^sample_time_s: 0.01$" "$WORK/stiff.yaml" | cut -d: -f1)
[ -n "$line_stiff" ] || fail "could not make the stiff scenario"
run_mp "$WORK/stiff.yaml" "$WORK/run_stiff"
expect_refused "$WORK/run_stiff" \
  "\[world\] error: .*stiff.yaml:$line_stiff:[0-9]+: sample_time_s: too long for this team: .*K_c dt / \(B \+ k_d\) = 80\.[0-9]+ is beyond 20" \
  "64 robots at alpha = 3 with sample_time_s 0.01"
# An existing run directory is not replaced without --force: exit 2, the
# directory untouched, nothing started (no OUT.logs either).
mkdir -p "$WORK/run_exists"
echo kept >"$WORK/run_exists/marker"
run_mp "$SCENARIOS/fig2_n4_alpha1.yaml" "$WORK/run_exists"
check "an existing --out without --force: refused (exit 2), left as it was, nothing started"
[ "$RC" -eq 2 ] || { cat "$WORK/run_exists.out" >&2; fail "exit $RC"; }
grep -q "run directory $WORK/run_exists exists (nothing started; --force replaces it)" "$WORK/run_exists.out" ||
  { cat "$WORK/run_exists.out" >&2; fail "no 'exists ... --force' message"; }
[ "$(cat "$WORK/run_exists/marker")" = kept ] && [ "$(ls "$WORK/run_exists")" = marker ] || fail "$WORK/run_exists changed"
[ ! -e "$WORK/run_exists.logs" ] || fail "$WORK/run_exists.logs made"
no_match "$WORK/run_exists.out" "on DDS domain" "processes were started"
ok "refused: $(grep -o 'run directory .* exists.*' "$WORK/run_exists.out")"
