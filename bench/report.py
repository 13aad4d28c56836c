#!/usr/bin/python3
"""Writes docs/benchmarks.md (and its plots) from bench/run_all.sh's results.

usage: report.py RESULTS_DIR OUT.md IMG_DIR

The measured tables are regenerated on every run; the text around them is in
bench/notes/*.md (note(): a section's prose with {placeholders} for the
measured values and a {table} marker where the table goes) and changes only
when the code does. This file holds the data: what is read, computed and
tabulated.
"""
import datetime
import json
import math
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def lines(path):
    if not os.path.exists(path):
        return []
    out = []
    for line in open(path):
        line = line.strip()
        if line.startswith("{"):
            out.append(json.loads(line))
    return out


def med(values):
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return statistics.median(values) if values else float("nan")


def fmt(x, digits=3):
    if x is None or (isinstance(x, float) and (math.isnan(x) or math.isinf(x))):
        return "n/a"
    if abs(x) >= 100:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


NOTES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "notes")


def note(name, **values):
    """bench/notes/NAME.md with each {key} replaced by its value (no other
    braces are touched), without its final newline: the prose of the report
    lives in those files, the data in this one."""
    text = open(os.path.join(NOTES_DIR, name + ".md")).read().rstrip("\n")
    for key, value in values.items():
        text = text.replace("{" + key + "}", str(value))
    return text


def note_parts(name, **values):
    """note(), split at its {table} marker: the text before and after a table."""
    before, _, after = note(name, **values).partition("{table}")
    return before.strip("\n"), after.strip("\n")


def main(argv):
    res, out_md, img = argv[1], argv[2], argv[3]
    machine = json.load(open(os.path.join(res, "machine.json")))
    floor = lines(os.path.join(res, "dds_floor.jsonl"))
    floor_np = {f["robots"]: f for f in lines(os.path.join(res, "dds_floor_no_peers.jsonl")) if f.get("ok")}
    nodes = lines(os.path.join(res, "nodes.jsonl"))
    integ = lines(os.path.join(res, "integrated_nodes.jsonl"))
    sim_int = lines(os.path.join(res, "sim_integrated.jsonl"))
    teams = lines(os.path.join(res, "sim_teams.jsonl"))
    core = lines(os.path.join(res, "core_teams.jsonl"))
    far = lines(os.path.join(res, "far_field.jsonl"))
    sweep = json.load(open(os.path.join(res, "sweep.json"))) if os.path.exists(os.path.join(res, "sweep.json")) else {}
    sweep_txt = open(os.path.join(res, "sweep.txt")).read().strip() if os.path.exists(os.path.join(res, "sweep.txt")) else ""

    # The floor of N is the faster of its two variants (waitsets, listeners):
    # the best the DDS exchange alone reaches here.
    by_n_mode = {}
    for f in floor:
        if f.get("ok"):
            by_n_mode.setdefault(f["robots"], {}).setdefault(bool(f.get("listeners")), []).append(f)
    by_n_floor = {}
    floor_modes = {}  # N -> {False: median waitsets, True: median listeners}
    for n, modes in by_n_mode.items():
        floor_modes[n] = {m: med([x["steps_per_s"] for x in runs]) for m, runs in modes.items()}
        best = max(modes, key=lambda m: floor_modes[n][m])
        by_n_floor[n] = modes[best]
    by_n_nodes = {}
    for r in nodes:
        if r.get("ok"):
            n = 1 if r["label"] == "tracking_n1" else r["robots"]
            by_n_nodes.setdefault(n, []).append(r)
    ratios = {}
    for n in set(by_n_floor) & set(by_n_nodes):
        ratios[n] = med([x["steps_per_s"] for x in by_n_nodes[n]]) / med([x["steps_per_s"] for x in by_n_floor[n]])

    md = []
    w = md.append
    machine_table = "\n".join([
        f"| machine | |\n|---|---|\n| CPU | {machine['cpu']} ({machine['nproc']} cores, lane sums: {machine['isa']}) |",
        f"| date | {machine['date']} |\n| kernel | {machine['kernel']} |\n| commit | {machine['commit']} |",
        f"| load average at start | {machine['load_at_start']} |"])
    w(note("intro", machine=machine_table))
    w("")
    w(NOTES_TARGETS)
    # ---- Targets, from the measurements below ----------------------------------------
    def status(ok):
        return "**met**" if ok else "**not met**"
    w("| target | measured here | |")
    w("|---|---|---|")
    ok_int = [r for r in integ if r.get("ok")]
    if ok_int:
        step_rtf = med([r["real_time_factor"] for r in ok_int])
        whole_rtf = med([180.0 / r["wall_total_s"] for r in ok_int])
        w(f"| integrated paper scenario, lockstep, real-time factor >= 25 | {fmt(step_rtf)} while stepping, "
          f"{fmt(whole_rtf)} for the whole run (start-up and shut-down included) | {status(whole_rtf >= 25)} |")
    if sim_int:
        rtf = med([x["real_time_factor"] for x in sim_int])
        best = max(x["real_time_factor"] for x in sim_int)
        w(f"| formation_sim, integrated scenario, default output, >= 2000x real time | median {fmt(rtf)}x, best "
          f"{fmt(best)}x | {status(rtf >= 2000)} |")
    e1000 = [t for t in teams if t["robots"] == 1000 and t["far_field_m"] == 0]
    a1000 = [t for t in teams if t["robots"] == 1000 and t["far_field_m"] > 0]
    c1000 = [c for c in core if c["robots"] == 1000]
    if e1000 or c1000:
        e = e1000[0]["real_time_factor"] if e1000 else float("nan")
        c = c1000[0]["real_time_factor"] if c1000 else float("nan")
        a = a1000[0]["real_time_factor"] if a1000 else float("nan")
        w(f"| 1000-robot formation at least at real time (formation_sim) | exact (default): {fmt(e)}x "
          f"(core alone {fmt(c)}x); far-field option: {fmt(a)}x | {status(e >= 1)} exact, "
          f"{'met' if a >= 1 else 'not met'} with the option |")
    if ratios:
        worst = min((r, n) for n, r in ratios.items() if n <= 32 and not math.isnan(r))
        w(f"| real nodes / DDS floor >= 0.7 for N <= 32 | worst {fmt(worst[0], 2)} (N = {worst[1]}) | "
          f"{status(worst[0] >= 0.7)} |")
    n16 = by_n_nodes.get(16, [])
    if n16:
        st = med([x["startup_s"] for x in n16])
        w(f"| start-up (all matched, first step taken) < 2 s for 16 robots | {fmt(st, 2)} s real nodes, "
          f"{fmt(med([x['startup_s'] for x in by_n_floor.get(16, [])]), 2)} s DDS floor | {status(st < 2)} |")
    w("| no allocation per step (core, recorder) | `formation_alloc_tests`: 0 operator new in StepTeam, "
      "StepNavigation, StepRobotTeam, RunRecorder::AddSample after warm-up | **met** (ctest) |")
    w("")

    # ---- DDS floor vs real nodes -------------------------------------------------
    floor_before, floor_after = note_parts("floor")
    w(floor_before)
    w("")
    w("| N | floor steps/s (waitsets / listeners) | real steps/s | real / floor | real-time factor (dt = 0.01 s) | "
      "CPU per robot per step [us] | world CPU per step [us] | VmHWM robot / world [MB] | "
      "start-up floor / real [s] | trajectory = formation_sim | floor without peer exchange |")
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in sorted(set(by_n_floor) | set(by_n_nodes)):
        fl = by_n_floor.get(n, [])
        nd = by_n_nodes.get(n, [])
        f_rate = med([x["steps_per_s"] for x in fl])
        r_rate = med([x["steps_per_s"] for x in nd])
        ratio = r_rate / f_rate if fl and nd else float("nan")
        ident = all(x.get("identical_to_formation_sim") for x in nd) if nd else None
        modes = floor_modes.get(n, {})
        w(f"| {n} | {fmt(f_rate)} ({fmt(modes.get(False))} / {fmt(modes.get(True))}) | {fmt(r_rate)} | "
          f"{fmt(ratio, 2)} | {fmt(r_rate * 0.01)} | "
          f"{fmt(med([x['cpu_us_per_robot_step'] for x in nd]))} | {fmt(med([x['cpu_us_world_per_step'] for x in nd]))} | "
          f"{fmt(med([x['vmhwm_kb_robot_max'] / 1024 for x in nd]), 3)} / {fmt(med([x['vmhwm_kb_world'] / 1024 for x in nd]), 3)} | "
          f"{fmt(med([x['startup_s'] for x in fl]), 2)} / {fmt(med([x['startup_s'] for x in nd]), 2)} | "
          f"{'yes' if ident else ('n/a' if ident is None else 'NO')} | "
          f"{fmt(floor_np[n]['steps_per_s']) if n in floor_np else ''} |")
    w("")
    w(floor_after)
    failed64 = [("the floor with " + ("listeners" if f.get("listeners") else "waitsets"))
                for f in floor if f["robots"] == 64 and not f.get("ok")]
    failed64 += ["the real nodes" for r in nodes if r.get("label") == "circle_n64" and not r.get("ok")]
    if failed64:
        w(note("floor_failed64", which=", ".join(sorted(set(failed64)))))
    w("")
    below = [n for n, r in ratios.items() if n <= 32 and not (r >= 0.7)]
    w(note("floor_headline",
           verdict="met" if not below else "not met for N = " + ", ".join(str(n) for n in sorted(below))))
    w("")
    # Plot: floor vs real.
    ns = sorted(n for n in by_n_floor if n in by_n_nodes)
    if ns:
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.loglog(sorted(by_n_floor), [med([x["steps_per_s"] for x in by_n_floor[n]]) for n in sorted(by_n_floor)],
                  "o-", label="DDS floor")
        ax.loglog(sorted(by_n_nodes), [med([x["steps_per_s"] for x in by_n_nodes[n]]) for n in sorted(by_n_nodes)],
                  "s-", label="real nodes (lockstep)")
        ax.axhline(100, color="grey", ls=":", label="real time (dt = 0.01 s)")
        ax.set_xlabel("robots N")
        ax.set_ylabel("steps per second")
        ax.set_title("Lockstep steps per second, 1 world + N robot processes")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(img, "nodes_vs_floor.png"), dpi=110)
        plt.close(fig)
        w("![steps per second of the floor and the real nodes](img/nodes_vs_floor.png)")
        w("")

    # ---- Floor of the direct, star and relay exchanges ----------------------------
    ex_meta_path = os.path.join(res, "dds_floor_exchanges.json")
    ex_meta = json.load(open(ex_meta_path)) if os.path.exists(ex_meta_path) else None
    for line in exchanges_section(lines(os.path.join(res, "dds_floor_exchanges.jsonl")), ex_meta):
        w(line)

    # ---- Large teams: discovery plans, relay nodes against the star floor --------
    for line in large_teams_section(res):
        w(line)

    # ---- Integrated lockstep -----------------------------------------------------
    w(note("integrated"))
    w("")
    w("| run | stepping real-time factor | whole-run real-time factor | whole run [s] | start-up [s] | "
      "CPU per robot per step [us] | world CPU per step [us] | trajectory = formation_sim |")
    w("|---|---|---|---|---|---|---|---|")
    for i, r in enumerate(integ):
        if not r.get("ok"):
            w(f"| {i + 1} | failed | | | | | | |")
            continue
        w(f"| {i + 1} | {fmt(r['real_time_factor'])} | {fmt(180.0 / r['wall_total_s'])} | {fmt(r['wall_total_s'])} | "
          f"{fmt(r['startup_s'], 2)} | {fmt(r['cpu_us_per_robot_step'])} | {fmt(r['cpu_us_world_per_step'])} | "
          f"{'yes' if r.get('identical_to_formation_sim') else 'NO'} |")
    w("")
    w(NOTES_INTEGRATED_NODES)

    # ---- Pacing (--pace X) -------------------------------------------------------
    for line in pace_section(lines(os.path.join(res, "pace.jsonl")), machine):
        w(line)

    # ---- Single-process simulator ---------------------------------------------------
    w(note("sim_heading"))
    w("")
    if sim_int:
        rtf = [x["real_time_factor"] for x in sim_int]
        w(note("sim_integrated", runs=len(sim_int)))
        w("")
        w("| | median | best | worst |\n|---|---|---|---|")
        w(f"| real-time factor (metrics.json `timing`) | {fmt(med(rtf))} | {fmt(max(rtf))} | {fmt(min(rtf))} |")
        ps = [180.0 / x["process_s"] for x in sim_int]
        w(f"| real-time factor of the whole process (load, write, fsync) | {fmt(med(ps))} | {fmt(max(ps))} | {fmt(min(ps))} |")
        w("")
    w(NOTES_SIM)
    w(note("sim_teams"))
    w("")
    w("| N | formation_sim robot-steps/s | formation_sim real-time factor | core robot-steps/s | "
      "core real-time factor | far-field 3 m: formation_sim real-time factor |")
    w("|---|---|---|---|---|---|")
    exact = {t["robots"]: t for t in teams if t["far_field_m"] == 0}
    approx = {t["robots"]: t for t in teams if t["far_field_m"] > 0}
    core_by = {c["robots"]: c for c in core}
    for n in sorted(set(exact) | set(core_by)):
        e, c, a = exact.get(n), core_by.get(n), approx.get(n)
        w(f"| {n} | {fmt(e['robot_steps_per_s']) if e else ''} | {fmt(e['real_time_factor']) if e else ''} | "
          f"{fmt(c['robot_steps_per_s']) if c else ''} | {fmt(c['real_time_factor']) if c else ''} | "
          f"{fmt(a['real_time_factor']) if a else ''} |")
    w("")
    if core_by:
        fig, ax1 = plt.subplots(figsize=(6.5, 4.2))
        xs = sorted(core_by)
        per_step = [1e3 * core_by[n]["wall_s"] / core_by[n]["steps"] for n in xs]
        ax1.loglog(xs, per_step, "o-", label="core, exact (wall ms per sample)")
        if exact:
            xe = sorted(exact)
            ax1.loglog(xe, [1e3 * exact[n]["wall_s"] / exact[n]["steps"] for n in xe], "s--",
                       label="formation_sim, exact, with output")
        if approx:
            xa = sorted(approx)
            ax1.loglog(xa, [1e3 * approx[n]["wall_s"] / approx[n]["steps"] for n in xa], "^-",
                       label="formation_sim, far-field 3 m (approximation)")
        ax1.axhline(10, color="grey", ls=":", label="real time (10 ms per sample)")
        ref = [per_step[-1] * (n / xs[-1]) ** 2 for n in xs]
        ax1.loglog(xs, ref, color="black", lw=0.6, alpha=0.5, label="~ N^2")
        ax1.set_xlabel("robots N")
        ax1.set_ylabel("wall time per 0.01 s sample [ms]")
        ax1.set_title("Cost of a sample vs team size (all pairwise repulsion)")
        ax1.grid(True, which="both", alpha=0.3)
        ax1.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(img, "sim_scaling.png"), dpi=110)
        plt.close(fig)
        w("![cost growth with N](img/sim_scaling.png)")
        w("")
    far_before, far_after = note_parts("far_field_table")
    w(far_before)
    w("")
    w(NOTES_FAR)
    w("| N | radius [m] | start inside r* [m] | max speed [m/s] | real-time factor (core, approximate run) | "
      "max position error vs exact [m] | mean radius exact / approx [m] | simulated [s] |")
    w("|---|---|---|---|---|---|---|---|")
    for f in far:
        w(f"| {f['robots']} | {fmt(f['far_field_m'])} | {fmt(f.get('offset_m', 0.002))} | {fmt(f.get('max_speed_mps', float('nan')))} | "
          f"{fmt(f['real_time_factor'])} | {f.get('max_position_error_m', float('nan')):.2e} | "
          f"{f.get('mean_radius_exact_m', float('nan')):.9f} / {f.get('mean_radius_approx_m', float('nan')):.9f} | {f['steps'] * 0.01:g} |")
    w("")
    w(far_after)
    w("")

    # ---- Sweep -----------------------------------------------------------------------
    w(note("sweep_run", wall_s=fmt(sweep.get("wall_s", float("nan")), 3), summary=sweep_txt))
    w("")
    w(NOTES_SWEEP)
    w(NOTES_OPTIMISED)
    if NOTES_PYTHON_LAWS:
        w(NOTES_PYTHON_LAWS)
        w(NOTES_PYTHON_LAWS_READING)
    w(NOTES_PROPOSALS)
    open(out_md, "w").write("\n".join(md) + "\n")
    return 0


def pace_section(pace, machine):
    """The pacing table (bench/pace_bench.sh results); [] if there are none."""
    if not pace:
        return []
    before, after = note_parts("pace", date=machine["date"], commit=machine["commit"],
                               load=machine["load_at_start"])
    out = before.split("\n") + [""]
    out.append("| scenario | X | sim time [s] | target wall = duration / X [s] | stepping wall [s] | "
               "stepping wall / (duration / X) | unpaced stepping wall [s] | trajectory = unpaced |")
    out.append("|---|---|---|---|---|---|---|---|")
    for r in pace:
        out.append(f"| {r['scenario']} | {r['pace']:g} | {r['duration_s']:g} | {r['target_wall_s']:.3f} | "
                   f"{r['stepping_wall_s']:.3f} | {r['ratio']:.3f} | {r['unpaced_wall_s']:.3f} | "
                   f"{'yes' if r['trajectory_same_as_unpaced'] else 'NO'} |")
    out.append("")
    out += after.split("\n") + [""]
    return out


def exchanges_section(rows, meta):
    """The floor of the direct, star and relay exchanges (bench/floor_exchanges.sh); [] if none."""
    if not rows or meta is None:
        return []
    by = {}  # (N, exchange) -> runs
    for r in rows:
        by.setdefault((r["robots"], r["exchange"]), []).append(r)
    ns = sorted({n for n, _ in by})

    def rate(n, ex):
        ok = [r["steps_per_s"] for r in by.get((n, ex), []) if r.get("ok")]
        return med(ok) if ok else float("nan")

    def cell(n, ex):
        runs = by.get((n, ex), [])
        if runs and not any(r.get("ok") for r in runs):
            return "failed"
        ok = [r["steps_per_s"] for r in runs if r.get("ok")]
        if len(ok) > 1:
            return f"{fmt(rate(n, ex))} ({fmt(min(ok))}-{fmt(max(ok))})"
        return fmt(rate(n, ex))

    def startup(n, ex):
        return fmt(med([r["startup_s"] for r in by.get((n, ex), []) if r.get("ok")]), 2)

    before, after = note_parts("exchanges", date=meta["date"], commit=meta["commit"], nproc=meta["nproc"],
                               load_start=meta["load_at_start"], load_end=meta["load_at_end"])
    out = before.split("\n")
    if meta.get("note"):
        out.append(meta["note"])
    out.append("")
    out.append("| N | direct steps/s | star steps/s | relay steps/s | relay / star | relay / direct | "
               "start-up direct / star / relay [s] | load (1 min) |")
    out.append("|---|---|---|---|---|---|---|---|")
    for n in ns:
        loads = sorted((float(r["load"].split()[0]) for ex in ("direct", "star", "relay")
                        for r in by.get((n, ex), []) if r.get("load")))
        loads = [f"{x:.1f}" for x in loads]
        out.append(f"| {n} | {cell(n, 'direct')} | {cell(n, 'star')} | {cell(n, 'relay')} | "
                   f"{fmt(rate(n, 'relay') / rate(n, 'star'), 2)} | {fmt(rate(n, 'relay') / rate(n, 'direct'), 2)} | "
                   f"{startup(n, 'direct')} / {startup(n, 'star')} / {startup(n, 'relay')} | "
                   f"{loads[0] if loads else ''}-{loads[-1] if loads else ''} |")
    out.append("")
    big = [n for n in ns if n >= 32]
    if big:
        parts = []
        for n in big:
            parts.append(f"N = {n}: relay {cell(n, 'relay')}, star {cell(n, 'star')}, "
                         f"direct {cell(n, 'direct')}")
        out += note("exchanges_large", runs="; ".join(parts),
                    relay_over_direct_32=fmt(rate(32, "relay") / rate(32, "direct"), 2)).split("\n")
        out.append("")
    return out


def large_teams_section(res):
    """Start-up by discovery plan (bench/startup_bench.sh, startup.jsonl) and the
    relay nodes against the star floor (bench/scale_bench.sh, scale.md); [] if neither."""
    startup = lines(os.path.join(res, "startup.jsonl")) if os.path.exists(os.path.join(res, "startup.jsonl")) else []
    scale_md = os.path.join(res, "scale.md")
    if not startup and not os.path.exists(scale_md):
        return []
    notes = NOTES_LARGE_TEAMS.split("{tables}")
    out = [notes[0].rstrip("\n"), ""]
    if startup:
        when = datetime.datetime.fromtimestamp(os.path.getmtime(os.path.join(res, "startup.jsonl")),
                                               datetime.timezone.utc).strftime("%Y-%m-%dT%H:%MZ")
        out.append(f"`bench/startup_bench.sh` (floor, star exchange, each run in a network namespace of its own: "
                   f"the datagram counters are the run's alone), finished {when}:")
        out.append("")
        out.append("| N | discovery | start-up [s] | datagrams received | receive-buffer drops | CPU of the run [s] "
                   "| load (1 min) |")
        out.append("|---|---|---|---|---|---|---|")
        for r in startup:
            ok = r.get("ok")
            out.append(f"| {r['robots']} | {r.get('discovery', '?')} | "
                       f"{fmt(r['startup_s'], 2) if ok else 'failed'} | {r.get('udp_in', 'n/a'):,} | "
                       f"{r.get('udp_rcvbuf_errors', 'n/a'):,} | {fmt(r.get('cpu_s_total', float('nan')), 2)} | "
                       f"{r['load'].split()[0]} |")
        out.append("")
    if os.path.exists(scale_md):
        out.append("`bench/scale_bench.sh`:")
        out.append("")
        out += open(scale_md).read().rstrip("\n").split("\n")
        out.append("")
    if len(notes) > 1:
        out += [notes[1].strip("\n"), ""]
    return out


def _notes_file(name):
    return open(os.path.join(NOTES_DIR, name + ".md")).read()


NOTES_LARGE_TEAMS = _notes_file("large_teams")
NOTES_TARGETS = _notes_file("targets")
NOTES_INTEGRATED_NODES = _notes_file("integrated_nodes")
NOTES_SIM = _notes_file("sim")
NOTES_FAR = _notes_file("far_field")
NOTES_SWEEP = _notes_file("sweep")
NOTES_OPTIMISED = _notes_file("optimised")
_PYTHON_LAWS = os.path.join(NOTES_DIR, "python_laws.md")
NOTES_PYTHON_LAWS = open(_PYTHON_LAWS).read() if os.path.exists(_PYTHON_LAWS) else ""  # bench/python_laws.py
NOTES_PYTHON_LAWS_READING = _notes_file("python_laws_reading")
NOTES_PROPOSALS = _notes_file("proposals")

if __name__ == "__main__":
    sys.exit(main(sys.argv))
