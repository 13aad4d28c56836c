#!/usr/bin/python3
"""ctest of formation_sweep --shard K/N and formation_sweep merge.

  - a grid and a random sample, each split into shards run in a scrambled
    order: every run is in exactly one shard, each shard's rows are the
    unsharded run's rows for its runs, and the merge gives results.csv byte
    for byte (and, for the grid, the heat map drawn from the same data);
  - --shard out of range or malformed, merging shards of different sweeps,
    a missing, repeated or truncated shard: exit 2 with a clear message;
  - input bytes quoted in messages reach stderr escaped; a scenario with a
    duplicate key is refused before anything runs.
usage: test_sweep_shards.py FORMATION_SWEEP SOURCE_DIR
"""
import csv
import os
import shutil
import subprocess
import sys
import tempfile


def run(cmd):
    return subprocess.run(cmd, capture_output=True)


def ok(r):
    assert r.returncode == 0, (r.returncode, r.stderr.decode(errors="replace"))
    return r


def refused(r, *needles):
    err = r.stderr.decode(errors="replace")
    assert r.returncode == 2, (r.returncode, err)
    for n in needles:
        assert n in err, (n, err)
    return err


def lines(path):
    with open(path, "rb") as f:
        return f.read().split(b"\n")


def run_ids(path):
    return [int(row["run"]) for row in csv.DictReader(open(path))]


def main():
    sweep, root = sys.argv[1], sys.argv[2]
    scenario = os.path.join(root, "scenarios", "fig2_n4_alpha1.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        d = lambda name: os.path.join(tmp, name)
        # A 6 x 3 grid with one invalid value (k_sk = -1: out of range) so
        # that invalid rows are sharded and merged too.
        grid = [sweep, scenario, "--grid", "formation.k_sk=-1:49:10", "--grid",
                "formation.k_r=50:150:50", "--set", "duration_s=3"]
        ok(run(grid + ["--out", d("full")]))
        full = lines(d("full/results.csv"))
        assert len(full) == 1 + 18 + 1, len(full)  # header, 18 rows, final ""
        assert any(b",invalid," in line for line in full)
        n = 4
        for k in (3, 1, 4, 2):  # any order
            r = ok(run(grid + ["--shard", f"{k}/{n}", "--out", d(f"g{k}"), "--no-plot"]))
            assert f"shard {k}/{n}".encode() in r.stdout, r.stdout
            assert not os.path.exists(d(f"g{k}/heatmap.png")), "a shard draws no heat map"
        seen = []
        for k in range(1, n + 1):
            ids = run_ids(d(f"g{k}/results.csv"))
            assert all(i % n == k - 1 for i in ids), (k, ids)
            seen += ids
            # each shard row is the unsharded run's row
            shard_rows = lines(d(f"g{k}/results.csv"))
            assert shard_rows[0] == full[0]
            for row in shard_rows[1:-1]:
                assert row == full[1 + int(row.split(b",")[0])], row
        assert sorted(seen) == list(range(18)), sorted(seen)
        r = ok(run([sweep, "merge", d("merged")] + [d(f"g{k}") for k in (2, 4, 1, 3)]))
        with open(d("full/results.csv"), "rb") as a, open(d("merged/results.csv"), "rb") as b:
            assert a.read() == b.read(), "merged results.csv differs from the unsharded one"
        assert os.path.getsize(d("merged/heatmap.png")) > 0
        with open(d("full/heatmap.png"), "rb") as a, open(d("merged/heatmap.png"), "rb") as b:
            assert a.read() == b.read(), "heat map of the merge differs from the unsharded one"
        # Wall times are kept apart (timings.csv), for the runs that ran.
        valid = [int(row["run"]) for row in csv.DictReader(open(d("full/results.csv")))
                 if row["status"] != "invalid"]
        assert run_ids(d("merged/timings.csv")) == valid, run_ids(d("merged/timings.csv"))

        # Random sample: the points are the unsharded run's, whatever N.
        rnd = [sweep, scenario, "--random", "formation.k_sk=5:50", "--random", "formation.k_r=20:200",
               "--samples", "10", "--seed", "4", "--set", "duration_s=2", "--no-plot"]
        ok(run(rnd + ["--out", d("rfull")]))
        for k in (1, 2, 3):
            ok(run(rnd + ["--shard", f"{k}/3", "--out", d(f"r{k}")]))
        ok(run([sweep, "merge", d("rmerged"), d("r3"), d("r1"), d("r2")]))
        with open(d("rfull/results.csv"), "rb") as a, open(d("rmerged/results.csv"), "rb") as b:
            assert a.read() == b.read(), "merged random sample differs"
        # More shards than runs: the empty shards merge too.
        for k in range(1, 13):
            ok(run(rnd + ["--shard", f"{k}/12", "--out", d(f"e{k}")]))
        ok(run([sweep, "merge", d("emerged")] + [d(f"e{k}") for k in range(1, 13)]))
        with open(d("rfull/results.csv"), "rb") as a, open(d("emerged/results.csv"), "rb") as b:
            assert a.read() == b.read()

        # launch_scripts/slurm_sweep.sh as array tasks 3..5 (K = id - min + 1).
        slurm = os.path.join(root, "launch_scripts", "slurm_sweep.sh")
        env = dict(os.environ, BUILD_DIR=os.path.dirname(os.path.dirname(os.path.abspath(sweep))),
                   SLURM_ARRAY_TASK_COUNT="3", SLURM_ARRAY_TASK_MIN="3", SLURM_CPUS_PER_TASK="1")
        for task in (3, 4, 5):
            r = subprocess.run([slurm, d("slurm")] + rnd[1:], capture_output=True,
                               env=dict(env, SLURM_ARRAY_TASK_ID=str(task)))
            ok(r)
            assert f"shard {task - 2}/3".encode() in r.stdout, r.stdout
        ok(run([sweep, "merge", d("smerged")] + [d(f"slurm.shard{k}") for k in (1, 2, 3)]))
        with open(d("rfull/results.csv"), "rb") as a, open(d("smerged/results.csv"), "rb") as b:
            assert a.read() == b.read(), "merge of the Slurm tasks differs"
        r = subprocess.run([slurm, d("slurm")] + rnd[1:], capture_output=True)
        assert r.returncode != 0 and b"sbatch --array" in r.stderr, r.stderr

        # --shard K/N: out of range, malformed.
        for bad in ("0/4", "5/4", "4/3"):
            refused(run(grid + ["--shard", bad, "--out", d("x")]), "K must be in 1..")
        refused(run(grid + ["--shard", "1/0", "--out", d("x")]), "N must be at least 1")
        for bad in ("2", "a/4", "1/b", "-1/4", "1/4/2", "1.5/4", ""):
            refused(run(grid + ["--shard", bad, "--out", d("x")]), "expected K/N")
        # Merge: a missing shard, a repeated one, one of another sweep, a
        # truncated one, a directory that is not a sweep output.
        refused(run([sweep, "merge", d("m"), d("g1"), d("g2"), d("g4")]), "missing shard(s) 3 of 4")
        refused(run([sweep, "merge", d("m"), d("g1"), d("g2"), d("g2"), d("g4")]), "shard 2/4 given twice")
        refused(run([sweep, "merge", d("m"), d("g1"), d("g2"), d("r3"), d("g4")]), "different sweep")
        ok(run(grid[:-1] + ["duration_s=4", "--shard", "3/4", "--out", d("other_set"), "--no-plot"]))
        refused(run([sweep, "merge", d("m"), d("g1"), d("g2"), d("other_set"), d("g4")]),
                "different sweep", "set")
        edited = d("fig2_edited.yaml")  # the same keys, another scenario text
        with open(scenario) as f, open(edited, "w") as g:
            g.write(f.read().replace("duration_s:", "# edited\nduration_s:"))
        ok(run([sweep, edited] + grid[2:] + ["--shard", "3/4", "--out", d("other_file"), "--no-plot"]))
        refused(run([sweep, "merge", d("m"), d("g1"), d("g2"), d("other_file"), d("g4")]),
                "different sweep", "scenario_fnv1a")
        refused(run([sweep, "merge", d("m"), d("g1"), d("e2")]), "different sweep")
        shutil.copytree(d("g3"), d("g3cut"))
        with open(d("g3cut/results.csv"), "rb") as f:
            cut = f.read().split(b"\n")
        with open(d("g3cut/results.csv"), "wb") as f:
            f.write(b"\n".join(cut[:-2] + [b""]))
        refused(run([sweep, "merge", d("m"), d("g1"), d("g2"), d("g3cut"), d("g4")]), "rows", "3/4")
        os.makedirs(d("empty"))
        refused(run([sweep, "merge", d("m"), d("g1"), d("empty")]), "not a formation_sweep output")
        assert not os.path.exists(d("m")), "a refused merge wrote nothing"

        # Escaped input in messages; duplicate keys refused.
        r = run([sweep, scenario, "--grid", "formation.k\x1b[31m=1:2:1", "--out", d("x")])
        assert r.returncode == 2 and b"\x1b" not in r.stderr and b"\\x1b[31m" in r.stderr, r.stderr
        dup = d("dup.yaml")
        with open(scenario) as f, open(dup, "w") as g:
            g.write(f.read() + "duration_s: 1.0\n")
        refused(run([sweep, dup, "--grid", "formation.k_sk=1:2:1", "--out", d("x")]),
                      "duration_s: duplicate key, first at line")
        assert not os.path.exists(d("x")), "nothing is written for a refused sweep"
        ok(run([sweep, "merge", "--help"]))
    print("formation_sweep shards test: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
