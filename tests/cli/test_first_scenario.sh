#!/usr/bin/env bash
# The walk-through of docs/scenarios.md ("Your first scenario"):
# examples/scenarios/first_scenario.yaml extends the repaired integrated
# scenario. Checks that --print-scenario shows the merge the rules say
# (inherited keys, merged mappings, replaced lists), that a run of the
# extending file and a run of its printed merge are the same bits (a chain
# of three files, cut to a short duration), that the run starts where the
# file says, and that a rerun into the same output needs --force.
set -euo pipefail
build=${BUILD_DIR:?BUILD_DIR must point at the build directory}
src=${SOURCE_DIR:?SOURCE_DIR must point at the source tree}
sim=$build/sim/formation_sim
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
example=$src/examples/scenarios/first_scenario.yaml

# 1. The merged scenario.
"$sim" "$example" --print-scenario >"$tmp/merged.yaml" || fail "--print-scenario exited $?"
/usr/bin/python3 - "$tmp/merged.yaml" "$src/scenarios/integrated_alpha3_obstacle.yaml" <<'PY' || fail "merge"
import sys, yaml
merged, base = (yaml.safe_load(open(p)) for p in sys.argv[1:])
assert "extends" not in merged, merged
assert merged["name"] == "first_scenario", merged["name"]
assert len(merged["robots"]) == 5 and len(merged["obstacles"]) == 2  # lists replaced
assert merged["centre"]["law"] == {"kind": "constant", "force_N": [7.0, 4.0]}  # merged
assert merged["centre"]["position_m"] == base["centre"]["position_m"]        # inherited
for key in ("kind", "schedule", "tracking", "robot", "avoidance", "formation", "agent"):
    assert merged[key] == base[key], key                                     # inherited
assert merged["duration_s"] == 120.0
PY
echo "ok: --print-scenario merges as documented"

# 2. A chain of three files (short duration) and its printed merge run to the same bits.
printf 'extends: %s\nduration_s: 24.0\n' "$example" >"$tmp/short.yaml"
"$sim" "$tmp/short.yaml" --print-scenario >"$tmp/short_merged.yaml"
"$sim" "$tmp/short.yaml" --out "$tmp/a" --no-plots -q || fail "run of the chain"
"$sim" "$tmp/short_merged.yaml" --out "$tmp/b" --no-plots -q || fail "run of the merged file"
cmp "$tmp/a/trajectory.csv" "$tmp/b/trajectory.csv" || fail "the merged file runs differently"
cmp "$tmp/a/events.csv" "$tmp/b/events.csv" || fail "the merged file's events differ"
grep -q '"complete"' "$tmp/a/status.json" || fail "run not complete"
# The run's scenario.yaml stands on its own: the merged scenario, no extends:.
/usr/bin/python3 -c 'import sys, yaml; a, b = (yaml.safe_load(open(p)) for p in sys.argv[1:]); sys.exit(a != b)' \
  "$tmp/a/scenario.yaml" "$tmp/short_merged.yaml" || fail "the run's scenario.yaml is not the merged scenario"
echo "ok: the chain and its merged print give the same trajectory, byte for byte"

# 3. The run starts where the file says: five robots at their positions,
# and it lasts the duration of the last file of the chain (not the 120 s
# of the example nor the 180 s of the base).
/usr/bin/python3 - "$tmp/a/trajectory.csv" "$tmp/merged.yaml" <<'PY' || fail "start"
import csv, sys, yaml
rows = list(csv.DictReader(open(sys.argv[1])))
merged = yaml.safe_load(open(sys.argv[2]))
robots = {r["id"]: r["position_m"] for r in merged["robots"]}
t0 = [r for r in rows if float(r["time_s"]) == 0.0]
assert sorted(int(r["robot_id"]) for r in t0) == sorted(robots), t0
for r in t0:
    assert [float(r["x_m"]), float(r["y_m"])] == robots[int(r["robot_id"])], r
# Samples 0 .. K-1 of K = duration / dt: the last is one sample before 24 s.
dt = merged["sample_time_s"]
last = max(float(r["time_s"]) for r in rows)
assert abs(last - (24.0 - dt)) < 1e-9, last
PY
echo "ok: five robots start at the file's positions; the run lasts the chain's 24 s"

# 4. No rerun replaces the output without --force.
before=$(sha256sum <"$tmp/a/trajectory.csv")
set +e
"$sim" "$tmp/short.yaml" --out "$tmp/a" --no-plots -q 2>"$tmp/err"
rc=$?
set -e
[ $rc -eq 2 ] && grep -q "already exists (use --force to replace it)" "$tmp/err" || fail "rerun: exit $rc"
[ "$(sha256sum <"$tmp/a/trajectory.csv")" = "$before" ] || fail "the refused rerun changed the output"
"$sim" "$tmp/short.yaml" --out "$tmp/a" --no-plots -q --force || fail "--force rerun"
echo "ok: a rerun needs --force"
