"""Pass rates and quantiles of `formation_sweep ensemble` runs (runs.csv).

Used by tools/paper_vs_repaired.py --ensemble (the tables of
docs/paper_vs_repaired.md, "Claims over ensembles") and by
sweep/test_ensemble.py. Quantiles are nearest-rank over the runs that
reached the end (status ok), ordered from best to worst, so "p95" is the
value 95 % of those runs are at least as good as and "worst" the worst run;
pass rates count every run, a diverged one failing every claim.
"""

import csv
import math


def read_runs(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def number(text):
    if text in ("", None):
        return math.nan
    return float(text)


# Each claim: (key, title, measure(row) -> float, worse ("high" or "low"),
# passes(row) -> bool or None (no pass criterion), target fraction or None,
# unit, format).
def _f(key):
    return lambda r: number(r[key])


CLAIMS = [
    ("contacts", "no contact (robot pairs and robot-obstacle bodies)", _f("contacts"), "high",
     lambda r: int(r["contacts"]) == 0, 0.95, "contacts begun", "{:.0f}"),
    ("entry", "no obstacle entry (robot centre outside every obstacle)",
     _f("min_robot_clearance_m"), "low", lambda r: number(r["min_robot_clearance_m"]) >= 0.0, 1.0,
     "robot clearance [m]", "{:.2f}"),
    ("separation", "bodies never overlap (smallest gap between two robots' discs >= 0)",
     _f("min_separation_m"), "low", lambda r: number(r["min_separation_m"]) >= 0.0, None,
     "min separation [m]", "{:.2f}"),
    ("clearance", "bodies never touch an obstacle (smallest disc-obstacle gap >= 0)",
     _f("min_body_clearance_m"), "low", lambda r: number(r["min_body_clearance_m"]) >= 0.0, None,
     "min body clearance [m]", "{:.2f}"),
    ("actuator", "a wheel at its torque limit < 1 % of the run", _f("actuator_limit_fraction"),
     "high", lambda r: number(r["actuator_limit_fraction"]) < 0.01, 0.95,
     "time at the limit (max wheel) [% of run]", "pct"),
    ("governor", "the governor at its torque bound (max robot)", _f("governor_bound_fraction"),
     "high", None, None, "time at the governor's bound [% of run]", "pct"),
    ("switches", "<= 10 mode switches (max robot)", _f("max_mode_switches"), "high",
     lambda r: int(r["max_mode_switches"]) <= 10, None, "mode switches (max robot)", "{:.0f}"),
    ("dwell", "switches within the dwell bound run / dwell + 1",
     lambda r: (number(r["max_mode_switches"]) / number(r["switch_bound"])
                if r["switch_bound"] else math.nan), "high",
     lambda r: (int(r["max_mode_switches"]) <= int(r["switch_bound"])
                if r["switch_bound"] else True), None, "switches / bound", "{:.2f}"),
    ("reverse", "time in reverse (max robot)", _f("reverse_fraction"), "high", None, None,
     "time in reverse [% of run]", "pct"),
    ("tv", "torque total variation (max robot, both wheels)", _f("torque_tv_Nm"), "high", None,
     None, "total variation [N m]", "{:.0f}"),
    ("shape", "final shape within 5 % of r* and 10 deg",
     lambda r: max(number(r["final_radius_error"]) / 0.05, number(r["final_gap_error_deg"]) / 10.0),
     "high",
     lambda r: number(r["final_radius_error"]) <= 0.05 and number(r["final_gap_error_deg"]) <= 10.0,
     0.95, "max(radius error / 5 %, gap error / 10 deg)", "{:.2f}"),
]

END_STATES = ["polygon", "centre_trapped", "straggler", "other_equilibrium", "not_converged"]


def quantile(sorted_values, q):
    """Nearest rank: the smallest value with at least q of the values at or before it."""
    if not sorted_values:
        return math.nan
    k = max(1, math.ceil(q * len(sorted_values)))
    return sorted_values[k - 1]


def claim_summary(rows, claim):
    """Pass count, number of runs, median, p95, worst and the worst run's id."""
    key, _, measure, worse, passes, target, _, _ = claim
    ok = [r for r in rows if r["status"] == "ok"]
    measured = [(measure(r), int(r["run"])) for r in ok]
    measured = [(v, run) for v, run in measured if not math.isnan(v)]
    sign = 1.0 if worse == "high" else -1.0
    # Best first; ties by run id so that the worst run named is stable.
    measured.sort(key=lambda x: (sign * x[0], x[1]))
    values = [v for v, _ in measured]
    n_pass = None
    if passes is not None:
        n_pass = sum(1 for r in rows if r["status"] == "ok" and passes(r))
    worst_run = None
    if measured:
        # The worst value; among equal ones the lowest run id.
        worst_value = measured[-1][0]
        worst_run = min(run for v, run in measured if v == worst_value)
    return {
        "key": key,
        "passed": n_pass,
        "runs": len(rows),
        "completed": len(ok),
        "median": quantile(values, 0.5),
        "p95": quantile(values, 0.95),
        "worst": values[-1] if values else math.nan,
        "worst_run": worst_run,
        "target": target,
    }


def end_state_counts(rows):
    counts = {s: 0 for s in END_STATES}
    for r in rows:
        if r["status"] == "ok":
            counts[r["end_state"]] = counts.get(r["end_state"], 0) + 1
    counts["diverged"] = sum(1 for r in rows if r["status"] == "diverged")
    counts["invalid"] = sum(1 for r in rows if r["status"] == "invalid")
    return counts


def fmt_value(x, form):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if form == "pct":
        return f"{100.0 * x:.2f} %"
    return form.format(x)


def pass_cell(s):
    if s["passed"] is None:
        return "—"
    rate = 100.0 * s["passed"] / s["runs"] if s["runs"] else 0.0
    cell = f"{s['passed']} / {s['runs']} ({rate:.1f} %)"
    if s["target"] is not None:
        met = s["passed"] >= s["target"] * s["runs"]
        cell += f"; target >= {100 * s['target']:g} %: {'met' if met else 'NOT met'}"
    return cell


def claim_table(configs, claim, reproduce):
    """Markdown table of one claim over the configurations [(label, rows)];
    reproduce(label, run) is the command that reproduces a run."""
    _, title, _, _, _, _, unit, form = claim
    out = [f"**{title}** ({unit})\n",
           "| configuration | pass rate | median | p95 | worst | worst run |",
           "|---|---|---|---|---|---|"]
    for label, rows in configs:
        s = claim_summary(rows, claim)
        worst = "—" if s["worst_run"] is None else f"run {s['worst_run']}: `{reproduce(label, s['worst_run'])}`"
        out.append(f"| {label} | {pass_cell(s)} | {fmt_value(s['median'], form)} | "
                   f"{fmt_value(s['p95'], form)} | {fmt_value(s['worst'], form)} | {worst} |")
    return "\n".join(out) + "\n"


def end_state_table(configs):
    cols = END_STATES + ["diverged", "invalid"]
    out = ["| configuration | " + " | ".join(c.replace("_", " ") for c in cols) + " |",
           "|---|" + "---|" * len(cols)]
    for label, rows in configs:
        c = end_state_counts(rows)
        out.append(f"| {label} | " + " | ".join(str(c.get(k, 0)) for k in cols) + " |")
    return "\n".join(out) + "\n"
