#!/usr/bin/env bash
# A navigation law written outside the repository: `cmake --install` the
# build into a temporary prefix, build examples/law_plugin against it
# (find_package(formation CONFIG)), run a scenario whose navigation.law is
# plugin:/.../libslot_spring_law.so:slot_spring (after the project's own
# test, test_slot_spring_law.cpp, passes) through formation_sim and
# through the multi-process system (one robot_node per robot, each loading
# the plugin), and check
#   - the law did what it says (every agent settles on its slot, radius_m
#     from the centre at rest, at the angle of its index), and
#   - the multi-process run writes formation_sim's trajectory.csv and
#     events.csv byte for byte;
#   - a missing required parameter of the plugin's schema and an unknown
#     law name in the library are refused with FILE:LINE:COL, exit 2.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
TEST_ARGS="examples/law_plugin"

prefix=$WORK/prefix
check "cmake --install into a temporary prefix: headers, formation::core, the CMake package"
cmake --install "$BUILD_DIR" --prefix "$prefix" >"$WORK/install.log" 2>&1 || { cat "$WORK/install.log" >&2; fail "cmake --install failed"; }
for f in include/formation/laws.hpp include/formation/law_registry.hpp lib/cmake/formation/formationConfig.cmake; do
  [ -f "$prefix/$f" ] || fail "installed prefix lacks $f"
done
ok "installed"

check "examples/law_plugin configures and builds against the prefix"
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$SRC/examples/law_plugin" -B "$WORK/plugin-build" "${generator[@]}" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release >"$WORK/plugin.log" 2>&1 &&
  cmake --build "$WORK/plugin-build" >>"$WORK/plugin.log" 2>&1 || { cat "$WORK/plugin.log" >&2; fail "the plugin did not build"; }
lib=$WORK/plugin-build/libslot_spring_law.so
[ -f "$lib" ] || fail "no $lib"
ok "$(basename "$lib")"

check "the template's own test (ctest in the plugin project) passes"
ctest --test-dir "$WORK/plugin-build" --output-on-failure >"$WORK/plugin-test.log" 2>&1 || { cat "$WORK/plugin-test.log" >&2; fail "the plugin project's test failed"; }
ok "ctest in examples/law_plugin"

scenario=$WORK/slot_spring.yaml
cat >"$scenario" <<YAML
name: slot_spring
kind: navigation
duration_s: 15.0
sample_time_s: 0.01
navigation:
  law: "plugin:$lib:slot_spring"
  params: {stiffness_Npm: 4.0, radius_m: 1.5}
centre:
  position_m: [1.0, -1.0]
  law: {kind: none}
robots:
  - {id: 3, position_m: [0.0, 2.0]}
  - {id: 7, position_m: [3.0, 1.0]}
  - {id: 9, position_m: [-2.0, -2.0]}
YAML

check "formation_sim runs the plugin law; every agent ends on its slot"
run_sim "$scenario" "$WORK/sim"
py "
import csv, math
rows = [r for r in csv.DictReader(open('$WORK/sim/trajectory.csv'))]
last = max(float(r['time_s']) for r in rows)
end = sorted((r for r in rows if float(r['time_s']) == last), key=lambda r: int(r['robot_id']))
assert len(end) == 3, end
for i, r in enumerate(end):
    want = (1.0 + 1.5 * math.cos(2 * math.pi * i / 3), -1.0 + 1.5 * math.sin(2 * math.pi * i / 3))
    got = (float(r['nav_x_m']), float(r['nav_y_m']))
    err = math.hypot(got[0] - want[0], got[1] - want[1])
    # Each agent is a damped spring to its slot (k = 4, M = 1, B + k_d = 10:
    # roots -0.417 and -9.58 1/s): after 15 s the slow mode leaves
    # exp(-0.417 * 15) = 0.0019 of the (< 5 m) start offset, < 0.01 m.
    assert err < 0.02, (r['robot_id'], got, want, err)
print('  ok: robots', [r['robot_id'] for r in end], 'on their slots')
" || fail "the plugin law did not place the agents on their slots"

check "the multi-process run (each robot_node loads the plugin) == formation_sim, byte for byte"
run_mp "$scenario" "$WORK/mp"
expect_complete "$WORK/mp"
for f in trajectory.csv events.csv; do
  same_file "$WORK/sim/$f" "$WORK/mp/$f" "$f"
done

# refused NAME SED_SCRIPT PATTERN: the scenario edited by SED_SCRIPT is
# refused by formation_sim with exit 2 and a message matching PATTERN.
refused() {
  local name=$1 rc=0
  sed "$2" "$scenario" >"$WORK/$name.yaml"
  "$SIM" "$WORK/$name.yaml" --out "$WORK/$name" --no-plots -q >"$WORK/$name.out" 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || { cat "$WORK/$name.out" >&2; fail "exit $rc, expected 2"; }
  grep -q "$3" "$WORK/$name.out" || { cat "$WORK/$name.out" >&2; fail "no FILE:LINE:COL message matching: $3"; }
  ok "$(grep -m1 "$3" "$WORK/$name.out")"
}
check "a missing required parameter of the plugin's schema: FILE:LINE:COL, exit 2"
refused missing '/params:/d' "missing.yaml:6:8: navigation.params.stiffness_Npm: missing"
check "a law the library does not have: FILE:LINE:COL, exit 2"
refused unknown 's/:slot_spring"/:nosuch"/' \
  "unknown.yaml:6:[0-9]*: navigation.law: .*has no navigation law 'nosuch' (it has: slot_spring)"
echo "PASS: $TEST_ARGS"
