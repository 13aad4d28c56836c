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
