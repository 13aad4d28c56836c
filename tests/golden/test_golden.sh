#!/usr/bin/env bash
# Golden trajectory hashes: runs scenarios/NAME.yaml through formation_sim
# (--no-plots) and compares the SHA-256 of its trajectory.csv and events.csv
# with the line of NAME in trajectory_hashes.txt. The byte-identity tests
# compare formation_sim with the multi-process nodes, so a change that moves
# both the same way passes them; this test pins the numbers themselves.
# On a mismatch it prints the scenario and the actual hashes. The expected
# values change only in a commit that says why (trajectory_hashes.txt).
#
# Usage: test_golden.sh NAME     one scenario
#        test_golden.sh --complete   every scenario has a line, every line a scenario
#        test_golden.sh --print      the lines for every scenario, as now computed
# Environment: BUILD_DIR (default <source>/build).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
build=${BUILD_DIR:-$src/build}
sim=$build/sim/formation_sim
table=$here/trajectory_hashes.txt
[ -x "$sim" ] || { echo "FAIL: missing $sim" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/formation_golden.XXXXXX")
trap 'rm -rf "$work"' EXIT

# hashes NAME: "NAME TRAJECTORY_SHA256 EVENTS_SHA256" as formation_sim makes them now.
hashes() {
  local name=$1 out=$work/$1
  "$sim" "$src/scenarios/$name.yaml" --out "$out" --no-plots -q >"$out.log" 2>&1 || {
    cat "$out.log" >&2
    echo "FAIL: formation_sim scenarios/$name.yaml failed" >&2
    exit 1
  }
  echo "$name $(sha256sum <"$out/trajectory.csv" | cut -d' ' -f1) $(sha256sum <"$out/events.csv" | cut -d' ' -f1)"
}

expected() { awk -v n="$1" '!/^#/ && $1 == n { print; found = 1 } END { exit !found }' "$table"; }

case "${1:?usage: test_golden.sh NAME | --complete | --print}" in
  --print)
    for f in "$src"/scenarios/*.yaml; do hashes "$(basename "$f" .yaml)"; done
    ;;
  --complete)
    rc=0
    for f in "$src"/scenarios/*.yaml; do
      n=$(basename "$f" .yaml)
      expected "$n" >/dev/null || { echo "FAIL: scenarios/$n.yaml has no line in $table (add one, computed with --print, in a commit that says why)" >&2; rc=1; }
    done
    while read -r n _; do
      [ -f "$src/scenarios/$n.yaml" ] || { echo "FAIL: $table names $n, which is not in scenarios/" >&2; rc=1; }
    done < <(grep -v '^#' "$table" | grep -v '^[[:space:]]*$')
    [ $rc -eq 0 ] && echo "PASS: every scenario has its golden hashes ($(ls "$src"/scenarios/*.yaml | wc -l) scenarios)"
    exit $rc
    ;;
  *)
    name=$1
    want=$(expected "$name") || { echo "FAIL: no line for $name in $table" >&2; exit 1; }
    got=$(hashes "$name")
    if [ "$got" = "$(echo "$want" | tr -s ' ')" ]; then
      echo "PASS: $name: trajectory.csv and events.csv as pinned ($(wc -l <"$work/$name/trajectory.csv") trajectory lines)"
      exit 0
    fi
    read -r _ want_t want_e <<<"$want"
    read -r _ got_t got_e <<<"$got"
    echo "FAIL: scenarios/$name.yaml through formation_sim no longer gives the pinned output:" >&2
    [ "$got_t" = "$want_t" ] || echo "  trajectory.csv sha256 $got_t (expected $want_t; $(wc -l <"$work/$name/trajectory.csv") lines)" >&2
    [ "$got_e" = "$want_e" ] || echo "  events.csv     sha256 $got_e (expected $want_e; $(wc -l <"$work/$name/events.csv") lines)" >&2
    echo "  actual line: $got" >&2
    echo "  If the change is intended, replace the line in tests/golden/trajectory_hashes.txt in a commit that says why." >&2
    exit 1
    ;;
esac
