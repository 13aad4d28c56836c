#!/usr/bin/python3
"""Benchmark of the real multi-process system (run_scenario.sh, lockstep).

usage: node_bench.py --build-dir DIR --robots 1,2,4 --seconds 20,20,10 --out results.jsonl
       node_bench.py --build-dir DIR --scenario FILE [--duration S] --label NAME --out results.jsonl
       [--exchange direct|relay] [--startup-timeout S]

For each team size: writes the benchmark scenario (formation_sim_bench
--write-scenario: N robots on a circle, navigation kind, every robot active),
runs launch_scripts/run_scenario.sh on it (lockstep, --no-plots), samples
every node's /proc/PID/stat (CPU time) and /proc/PID/status (VmHWM) while it
runs, reads the world's log for the start of stepping and the end, and checks
that trajectory.csv is byte-identical to formation_sim's. One JSON line per run.
"""
import argparse
import datetime
import filecmp
import json
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TICKS = os.sysconf("SC_CLK_TCK")
STAMP = re.compile(r"^\[(\d\d):(\d\d):(\d\d)\.(\d\d\d)\]")


def proc_sample(pid):
    """(cpu seconds, VmHWM kB) of a live process, or None."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        cpu = (int(fields[11]) + int(fields[12])) / TICKS  # utime, stime
        hwm = 0
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    hwm = int(line.split()[1])
        return cpu, hwm
    except (OSError, IndexError, ValueError):
        return None


def seconds_of_day(line, day_start):
    m = STAMP.match(line)
    if not m:
        return None
    h, mi, s, ms = (int(x) for x in m.groups())
    return day_start + h * 3600 + mi * 60 + s + ms / 1000.0


def run_one(build_dir, scenario, steps, label, workdir, extra=()):
    out = os.path.join(workdir, label)
    env = dict(os.environ, BUILD_DIR=build_dir)
    env.pop("CYCLONEDDS_URI", None)
    now = datetime.datetime.now()
    day_start = time.time() - (now.hour * 3600 + now.minute * 60 + now.second + now.microsecond / 1e6)
    t_launch = time.time()
    proc = subprocess.Popen([os.path.join(ROOT, "launch_scripts", "run_scenario.sh"), scenario, "--out", out,
                             "--no-plots", "--startup-timeout", "90", *extra], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    last = {}  # name -> (cpu, hwm)
    pids = {}
    pids_file = out + ".logs/pids"
    while proc.poll() is None:
        if os.path.exists(pids_file):
            for line in open(pids_file):
                parts = line.split()
                if len(parts) == 2:
                    pids[parts[0]] = int(parts[1])
        for name, pid in pids.items():
            s = proc_sample(pid)
            if s:
                last[name] = s
        time.sleep(0.05)
    t_end = time.time()
    output = proc.stdout.read()
    result = {"label": label, "steps": steps, "ok": proc.returncode == 0, "wall_total_s": t_end - t_launch}
    if proc.returncode != 0:
        result["error"] = output[-2000:]
        return result
    t_ready = t_done = None
    for line in open(os.path.join(out, "logs", "world.log")):
        if "are ready" in line and t_ready is None:
            t_ready = seconds_of_day(line, day_start)
        if "run complete" in line:
            t_done = seconds_of_day(line, day_start)
    robots = {n: v for n, v in last.items() if n.startswith("robot_")}
    # The world's own timing (metrics.json): the whole stepping, and its
    # steady part (from step steps/10 on), which is what the DDS floor
    # measures after its warm-up. The log lines only place the start-up.
    timing = json.load(open(os.path.join(out, "metrics.json")))["timing"]
    stepping = timing["wall_s"]
    steady = timing["steady_steps_per_s"]
    result.update({
        "robots": len(robots),
        "steps_per_s": steady,
        "real_time_factor": steady * 0.01,
        "steps_per_s_whole_stepping": steps / stepping,
        "startup_s": (t_ready - t_launch) + stepping / steps if t_ready else float("nan"),
        "stepping_s": stepping,
        "cpu_us_per_robot_step": 1e6 * sum(v[0] for v in robots.values()) / max(len(robots), 1) / steps,
        "cpu_us_world_per_step": 1e6 * last.get("world", (0, 0))[0] / steps,
        "vmhwm_kb_robot_max": max((v[1] for v in robots.values()), default=0),
        "vmhwm_kb_robot_median": sorted(v[1] for v in robots.values())[len(robots) // 2] if robots else 0,
        "vmhwm_kb_world": last.get("world", (0, 0))[1],
        "vmhwm_kb_planner": last.get("planner", (0, 0))[1],
    })
    # Same bytes as the single-process simulator?
    sim_out = out + ".sim"
    subprocess.run([os.path.join(build_dir, "sim", "formation_sim"), scenario, "--out", sim_out, "--force", "--no-plots",
                    "-q"], check=True)
    result["identical_to_formation_sim"] = filecmp.cmp(os.path.join(out, "trajectory.csv"),
                                                       os.path.join(sim_out, "trajectory.csv"), shallow=False)
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build-dir", required=True)
    ap.add_argument("--robots", default="")
    ap.add_argument("--seconds", default="", help="simulated seconds per team size")
    ap.add_argument("--scenario", help="run this scenario instead of the circle benchmark")
    ap.add_argument("--label", default="scenario")
    ap.add_argument("--duration", type=float, help="with --scenario: run it for this many simulated seconds")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--exchange", help="run_scenario.sh --exchange (direct or relay; default the scenario's)")
    ap.add_argument("--startup-timeout", type=float, help="run_scenario.sh --startup-timeout [s] (default 90)")
    ap.add_argument("--out", required=True, help="JSON lines file to append to")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="formation_node_bench_") as tmp, open(a.out, "a") as sink:
        jobs = []
        if a.scenario:
            text = open(a.scenario).read()
            path = a.scenario
            if a.duration:  # a copy with another duration (e.g. a longer N = 1 run)
                text = re.sub(r"^duration_s:.*$", f"duration_s: {a.duration}", text, count=1, flags=re.M)
                path = os.path.join(tmp, os.path.basename(a.scenario))
                with open(path, "w") as f:
                    f.write(text)
            dur = float(re.search(r"^duration_s:\s*([0-9.]+)", text, re.M).group(1))
            dt = float((re.search(r"^sample_time_s:\s*([0-9.]+)", text, re.M) or [None, "0.01"])[1])
            jobs.append((path, int(round(dur / dt)), a.label))
        else:
            sizes = [int(x) for x in a.robots.split(",")]
            secs = [float(x) for x in a.seconds.split(",")]
            for n, s in zip(sizes, secs):
                path = os.path.join(tmp, f"circle_n{n}.yaml")
                subprocess.run([os.path.join(a.build_dir, "bench", "formation_sim_bench"), "--robots", str(n),
                                "--seconds", str(s), "--write-scenario", path], check=True)
                jobs.append((path, int(round(s / 0.01)), f"circle_n{n}"))
        for path, steps, label in jobs:
            for r in range(a.repeat):
                extra = []
                if a.exchange:
                    extra += ["--exchange", a.exchange]
                if a.startup_timeout:
                    extra += ["--startup-timeout", str(a.startup_timeout)]
                res = run_one(a.build_dir, path, steps, f"{label}_r{r}", tmp, extra)
                res["exchange"] = a.exchange or "scenario"
                res["label"] = label
                sink.write(json.dumps(res) + "\n")
                sink.flush()
                print(json.dumps(res), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
