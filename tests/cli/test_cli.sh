#!/usr/bin/env bash
# Command-line behaviour of every program: --help works, a bad scenario is
# rejected with FILE:LINE:COLUMN: KEY and exit code 2, and leaves nothing behind.
set -euo pipefail
build=${BUILD_DIR:?BUILD_DIR must point at the build directory}
src=${SOURCE_DIR:?SOURCE_DIR must point at the source tree}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

programs=("$build/sim/formation_sim" "$build/world_node/world_node" "$build/robot_node/robot_node"
          "$build/planner_node/planner_node")
for p in "${programs[@]}"; do
  [ -x "$p" ] || fail "missing $p"
  "$p" --help >"$tmp/help" 2>&1 || fail "$p --help exited non-zero"
  grep -q "scenario" "$tmp/help" || fail "$p --help does not describe its scenario argument"
  echo "ok: $(basename "$p") --help"
done

# A usage error is exit code 2 for every program (not CLI11's own codes).
usage_error() {  # PROGRAM ARGS...: exit code 2, and stderr names the option
  local p=$1 rc
  shift
  set +e
  "$p" "$@" --no-such-option >"$tmp/err" 2>&1
  rc=$?
  set -e
  [ $rc -eq 2 ] || { cat "$tmp/err"; fail "$(basename "$p") --no-such-option: exit code $rc, expected 2"; }
  grep -q "no-such-option" "$tmp/err" || { cat "$tmp/err"; fail "$(basename "$p"): the usage error does not name the option"; }
}
scenario=$src/scenarios/fig2_n3_alpha1.yaml
usage_error "$build/sim/formation_sim" "$scenario"
usage_error "$build/world_node/world_node" "$scenario"
usage_error "$build/robot_node/robot_node" "$scenario" --id 1
usage_error "$build/planner_node/planner_node" "$scenario"
usage_error "$build/sweep/formation_sweep" "$scenario"
usage_error "$build/tools/formation_spy/formation_spy" list
set +e
"$build/world_node/world_node" "$src/scenarios/fig2_n3_alpha1.yaml" --pace 2 --realtime >"$tmp/err" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || { cat "$tmp/err"; fail "world_node --pace with --realtime: exit code $rc, expected 2"; }
echo "ok: usage errors exit 2 (unknown option; world_node --pace with --realtime)"

# A scenario with an unknown key on line 3.
cat >"$tmp/bad.yaml" <<'YAML'
name: bad
duration_s: 1.0
formaton: {alpha_m: 1.0}
robots:
  - {id: 1, position_m: [0, 2]}
  - {id: 2, position_m: [1, 2]}
YAML
for p in "$build/sim/formation_sim" "$build/world_node/world_node"; do
  set +e
  "$p" "$tmp/bad.yaml" --out "$tmp/out" >"$tmp/err" 2>&1
  rc=$?
  set -e
  [ $rc -eq 2 ] || fail "$(basename "$p"): bad scenario exit code $rc, expected 2"
  grep -q "bad.yaml:3:1: formaton: unknown key" "$tmp/err" || { cat "$tmp/err"; fail "$(basename "$p"): message lacks file:line:col: key"; }
  [ ! -e "$tmp/out" ] && [ ! -e "$tmp/out.partial" ] || fail "$(basename "$p"): left an output directory behind"
  echo "ok: $(basename "$p") rejects a bad scenario (exit 2, file:line:col: key, nothing written)"
done

# Holes found from outside, at the programs that load scenarios: a key twice
# (nested), a binary file, two robots at one point. Exit 2, FILE:LINE:COL,
# and only printable text on the terminal (no raw control byte, valid UTF-8).
cat >"$tmp/dup.yaml" <<'YAML'
name: dup
duration_s: 1.0
formation:
  alpha_m: 1.0
  k_sk: 10.0
  alpha_m: 3.0
robots:
  - {id: 1, position_m: [0, 2]}
  - {id: 2, position_m: [1, 2]}
YAML
printf 'name: "\033]0;title\007\033[2J"\nduration_s: \033[31m\377\376 1\n\000\001\002\n' >"$tmp/bin.yaml"
/usr/bin/python3 -c "import sys; sys.stdout.buffer.write(bytes(range(256)) * 8)" >>"$tmp/bin.yaml"
cat >"$tmp/same.yaml" <<'YAML'
name: same
duration_s: 1.0
robots:
  - {id: 1, position_m: [0, 2]}
  - {id: 2, position_m: [0, 2]}
YAML
printable() {  # printable FILE: only printable text and line breaks, valid UTF-8
  /usr/bin/python3 - "$1" <<'PY'
import sys, unicodedata
data = open(sys.argv[1], "rb").read()
try:
    text = data.decode("utf-8")
except UnicodeDecodeError as e:
    sys.exit(f"invalid UTF-8 at byte {e.start}: {data[max(0, e.start - 20):e.start + 5]!r}")
bad = [c for c in text if c != "\n" and unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp")]
sys.exit(f"control characters {bad[:5]!r} in {text[:300]!r}" if bad else 0)
PY
}
for p in "$build/sim/formation_sim" "$build/world_node/world_node" "$build/robot_node/robot_node" \
         "$build/planner_node/planner_node"; do
  name=$(basename "$p")
  extra=(); [ "$name" = robot_node ] && extra=(--id 1)
  [ "$name" = formation_sim ] || [ "$name" = world_node ] && extra+=(--out "$tmp/out")
  for case in "dup.yaml:6:3: formation.alpha_m: duplicate key, first at line 4" \
              "bin.yaml:" \
              "same.yaml:5:25: robots[1].position_m: robot 2 starts 0 m from robot 1"; do
    file=${case%%:*}
    set +e
    timeout 20 "$p" "$tmp/$file" "${extra[@]}" >"$tmp/err" 2>&1
    rc=$?
    set -e
    [ $rc -eq 2 ] || { cat -v "$tmp/err"; fail "$name $file: exit code $rc, expected 2"; }
    grep -qF -- "$case" "$tmp/err" || { cat -v "$tmp/err"; fail "$name $file: message lacks '$case'"; }
    printable "$tmp/err" || fail "$name $file: raw bytes reach the terminal"
    [ ! -e "$tmp/out" ] && [ ! -e "$tmp/out.partial" ] || fail "$name $file: left an output directory behind"
  done
  echo "ok: $name rejects duplicate keys, binary input (escaped), coinciding robots (exit 2)"
done

# A good run leaves a complete run directory, and refuses to overwrite a
# directory that is not a run directory.
"$build/sim/formation_sim" "$src/scenarios/fig2_n3_alpha1.yaml" --out "$tmp/run" --no-plots --quiet
grep -q '"complete"' "$tmp/run/status.json" || fail "run not marked complete"
for f in trajectory.csv events.csv metrics.json obstacles.csv scenario.yaml; do
  [ -s "$tmp/run/$f" ] || [ "$f" = events.csv ] || fail "missing $f"
done
# An existing output is never replaced without --force (exit 2, untouched);
# with --force a run directory is replaced, a foreign directory still not.
sum_before=$(sha256sum <"$tmp/run/trajectory.csv")
set +e
"$build/sim/formation_sim" "$src/scenarios/fig2_n4_alpha1.yaml" --out "$tmp/run" --no-plots --quiet 2>"$tmp/err"
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "$tmp/run already exists (use --force to replace it)" "$tmp/err" ||
  { cat "$tmp/err"; fail "rerun into an existing run directory: exit $rc"; }
[ "$(sha256sum <"$tmp/run/trajectory.csv")" = "$sum_before" ] || fail "refused rerun changed the run"
"$build/sim/formation_sim" "$src/scenarios/fig2_n4_alpha1.yaml" --out "$tmp/run" --no-plots --quiet --force
[ "$(sha256sum <"$tmp/run/trajectory.csv")" != "$sum_before" ] || fail "--force did not replace the run"
mkdir -p "$tmp/precious" && echo keep >"$tmp/precious/notes.txt"
for force in "" --force; do
  set +e
  "$build/sim/formation_sim" "$src/scenarios/fig2_n3_alpha1.yaml" --out "$tmp/precious" --no-plots --quiet $force 2>"$tmp/err"
  rc=$?
  set -e
  [ $rc -ne 0 ] && [ -f "$tmp/precious/notes.txt" ] || fail "overwrote a directory that is not a run directory"
  if [ -z "$force" ]; then grep -q "already exists" "$tmp/err"; else grep -q "not a run directory" "$tmp/err"; fi ||
    { cat "$tmp/err"; fail "no clear message for an existing foreign directory ($force)"; }
done
echo "ok: run directory complete; no rerun replaces it without --force; foreign directories are never replaced"

# A diverged run fails loudly: integrated_alpha3_obstacle without the agent
# speed limit (the navigation state stops being finite about 65 s in) exits
# 1 with an error naming the robot, the step and the quantity, and its run
# directory is marked failed with that reason and holds no non-finite row.
sed -e 's/^agent: {max_speed_mps: 1.5}/agent: {max_speed_mps: 0.0}/' -e 's/^duration_s: 180.0/duration_s: 90.0/' \
  "$src/scenarios/integrated_alpha3_obstacle.yaml" >"$tmp/diverges.yaml"
grep -q "max_speed_mps: 0.0" "$tmp/diverges.yaml" || fail "diverging scenario not made"
set +e
"$build/sim/formation_sim" "$tmp/diverges.yaml" --out "$tmp/diverged" --no-plots --quiet 2>"$tmp/err"
rc=$?
set -e
[ $rc -eq 1 ] || { cat "$tmp/err"; fail "diverged run: exit code $rc, expected 1"; }
grep -Eq "the run diverged: robot [0-9]+, step [0-9]+ \(t = [0-9.]+ s\): [a-z_]+ = " "$tmp/err" ||
  { cat "$tmp/err"; fail "diverged run: the error does not name robot, step and quantity"; }
grep -q '"failed"' "$tmp/diverged/status.json" && grep -q "the run diverged" "$tmp/diverged/status.json" ||
  fail "diverged run not marked failed with its reason"
! grep -qi "nan\|inf" "$tmp/diverged/trajectory.csv" || fail "diverged run wrote non-finite rows"
echo "ok: a diverged run exits 1, names robot, step and quantity, and is marked failed"
