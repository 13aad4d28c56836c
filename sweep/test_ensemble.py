#!/usr/bin/python3
"""formation_sweep ensemble, reduced (a few short runs): the same seed gives
the same bytes whatever --jobs; run r is the same whatever --runs and the
other families; every draw lies in the range ensemble.json declares; the
scenario --emit-scenario writes is the run (formation_sim on it measures
what runs.csv says); the tables of tools/ensemble_report.py count what the
rows say; usage errors exit 2.

    test_ensemble.py FORMATION_SWEEP SOURCE_DIR [FORMATION_SIM]
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import yaml

sweep, root = sys.argv[1], sys.argv[2]
sim = sys.argv[3] if len(sys.argv) > 3 else os.path.join(os.path.dirname(os.path.dirname(sweep)),
                                                         "sim", "formation_sim")
sys.path.insert(0, os.path.join(root, "tools"))
import ensemble_report  # noqa: E402

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def ensemble(scenario, out, *args):
    p = subprocess.run([sweep, "ensemble", scenario, "--out", out, *args], capture_output=True,
                       text=True)
    if p.returncode != 0:
        sys.exit(f"ensemble {args} failed ({p.returncode}): {p.stderr}")
    with open(os.path.join(out, "runs.csv"), "rb") as f:
        data = f.read()
    with open(os.path.join(out, "ensemble.json"), encoding="utf-8") as f:
        manifest = json.load(f)
    return data, list(csv.DictReader(data.decode().splitlines())), manifest


with tempfile.TemporaryDirectory() as tmp:
    # The repaired scenario, shortened: 25 s covers the hold and a few
    # batches, so that the tracker switches modes and the governor acts.
    with open(os.path.join(root, "scenarios", "integrated_alpha3_obstacle.yaml"),
              encoding="utf-8") as f:
        doc = yaml.safe_load(f)
    doc["duration_s"] = 25.0
    short = os.path.join(tmp, "short.yaml")
    with open(short, "w", encoding="utf-8") as f:
        yaml.safe_dump(doc, f, sort_keys=False)

    # 1. Same seed, same bytes, whatever --jobs; another seed, other draws.
    a, rows_a, man = ensemble(short, os.path.join(tmp, "a"), "--runs", "4", "--seed", "5",
                              "-j", "1")
    b, _, _ = ensemble(short, os.path.join(tmp, "b"), "--runs", "4", "--seed", "5", "-j", "2")
    check(a == b, "runs.csv differs between two runs of seed 5 (-j 1 and -j 2)")
    c, rows_c, _ = ensemble(short, os.path.join(tmp, "c"), "--runs", "4", "--seed", "6")
    draws = ["robots", "max_start_offset_m", "obstacle_dx_m", "governor_fraction",
             "disturbance_left_Nm", "plant_mass_factor"]
    check(all(rows_a[i][k] != rows_c[i][k] for i in range(4) for k in draws[1:]),
          "seeds 5 and 6 drew some equal values")
    check(all(r["status"] == "ok" for r in rows_a), [r["status"] for r in rows_a])

    # 2. Run r does not depend on --runs, nor on the other families' draws.
    _, rows_2, _ = ensemble(short, os.path.join(tmp, "d"), "--runs", "2", "--seed", "5")
    check(rows_2 == rows_a[:2], "runs 0-1 of --runs 2 differ from those of --runs 4")
    _, rows_m, man_m = ensemble(short, os.path.join(tmp, "m"), "--runs", "2", "--seed", "5",
                                "--families", "mismatch")
    check(man_m["families"] == ["mismatch"], man_m["families"])
    for i in range(2):
        check(rows_m[i]["plant_mass_factor"] == rows_a[i]["plant_mass_factor"] and
              rows_m[i]["plant_inertia_factor"] == rows_a[i]["plant_inertia_factor"],
              f"run {i}: the mismatch draw depends on the other families")
        check(rows_m[i]["governor_fraction"] == "" and rows_m[i]["obstacle_dx_m"] == "" and
              rows_m[i]["robots"] == "4", f"run {i}: a family that is off was drawn: {rows_m[i]}")

    # 3. Every draw in its declared range (many draws: a 0.05 s scenario).
    doc["duration_s"] = 0.05
    tiny = os.path.join(tmp, "tiny.yaml")
    with open(tiny, "w", encoding="utf-8") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    _, rows, man = ensemble(tiny, os.path.join(tmp, "r"), "--runs", "300", "--seed", "11")
    R = man["ranges"]
    scale = man["torque_scale_Nm"]
    sizes = set()
    for r in rows:
        n = int(r["robots"])
        sizes.add(n)
        check(R["robots"][0] <= n <= R["robots"][1], f"run {r['run']}: {n} robots")
        check(0.0 <= float(r["max_start_offset_m"]) <= R["start_jitter_m"], r["max_start_offset_m"])
        check(math.hypot(float(r["obstacle_dx_m"]), float(r["obstacle_dy_m"]))
              <= R["obstacle_shift_m"], (r["obstacle_dx_m"], r["obstacle_dy_m"]))
        g = float(r["governor_fraction"])
        check(R["governor_fraction"][0] <= g <= R["governor_fraction"][1], g)
        for k in ("disturbance_left_Nm", "disturbance_right_Nm"):
            check(abs(float(r[k])) <= R["disturbance_fraction"] * scale, (k, r[k]))
        for k in ("plant_mass_factor", "plant_inertia_factor"):
            check(1 - R["mismatch"] <= float(r[k]) <= 1 + R["mismatch"], (k, r[k]))
        check(r["status"] == "ok", (r["run"], r["status"], r["error"]))
    check(sizes == {3, 4, 5, 6}, f"team sizes drawn: {sorted(sizes)}")
    # The draws fill their ranges (300 uniform draws: the extremes lie within
    # a few % of the ends unless the range is wrong).
    gov = [float(r["governor_fraction"]) for r in rows]
    check(min(gov) < 0.52 and max(gov) > 0.98, (min(gov), max(gov)))
    mass = [float(r["plant_mass_factor"]) for r in rows]
    check(min(mass) < 0.82 and max(mass) > 1.18, (min(mass), max(mass)))

    # 4. --emit-scenario is the run: its keys are the drawn values, and
    # formation_sim on it measures what runs.csv says.
    run = 1
    emitted = os.path.join(tmp, "run1.yaml")
    p = subprocess.run([sweep, "ensemble", short, "--seed", "5", "--run", str(run),
                        "--emit-scenario", emitted], capture_output=True, text=True)
    check(p.returncode == 0, p.stderr)
    with open(emitted, encoding="utf-8") as f:
        e = yaml.safe_load(f)
    row = rows_a[run]
    check(len(e["robots"]) == int(row["robots"]), (len(e["robots"]), row["robots"]))
    check(math.isclose(e["robot"]["plant"]["mass_kg"],
                       man["model_mass_kg"] * float(row["plant_mass_factor"]), rel_tol=1e-9),
          e["robot"]["plant"])
    check(math.isclose(e["schedule"]["governor_torque_fraction"], float(row["governor_fraction"]),
                       rel_tol=1e-9), e["schedule"])
    check(e["disturbance"]["kind"] == "constant", e["disturbance"])
    out = os.path.join(tmp, "sim_run1")
    p = subprocess.run([sim, emitted, "--out", out, "--no-plots", "--quiet"], capture_output=True,
                       text=True)
    check(p.returncode == 0, p.stderr)
    with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
        m = json.load(f)
    check(m["contacts"]["contacts"] == int(row["contacts"]), (m["contacts"], row["contacts"]))
    switches = max(r["mode_switches"] for r in m["tracking"]["robots"])
    check(switches == int(row["max_mode_switches"]), (switches, row["max_mode_switches"]))
    check(math.isclose(m["contacts"]["min_separation_m"], float(row["min_separation_m"]),
                       rel_tol=1e-8, abs_tol=1e-9),
          (m["contacts"]["min_separation_m"], row["min_separation_m"]))
    rf = m["tracking"]["robot_formation"]
    check(math.isclose(rf["max_radius_error_m"] / rf["predicted_radius_m"],
                       float(row["final_radius_error"]), rel_tol=1e-8),
          (rf, row["final_radius_error"]))
    check(rf["end_state"]["kind"] == row["end_state"], (rf["end_state"], row["end_state"]))

    # 5. The tables count what the rows say.
    for claim in ensemble_report.CLAIMS:
        s = ensemble_report.claim_summary(rows_a, claim)
        _, _, measure, worse, passes, _, _, _ = claim
        values = sorted(measure(r) for r in rows_a)
        if passes is not None:
            check(s["passed"] == sum(1 for r in rows_a if passes(r)), (claim[0], s))
        worst = values[-1] if worse == "high" else values[0]
        if not math.isnan(worst):
            check(s["worst"] == worst and measure(rows_a[s["worst_run"]]) == worst, (claim[0], s))
    check(ensemble_report.quantile([1, 2, 3, 4, 5, 6, 7, 8, 9, 10], 0.5) == 5 and
          ensemble_report.quantile(list(range(1, 101)), 0.95) == 95 and
          ensemble_report.quantile([3.0], 0.95) == 3.0, "nearest-rank quantiles")
    table = ensemble_report.claim_table([("short", rows_a)], ensemble_report.CLAIMS[0],
                                        lambda label, r: f"reproduce {r}")
    check(table.count("\n| short |") == 1 and "reproduce" in table, table)
    counts = ensemble_report.end_state_counts(rows_a)
    check(sum(counts.values()) == len(rows_a), counts)

    # 6. Usage errors: exit 2 with a message.
    for args, text in ((["--families", "jitter,wind"], "unknown family 'wind'"),
                       (["--run", "3"], "--emit-scenario FILE and --run RUN go together")):
        p = subprocess.run([sweep, "ensemble", short, *args], capture_output=True, text=True)
        check(p.returncode == 2 and text in p.stderr, (args, p.returncode, p.stderr))
    p = subprocess.run([sweep, "ensemble", os.path.join(root, "scenarios", "fig2_n4_alpha1.yaml"),
                        "--runs", "1", "--out", os.path.join(tmp, "nav")], capture_output=True,
                       text=True)
    check(p.returncode == 2 and "navigation scenario" in p.stderr, (p.returncode, p.stderr))

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
print("ensemble: all checks passed")
