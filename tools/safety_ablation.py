#!/usr/bin/python3
"""Ablation of the barrier-certificate safety layer (docs/safety.md).

Runs formation_sim on the repaired integrated scenario's variants with the
layer off and on (the 5-robot team of integrated_alpha3_obstacle_safe.yaml,
its barrier rate and margin varied, the shipped 4-robot team, and that team
with the obstacle moved by 1-2 m) and prints one Markdown table of what
metrics.json says: contacts, the smallest gaps between bodies and to the
obstacle, the robots' final shape, the time a wheel spent at its torque
limit and the mode switches.

Usage: tools/safety_ablation.py [--sim build/sim/formation_sim] [--out FILE]
"""
import argparse
import json
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
SAFE = ROOT / "scenarios" / "integrated_alpha3_obstacle_safe.yaml"
SHIPPED = ROOT / "scenarios" / "integrated_alpha3_obstacle.yaml"
SAFETY_LINE = re.compile(r"^safety: .*$", re.M)
OBSTACLE = "centre_m: [16.0, 19.4]"


def with_safety(text, barrier, gamma=2.0, margin=0.25):
    line = f"safety: {{barrier: {'on' if barrier else 'off'}, gamma_per_s: {gamma}, margin_m: {margin}}}"
    if SAFETY_LINE.search(text):
        return SAFETY_LINE.sub(line, text)
    return text + line + "\n"


def moved(text, dx, dy):
    assert OBSTACLE in text
    return text.replace(OBSTACLE, f"centre_m: [{16.0 + dx}, {19.4 + dy}]")


def variants():
    safe = SAFE.read_text()
    shipped = SHIPPED.read_text()
    yield "5 robots, layer off", with_safety(safe, False)
    yield "5 robots, layer on (gamma 2 1/s, margin 0.25 m)", with_safety(safe, True)
    for gamma in (1.0, 5.0, 10.0):
        yield f"5 robots, layer on, gamma {gamma:g} 1/s", with_safety(safe, True, gamma=gamma)
    for margin in (0.0, 0.5):
        yield f"5 robots, layer on, margin {margin:g} m", with_safety(safe, True, margin=margin)
    yield "4 robots (as shipped), layer off", shipped
    yield "4 robots, layer on", with_safety(shipped, True)
    for dx, dy in ((-2, 0), (-1, 0), (1, 0), (2, 0), (0, -2), (0, -1), (0, 1), (0, 2)):
        for barrier in (False, True):
            name = f"4 robots, obstacle moved ({dx:+d}, {dy:+d}) m, layer {'on' if barrier else 'off'}"
            yield name, with_safety(moved(shipped, dx, dy), barrier)


def row(name, run):
    status = json.loads((run / "status.json").read_text())
    if status.get("status") != "complete":
        return f"| {name} | {status.get('status')}: {status.get('reason', '')} |" + " |" * 6
    m = json.loads((run / "metrics.json").read_text())
    c = m["contacts"]
    t = m["tracking"]
    rf = t["robot_formation"]
    shape = f"{100 * rf['max_radius_error_m'] / rf['predicted_radius_m']:.1f} / {rf['max_gap_error_deg']:.1f}"
    at_limit = max(max(r["torque_saturated_s"]) for r in t["robots"])
    switches = max(r["mode_switches"] for r in t["robots"])
    converged = m["formation"].get("converged_since_s")
    converged = "never" if converged is None else f"{converged:.1f}"
    pct = 100 * at_limit / m["duration_s"]
    return (f"| {name} | {c['contacts']} / {c['time_in_contact_s']:.2f} | {c['min_separation_m']:.2f} | "
            f"{c['min_obstacle_clearance_m']:.2f} | {shape} | {at_limit:.2f} ({pct:.2f} %) | {switches} | "
            f"{converged} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim", default=str(ROOT / "build" / "sim" / "formation_sim"), help="formation_sim binary")
    ap.add_argument("--out", help="write the table here too")
    args = ap.parse_args()
    lines = [
        "| variant | contacts / time in contact [s] | min gap between bodies [m] | min gap body-obstacle [m] | "
        "robots' final shape: radius error [% r*] / gap error [deg] | wheel at torque limit, max [s] (% of run) | "
        "mode switches (max) | agents converged since [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, text) in enumerate(variants()):
            scenario = pathlib.Path(tmp) / f"v{i}.yaml"
            scenario.write_text(text)
            run = pathlib.Path(tmp) / f"run{i}"
            subprocess.run([args.sim, "--no-plots", "-q", "-o", str(run), str(scenario)], check=False)
            lines.append(row(name, run))
            print(lines[-1], file=sys.stderr)
    table = "\n".join(lines) + "\n"
    print(table, end="")
    if args.out:
        pathlib.Path(args.out).write_text(table)


if __name__ == "__main__":
    main()
