#!/usr/bin/python3
"""ctest of formation_sweep: a small grid over the paper's alpha = 1 gains.

Checks the row count, that every run is valid, that the values vary as the
physics says (at fixed k_r, a larger k_sk pulls the predicted and the
simulated radius closer to alpha; at fixed k_sk a larger k_r pushes them
out), that --jobs does not change the results, the radio keys, and the
usage errors.
"""
import csv
import os
import subprocess
import sys
import tempfile


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def main():
    sweep, root = sys.argv[1], sys.argv[2]
    scenario = os.path.join(root, "scenarios", "fig2_n4_alpha1.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        out1, out2 = os.path.join(tmp, "a"), os.path.join(tmp, "b")
        base = [sweep, scenario, "--grid", "formation.k_sk=10:50:10", "--grid", "formation.k_r=50:150:50",
                "--no-plot"]
        r = run(base + ["--out", out1])
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        assert len(rows) == 5 * 3, len(rows)
        assert all(x["status"] == "ok" for x in rows), [x["status"] for x in rows]
        alpha = 1.0
        by = {(float(x["formation.k_sk"]), float(x["formation.k_r"])): x for x in rows}
        for k_r in (50.0, 100.0, 150.0):
            pred = [float(by[(k, k_r)]["predicted_radius_m"]) for k in (10.0, 20.0, 30.0, 40.0, 50.0)]
            final = [float(by[(k, k_r)]["final_mean_radius_m"]) for k in (10.0, 20.0, 30.0, 40.0, 50.0)]
            assert all(p > alpha for p in pred), pred
            assert pred == sorted(pred, reverse=True), ("larger k_sk, radius closer to alpha", pred)
            assert final == sorted(final, reverse=True), ("simulated radius too", final)
            for p, f in zip(pred, final):
                assert abs(p - f) < 0.05 * p, (p, f)  # converged to the predicted radius
        for k_sk in (10.0, 30.0, 50.0):
            pred = [float(by[(k_sk, k)]["predicted_radius_m"]) for k in (50.0, 100.0, 150.0)]
            assert pred == sorted(pred), ("larger k_r, larger radius", pred)
        # Same results with one job as with all cores (runs are independent).
        r = run(base + ["--out", out2, "--jobs", "1"])
        assert r.returncode == 0, r.stderr
        strip = lambda path: [line.rsplit(",", 2)[0] for line in open(path)]  # drop wall_s, error
        assert strip(os.path.join(out1, "results.csv")) == strip(os.path.join(out2, "results.csv"))
        # Random samples: seeded, reproducible.
        rnd = [sweep, scenario, "--random", "formation.k_sk=5:50", "--samples", "6", "--seed", "4", "--no-plot"]
        a = run(rnd + ["--out", out1])
        b = run(rnd + ["--out", out2])
        assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
        assert strip(os.path.join(out1, "results.csv")) == strip(os.path.join(out2, "results.csv"))
        # Usage errors: unknown key, bad range, a value the scenario rejects.
        r = run([sweep, scenario, "--grid", "formation.k_sx=1:2:1", "--out", out1])
        assert r.returncode == 2 and "not a scenario key" in r.stderr, r.stderr
        r = run([sweep, scenario, "--grid", "formation.k_sk=5:1:1", "--out", out1])
        assert r.returncode == 2 and "below LO" in r.stderr, r.stderr
        r = run([sweep, scenario, "--grid", "formation.k_sk=1:2:0", "--out", out1])
        assert r.returncode == 2 and "STEP must be > 0" in r.stderr, r.stderr
        r = run([sweep, scenario, "--grid", "formation.k_sk=-1:1:1", "--no-plot", "--out", out1])
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        assert [x["status"] for x in rows] == ["invalid", "invalid", "ok"], [x["status"] for x in rows]
        assert "out of range" in rows[0]["error"] or "must be > 0" in rows[0]["error"], rows[0]["error"]
        # The radio keys (docs/radio.md): range 0 hears nothing, range 4 m
        # (beyond the square's diagonal) without loss hears everything and
        # forms the polygon; loss 0.5 delivers about half the messages
        # (3600 per run: 5 sigma = 0.042); a loss above 1 is rejected.
        r = run([sweep, scenario, "--grid", "network.radio.range_m=0:4:4", "--grid",
                 "network.radio.loss_probability=0:1.5:0.5", "--no-plot", "--out", out1])
        assert r.returncode == 0, r.stderr
        rows = {(float(x["network.radio.range_m"]), float(x["network.radio.loss_probability"])): x
                for x in csv.DictReader(open(os.path.join(out1, "results.csv")))}
        assert float(rows[(0.0, 0.0)]["delivered_fraction"]) == 0.0
        assert rows[(0.0, 0.0)]["end_state"] != "polygon", rows[(0.0, 0.0)]
        assert float(rows[(4.0, 0.0)]["delivered_fraction"]) == 1.0
        assert rows[(4.0, 0.0)]["end_state"] == "polygon", rows[(4.0, 0.0)]
        assert abs(float(rows[(4.0, 0.5)]["delivered_fraction"]) - 0.5) < 0.042, rows[(4.0, 0.5)]
        assert rows[(4.0, 1.5)]["status"] == "invalid" and "out of range" in rows[(4.0, 1.5)]["error"]
        r = run([sweep, "--help"])
        assert r.returncode == 0 and "--grid" in r.stdout
    print("formation_sweep test: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
