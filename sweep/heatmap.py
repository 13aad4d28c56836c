#!/usr/bin/python3
"""Heat maps of a two-parameter formation_sweep grid.

usage: heatmap.py RESULTS.csv KEY_X KEY_Y OUT.png [METRIC ...]

One panel per metric: the METRICs named (columns of RESULTS.csv, in that
order), or by default time to converge, final radius over alpha, final
radius error relative to the predicted radius r*, closest approach of two
agents; tracking errors when the runs have them; the share of messages
delivered when the runs have a radio; the end state of navigation runs.
Runs that did not converge, diverged or were invalid are grey. An axis whose
values are not all numbers (an enum: schedule.join=paper,continuous) is
drawn with one column or row per value, in the order of the sweep.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors  # noqa: E402
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


END_STATES = ["polygon", "centre_trapped", "other_equilibrium", "not_converged"]


def end_state_grid(rows, kx, ky, xs, ys, fx=number, fy=number):
    """The end-state panel's cells: the index of the end state in END_STATES,
    NaN (grey) for a run that is not ok (diverged, invalid) whatever its row
    says, and for grid points without a run. fx, fy: a value's coordinate."""
    grid = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        if r["status"] == "ok" and r.get("end_state") in END_STATES:
            grid[ys.index(fy(r[ky])), xs.index(fx(r[kx]))] = END_STATES.index(r["end_state"])
    return grid


LABELS = {"converged_since_s": ("time to converge [s]", "viridis"),
          "radius_over_alpha": ("final radius / alpha", "inferno"),
          "relative_radius_error": ("final |r - r*| / r*", "magma"),
          "min_inter_robot_distance_m": ("closest approach [m]", "cividis"),
          "rms_rho_e_m": ("RMS rho_e [m]", "plasma"),
          "delivered_fraction": ("messages delivered [-]", "Blues")}


def axis_values(rows, key):
    """The axis of `key`: (coordinate of a row's value, sorted coordinates,
    tick labels or None). Numbers are their own coordinates; otherwise each
    distinct value is a column, in the order of the rows (the sweep's)."""
    texts = [r[key] for r in rows]
    if all(not math.isnan(number(t)) for t in texts):
        return number, sorted({number(t) for t in texts}), None
    names = list(dict.fromkeys(texts))
    return (lambda t: float(names.index(t))), [float(i) for i in range(len(names))], names


def main(argv):
    if len(argv) < 5:
        print(__doc__, file=sys.stderr)
        return 2
    path, kx, ky, out = argv[1:5]
    chosen = argv[5:]
    rows = list(csv.DictReader(open(path)))
    columns = rows[0].keys() if rows else []
    valid = [c for c in columns if c not in ("run", kx, ky, "status", "error")]
    unknown = [m for m in chosen if m not in valid]
    if unknown:
        print(f"heatmap.py: {', '.join(unknown)}: not a metric of {path} (one of {', '.join(valid)})",
              file=sys.stderr)
        return 2
    fx, xs, x_names = axis_values(rows, kx)
    fy, ys, y_names = axis_values(rows, ky)
    if chosen:
        metrics = [(m,) + LABELS.get(m, (m, "viridis")) for m in chosen if m != "end_state"]
        end_states = "end_state" in chosen
    else:
        metrics = [(m,) + LABELS[m] for m in ("converged_since_s", "radius_over_alpha",
                                               "relative_radius_error", "min_inter_robot_distance_m")]
        if any(r.get("rms_rho_e_m") for r in rows):
            metrics.append(("rms_rho_e_m",) + LABELS["rms_rho_e_m"])
        if any(r.get("delivered_fraction") for r in rows):
            metrics.append(("delivered_fraction",) + LABELS["delivered_fraction"])
        end_states = any(r.get("end_state") for r in rows)
    panels = len(metrics) + (1 if end_states else 0)
    # At most three panels a row.
    ncols = min(panels, 3)
    nrows = (panels + ncols - 1) // ncols
    fig, grid_axes = plt.subplots(nrows, ncols, figsize=(4.8 * ncols, 4.2 * nrows), squeeze=False)
    axes = [list(grid_axes.flat)]
    for ax in axes[0][panels:]:
        ax.set_visible(False)
    dx = (xs[1] - xs[0]) / 2 if len(xs) > 1 else 0.5
    dy = (ys[1] - ys[0]) / 2 if len(ys) > 1 else 0.5
    extent = [xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy]
    def label_axes(ax):
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        if x_names:
            ax.set_xticks(xs, x_names)
        if y_names:
            ax.set_yticks(ys, y_names)

    if end_states:
        kinds = END_STATES
        colours = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a"]
        grid = end_state_grid(rows, kx, ky, xs, ys, fx, fy)
        ax = axes[0][len(metrics)]
        cm = matplotlib.colors.ListedColormap(colours)
        cm.set_bad("#cccccc")
        ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cm,
                  vmin=-0.5, vmax=len(kinds) - 0.5, extent=extent, interpolation="nearest")
        handles = [matplotlib.patches.Patch(color=c, label=k) for k, c in zip(kinds, colours)]
        ax.legend(handles=handles, fontsize=7, loc="upper right")
        label_axes(ax)
        ax.set_title("end state (grey: diverged / invalid)", fontsize=9)
    for ax, (key, label, cmap) in zip(axes[0], metrics):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if r["status"] != "ok":
                continue
            grid[ys.index(fy(r[ky])), xs.index(fx(r[kx]))] = number(r[key])
        masked = np.ma.masked_invalid(grid)
        cm = plt.get_cmap(cmap).copy()
        cm.set_bad("#cccccc")
        im = ax.imshow(masked, origin="lower", aspect="auto", cmap=cm, extent=extent)
        fig.colorbar(im, ax=ax, label=label)
        label_axes(ax)
        ax.set_title(label + " (grey: not converged / diverged)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
