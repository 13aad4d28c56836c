#!/usr/bin/python3
"""ctest of formation_sweep: a small grid over the paper's alpha = 1 gains.

Checks the row count, that every run is valid, that the values vary as the
physics says (at fixed k_r, a larger k_sk pulls the predicted and the
simulated radius closer to alpha; at fixed k_sk a larger k_r pushes them
out), that --jobs does not change the results, the radio keys, the usage errors,
--force, a grid over an enum's values and --metric.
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
        d3 = os.path.join(tmp, "never_written")
        base = [sweep, scenario, "--grid", "formation.k_sk=10:50:10", "--grid", "formation.k_r=50:150:50",
                "--no-plot"]
        r = run(base + ["--out", out1, "--force"])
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
        r = run(base + ["--out", out2, "--jobs", "1", "--force"])
        assert r.returncode == 0, r.stderr
        strip = lambda path: [line.rsplit(",", 2)[0] for line in open(path)]  # drop wall_s, error
        assert strip(os.path.join(out1, "results.csv")) == strip(os.path.join(out2, "results.csv"))
        # Random samples: seeded, reproducible.
        rnd = [sweep, scenario, "--random", "formation.k_sk=5:50", "--samples", "6", "--seed", "4", "--no-plot"]
        a = run(rnd + ["--out", out1, "--force"])
        b = run(rnd + ["--out", out2, "--force"])
        assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
        assert strip(os.path.join(out1, "results.csv")) == strip(os.path.join(out2, "results.csv"))
        # Usage errors: unknown key, bad range, a value the scenario rejects.
        r = run([sweep, scenario, "--grid", "formation.k_sx=1:2:1", "--out", out1, "--force"])
        assert r.returncode == 2 and "not a scenario key" in r.stderr, r.stderr
        r = run([sweep, scenario, "--grid", "formation.k_sk=5:1:1", "--out", out1, "--force"])
        assert r.returncode == 2 and "below LO" in r.stderr, r.stderr
        r = run([sweep, scenario, "--grid", "formation.k_sk=1:2:0", "--out", out1, "--force"])
        assert r.returncode == 2 and "STEP must be > 0" in r.stderr, r.stderr
        r = run([sweep, scenario, "--grid", "formation.k_sk=-1:1:1", "--no-plot", "--out", out1, "--force"])
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        assert [x["status"] for x in rows] == ["invalid", "invalid", "ok"], [x["status"] for x in rows]
        assert "out of range" in rows[0]["error"] or "must be > 0" in rows[0]["error"], rows[0]["error"]
        # The radio keys (docs/radio.md): range 0 hears nothing, range 4 m
        # (beyond the square's diagonal) without loss hears everything and
        # forms the polygon; loss 0.5 delivers about half the messages
        # (3600 per run: 5 sigma = 0.042); a loss above 1 is rejected.
        r = run([sweep, scenario, "--grid", "network.radio.range_m=0:4:4", "--grid",
                 "network.radio.loss_probability=0:1.5:0.5", "--no-plot", "--out", out1, "--force"])
        assert r.returncode == 0, r.stderr
        rows = {(float(x["network.radio.range_m"]), float(x["network.radio.loss_probability"])): x
                for x in csv.DictReader(open(os.path.join(out1, "results.csv")))}
        assert float(rows[(0.0, 0.0)]["delivered_fraction"]) == 0.0
        assert rows[(0.0, 0.0)]["end_state"] != "polygon", rows[(0.0, 0.0)]
        assert float(rows[(4.0, 0.0)]["delivered_fraction"]) == 1.0
        assert rows[(4.0, 0.0)]["end_state"] == "polygon", rows[(4.0, 0.0)]
        assert abs(float(rows[(4.0, 0.5)]["delivered_fraction"]) - 0.5) < 0.042, rows[(4.0, 0.5)]
        assert rows[(4.0, 1.5)]["status"] == "invalid" and "out of range" in rows[(4.0, 1.5)]["error"]
        # Diverging grid points (docs/model.md, end states): fig4 with the
        # avoidance gain k_oa of 1000 and more blows up; such a run is
        # `diverged`, and its end state is never a converged one (std::max
        # dropped the NaN of the diverged team: all errors 0, all at rest,
        # a "polygon"). The heat map's end-state panel greys it. k_oa = 1
        # (the scenario's) converges: the panel colours that one.
        fig4 = os.path.join(root, "scenarios", "fig4_obstacle_alpha1.yaml")
        r = run([sweep, fig4, "--grid", "avoidance.k_oa=1000:1000000:333000", "--no-plot",
                 "--out", out1, "--force"])
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        assert [(x["status"], x["end_state"]) for x in rows] == [("diverged", "not_converged")] * 4, \
            [(x["avoidance.k_oa"], x["status"], x["end_state"]) for x in rows]
        assert all(x["converged_since_s"] == "" for x in rows), rows
        r = run([sweep, fig4, "--grid", "avoidance.k_oa=1:1000000:333333", "--grid",
                 "avoidance.tau_per_m=0.05:0.1:0.05", "--no-plot", "--out", out1, "--force"])
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        assert len(rows) == 8, len(rows)
        diverged = [x for x in rows if x["status"] == "diverged"]
        converged = [x for x in rows if x["status"] == "ok"]
        assert len(diverged) == 6 and len(converged) == 2, [(x["status"], x["end_state"]) for x in rows]
        assert all(x["end_state"] == "not_converged" for x in diverged), diverged
        assert all(x["end_state"] == "polygon" for x in converged), converged
        sys.path.insert(0, os.path.join(root, "sweep"))
        import heatmap
        kx, ky = "avoidance.k_oa", "avoidance.tau_per_m"
        xs = sorted({heatmap.number(x[kx]) for x in rows})
        ys = sorted({heatmap.number(x[ky]) for x in rows})
        grid = heatmap.end_state_grid(rows, kx, ky, xs, ys)
        for x in diverged:
            cell = grid[ys.index(float(x[ky])), xs.index(float(x[kx]))]
            assert cell != cell, ("a diverged run coloured in the heat map", x[kx], x[ky], cell)
        for x in converged:
            cell = grid[ys.index(float(x[ky])), xs.index(float(x[kx]))]
            assert cell == heatmap.END_STATES.index("polygon"), (x[kx], x[ky], cell)
        # An existing output is never replaced without --force (exit 2, untouched).
        before = open(os.path.join(out1, "results.csv")).read()
        r = run([sweep, scenario, "--grid", "formation.k_sk=10:20:10", "--no-plot", "--out", out1])
        assert r.returncode == 2 and "already exists (use --force" in r.stderr, r.stderr
        assert open(os.path.join(out1, "results.csv")).read() == before
        # A grid over an enum (any key: strings too): each value reaches the
        # scenario, so each row equals the run with that value --set, and the
        # two schemes (join paper: stop at each batch; continuous: no stop)
        # give different trajectories, hence different metrics.
        integ = os.path.join(root, "scenarios", "integrated_alpha3_obstacle_paper.yaml")
        short = ["--set", "duration_s=24", "--no-plot", "--force"]
        r = run([sweep, integ, "--grid", "schedule.join=paper,continuous", "--out", out1] + short)
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        assert [x["schedule.join"] for x in rows] == ["paper", "continuous"], rows
        assert all(x["status"] == "ok" for x in rows), rows
        metric = "rms_rho_e_m"
        for x in rows:
            one = run([sweep, integ, "--grid", "duration_s=24", "--set",
                       "schedule.join=" + x["schedule.join"], "--out", out2] + short)
            assert one.returncode == 0, one.stderr
            ref = next(csv.DictReader(open(os.path.join(out2, "results.csv"))))
            assert ref[metric] == x[metric], (x["schedule.join"], ref[metric], x[metric])
        assert rows[0][metric] != rows[1][metric], rows
        # An unknown value of an enum: refused before any run, naming the valid ones.
        r = run([sweep, integ, "--grid", "schedule.join=paper,contnuous", "--out", d3] + short)
        assert r.returncode == 2, r.stderr
        assert "schedule.join=contnuous: not a value of schedule.join" in r.stderr, r.stderr
        assert "expected one of paper, continuous" in r.stderr, r.stderr
        assert not os.path.exists(d3), "a refused sweep wrote its output"
        # --metric: results.csv holds the chosen metrics in the order given,
        # with the values of the full table; the heat map draws an enum axis.
        grid2 = [sweep, integ, "--grid", "schedule.join=paper,continuous", "--grid",
                 "tracking.k0=1:2:1", "--set", "duration_s=24", "--force"]
        r = run(grid2 + ["--no-plot", "--out", out1])
        assert r.returncode == 0, r.stderr
        full = list(csv.DictReader(open(os.path.join(out1, "results.csv"))))
        r = run(grid2 + ["--metric", "rms_rho_e_m", "--metric", "end_state", "--out", out2])
        assert r.returncode == 0, r.stderr
        with open(os.path.join(out2, "results.csv")) as f:
            header = f.readline().strip()
        assert header == "run,schedule.join,tracking.k0,status,rms_rho_e_m,end_state,error", header
        chosen = list(csv.DictReader(open(os.path.join(out2, "results.csv"))))
        assert len(chosen) == 4 and len(full) == 4, chosen
        for a, b in zip(chosen, full):
            assert {k: a[k] for k in a} == {k: b[k] for k in a}, (a, b)
        assert os.path.getsize(os.path.join(out2, "heatmap.png")) > 0
        r = run([sweep, integ, "--grid", "schedule.join=paper", "--metric", "rms_rho", "--out", d3])
        assert r.returncode == 2 and "--metric rms_rho: not a metric (one of converged_since_s," in \
            r.stderr, r.stderr
        r = run([sweep, "--help"])
        assert r.returncode == 0 and "--grid" in r.stdout
    print("formation_sweep test: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
