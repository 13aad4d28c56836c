#!/usr/bin/env python3
"""End states of random navigation teams over N and alpha, with the
centre-escape remedy off and on (docs/model.md#remedy-centre-escape).

For every (N, alpha) cell and seed it writes a scenario (fixed centre at the
origin, N agents placed uniformly at random in the square of half side
2 alpha, at least 0.2 alpha apart, the paper's gain scaling), runs
formation_sim on it twice (formation.centre_escape_gain 0 and GAIN) and
reads metrics.json's end_state. Writes OUT/runs.csv (one row per run) and
OUT/table.md (per cell: centre-trapped / polygon / other / not converged
counts, off and on), the table docs/model.md embeds.

  sweep/end_state_sweep.py --sim build/sim/formation_sim --out runs/end_states
"""
import argparse
import concurrent.futures
import csv
import json
import os
import random
import subprocess
import sys
import tempfile

KINDS = ("centre_trapped", "polygon", "other_equilibrium", "not_converged")
SHORT = {"centre_trapped": "C", "polygon": "P", "other_equilibrium": "O", "not_converged": "N"}


def start_positions(n, alpha, rng):
    points = []
    while len(points) < n:
        p = (rng.uniform(-2 * alpha, 2 * alpha), rng.uniform(-2 * alpha, 2 * alpha))
        if all((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 > (0.2 * alpha) ** 2 for q in points):
            points.append(p)
    return points


def scenario_text(n, alpha, seed, gain, radius, duration_s):
    rng = random.Random(1000003 * n + 7919 * seed + int(round(alpha * 1000)))
    robots = "\n".join(
        f"  - {{id: {k + 1}, position_m: [{x!r}, {y!r}]}}"
        for k, (x, y) in enumerate(start_positions(n, alpha, rng)))
    return (f"name: end_state_n{n}_a{alpha}_s{seed}_g{gain}\n"
            f"kind: navigation\nduration_s: {duration_s}\nsample_time_s: 0.01\nsubsteps: 5\n"
            f"formation:\n  alpha_m: {alpha!r}\n  centre_escape_gain: {gain!r}\n"
            f"  centre_escape_radius: {radius!r}\n"
            f"centre:\n  position_m: [0.0, 0.0]\n  law: {{kind: none}}\nrobots:\n{robots}\n")


def run_one(sim, work, n, alpha, seed, gain, radius, duration_s):
    tag = f"n{n}_a{alpha}_s{seed}_g{gain}"
    path = os.path.join(work, tag + ".yaml")
    with open(path, "w") as f:
        f.write(scenario_text(n, alpha, seed, gain, radius, duration_s))
    out = os.path.join(work, tag)
    done = subprocess.run([sim, path, "--out", out, "--no-plots", "--quiet"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"formation_sim failed on {path}: {done.stderr.strip()}")
    with open(os.path.join(out, "metrics.json")) as f:
        end = json.load(f)["end_state"]
    # Keep only the metrics: trajectories of hundreds of runs are not needed.
    for name in os.listdir(out):
        if name != "metrics.json":
            full = os.path.join(out, name)
            if os.path.isfile(full):
                os.remove(full)
    return {"n": n, "alpha_m": alpha, "seed": seed, "centre_escape_gain": gain,
            "kind": end["kind"], "trapped_robots": len(end["trapped_robots"])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--sim", required=True, help="formation_sim executable")
    ap.add_argument("--out", default="runs/end_states", help="output directory")
    ap.add_argument("--n", default="3,4,5,6,7,8,9,10,11,12", help="team sizes, comma separated")
    ap.add_argument("--alpha", default="0.3,0.5,0.75,1,1.5,2,3", help="alpha values [m]")
    ap.add_argument("--seeds", type=int, default=5, help="random starts per cell")
    ap.add_argument("--gain", type=float, default=1.0, help="centre_escape_gain when on")
    ap.add_argument("--radius", type=float, default=0.8, help="centre_escape_radius")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated time per run [s]")
    ap.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    ns = [int(x) for x in args.n.split(",")]
    alphas = [float(x) for x in args.alpha.split(",")]
    if not (args.gain > 0):
        sys.exit("--gain must be > 0 (the remedy on)")
    os.makedirs(args.out, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory(dir=args.out) as work:
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            futures = [pool.submit(run_one, args.sim, work, n, a, s, g, args.radius, args.duration)
                       for n in ns for a in alphas for s in range(args.seeds)
                       for g in (0.0, args.gain)]
            for f in futures:
                rows.append(f.result())
    with open(os.path.join(args.out, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    # Table: one row per N, one column per alpha; each cell "off -> on" as
    # counts of C (centre-trapped) / P (polygon) / O (other) / N (not converged).
    def cell(n, a, g):
        counts = {k: 0 for k in KINDS}
        for r in rows:
            if r["n"] == n and r["alpha_m"] == a and r["centre_escape_gain"] == g:
                counts[r["kind"]] += 1
        return " ".join(f"{counts[k]}{SHORT[k]}" for k in KINDS if counts[k])
    lines = ["| N \\ alpha [m] | " + " | ".join(f"{a:g}" for a in alphas) + " |",
             "|---|" + "---|" * len(alphas)]
    for n in ns:
        lines.append(f"| {n} | " + " | ".join(
            f"{cell(n, a, 0.0)} → {cell(n, a, args.gain)}" for a in alphas) + " |")
    total_off = sum(1 for r in rows if r["centre_escape_gain"] == 0.0 and r["kind"] == "centre_trapped")
    total_on = sum(1 for r in rows if r["centre_escape_gain"] > 0.0 and r["kind"] == "centre_trapped")
    lines.append("")
    lines.append(f"Centre-trapped: {total_off} of {len(rows) // 2} runs without the remedy, "
                 f"{total_on} with it.")
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
