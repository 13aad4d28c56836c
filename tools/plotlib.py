"""Helpers for tools/plot_run.py: reading a run directory and drawing.

Only the Python standard library, numpy and matplotlib (Debian's
python3-numpy / python3-matplotlib 3.6) are used. PyYAML is used when it is
installed, and is optional.

The run-directory contract is described in docs/plots.md.
"""

import csv
import io
import json
import math
import os
import re
import tempfile

import numpy as np

TRAJECTORY_COLUMNS = (
    "time_s", "robot_id", "nav_x_m", "nav_y_m", "nav_vx_mps", "nav_vy_mps",
    "centre_x_m", "centre_y_m", "zone_phase", "x_m", "y_m", "theta_rad", "v_mps",
    "omega_radps", "ref_x_m", "ref_y_m", "ref_theta_rad", "mode", "rho_e_m",
    "phi_e_rad", "theta_e_rad", "tau_left_Nm", "tau_right_Nm",
)
EVENTS_COLUMNS = ("time_s", "robot_id", "event", "detail")
OBSTACLES_COLUMNS = ("id", "shape", "centre_x_m", "centre_y_m", "half_x_m",
                     "half_y_m", "radius_m", "influence_m")
KINDS = ("navigation", "tracking", "integrated")
DEFAULT_V_LIMIT_MPS = 4.5        # paper Section IV.B saturation limits
DEFAULT_OMEGA_LIMIT_RADPS = 4.5


class RunError(Exception):
    """An expected problem with the run directory: reported without a traceback."""


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

def _read_text(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            return f.read()
    except UnicodeDecodeError as e:
        raise RunError(f"{path}: not a UTF-8 text file ({e.reason})") from None
    except OSError as e:
        raise RunError(f"cannot read {path}: {e.strerror}") from None


def _loadtxt_message(msg, columns):
    """numpy.loadtxt's error message in terms of the file's lines and columns."""
    m = re.match(r"could not convert string (.*) to float64 at row (\d+), column (\d+)", msg)
    if m:  # row counted from 0 in the body, column from 1
        col = int(m.group(3))
        name = columns[col - 1] if 0 < col <= len(columns) else f"column {col}"
        return f"line {int(m.group(2)) + 2}: {name} is not a number: {m.group(1)}"
    m = re.match(r"the number of columns changed from (\d+) to (\d+) at row (\d+)", msg)
    if m:  # row counted from 1 in the body
        return (f"line {int(m.group(3)) + 1} has {m.group(2)} fields, "
                f"the rows before it have {m.group(1)}")
    return msg


def read_trajectory(path):
    """Returns {column name: float array} for trajectory.csv (empty fields -> NaN)."""
    text = _read_text(path)
    header, _, body = text.partition("\n")
    columns = [c.strip() for c in header.strip().split(",")]
    if not header.strip():
        raise RunError(f"{path}: empty file (no header line)")
    missing = [c for c in TRAJECTORY_COLUMNS if c not in columns]
    if missing:
        what = f"missing column(s) {', '.join(missing)}" if len(missing) <= 4 else \
            f"got {header.strip()[:120]!r}"
        raise RunError(f"{path}: malformed header ({what}); "
                       f"expected: {','.join(TRAJECTORY_COLUMNS)}")
    if len(set(columns)) != len(columns):
        raise RunError(f"{path}: malformed header, duplicate column names")
    body = body.replace("\r", "").strip("\n")
    if not body.strip():
        raise RunError(f"{path}: no data rows")
    # numpy's (C) loadtxt does not accept empty fields: fill them with "nan"
    # (str.replace is ~10x faster than a regular expression here).
    body = body.replace(",,", ",nan,").replace(",,", ",nan,").replace(",\n", ",nan\n")
    if body.endswith(","):
        body += "nan"
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", dtype=np.float64, ndmin=2)
    except ValueError as e:
        raise RunError(f"{path}: malformed data: {_loadtxt_message(str(e), columns)}") from None
    if data.shape[1] != len(columns):
        raise RunError(f"{path}: malformed data: rows have {data.shape[1]} fields, "
                       f"the header has {len(columns)}")
    out = {name: data[:, i] for i, name in enumerate(columns)}
    for name in ("time_s", "robot_id"):
        if not np.all(np.isfinite(out[name])):
            bad = int(np.argmax(~np.isfinite(out[name]))) + 2
            raise RunError(f"{path}: malformed data: empty or non-finite {name} at line {bad}")
    if np.any(out["robot_id"] != np.round(out["robot_id"])):
        raise RunError(f"{path}: malformed data: robot_id is not an integer")
    if np.any(np.diff(out["time_s"]) < 0):
        bad = int(np.argmax(np.diff(out["time_s"]) < 0)) + 3
        raise RunError(f"{path}: malformed data: time_s decreases at line {bad} "
                       f"(rows must be grouped by ascending time)")
    return out


def _csv_rows(path, expected_header):
    text = _read_text(path)
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if r and any(field.strip() for field in r)]
    if not rows:
        raise RunError(f"{path}: empty file (no header line)")
    header = tuple(c.strip() for c in rows[0])
    if header[:len(expected_header)] != expected_header:
        raise RunError(f"{path}: malformed header {','.join(header)!r}; "
                       f"expected {','.join(expected_header)!r}")
    return header, rows[1:]


def _number(path, line, name, text, allow_empty=False):
    text = text.strip()
    if text == "" and allow_empty:
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise RunError(f"{path}: line {line}: {name} is not a number: {text!r}") from None


def read_events(path):
    """Returns a list of dicts {time_s, robot_id, event, detail}; [] if the file is absent."""
    if not os.path.exists(path):
        return []
    _, rows = _csv_rows(path, EVENTS_COLUMNS)
    events = []
    for i, r in enumerate(rows, start=2):
        if len(r) < 3:
            raise RunError(f"{path}: line {i}: expected time_s,robot_id,event,detail")
        events.append({
            "time_s": _number(path, i, "time_s", r[0]),
            "robot_id": int(_number(path, i, "robot_id", r[1])),
            "event": r[2].strip(),
            # A detail that contains commas was split by the csv reader: rejoin it.
            "detail": ",".join(r[3:]).strip(),
        })
    return events


def read_obstacles_csv(path):
    _, rows = _csv_rows(path, OBSTACLES_COLUMNS)
    obstacles = []
    for i, r in enumerate(rows, start=2):
        if len(r) < len(OBSTACLES_COLUMNS):
            raise RunError(f"{path}: line {i}: expected {len(OBSTACLES_COLUMNS)} fields, got {len(r)}")
        shape = r[1].strip()
        if shape not in ("rectangle", "circle"):
            raise RunError(f"{path}: line {i}: shape must be rectangle or circle, got {shape!r}")
        rect = shape == "rectangle"
        ob = {
            "id": r[0].strip(),
            "shape": shape,
            "cx": _number(path, i, "centre_x_m", r[2]),
            "cy": _number(path, i, "centre_y_m", r[3]),
            "hx": _number(path, i, "half_x_m", r[4], allow_empty=not rect),
            "hy": _number(path, i, "half_y_m", r[5], allow_empty=not rect),
            "radius": _number(path, i, "radius_m", r[6], allow_empty=rect),
            "influence": _number(path, i, "influence_m", r[7], allow_empty=True),
        }
        if rect and not (ob["hx"] > 0 and ob["hy"] > 0):
            raise RunError(f"{path}: line {i}: rectangle needs positive half_x_m, half_y_m")
        if not rect and not ob["radius"] > 0:
            raise RunError(f"{path}: line {i}: circle needs a positive radius_m")
        if not math.isfinite(ob["influence"]) or ob["influence"] < 0:
            ob["influence"] = 0.0
        obstacles.append(ob)
    return obstacles


def _pair(value, default):
    if isinstance(value, (list, tuple)) and len(value) == 2:
        return float(value[0]), float(value[1])
    return default


def obstacles_from_scenario(scenario, path="scenario.yaml"):
    """Obstacles from a parsed scenario.yaml (fallback when obstacles.csv is absent)."""
    try:
        return _obstacles_from_scenario(scenario)
    except (TypeError, ValueError, AttributeError) as e:
        raise RunError(f"{path}: malformed obstacles: {e}") from None


def _obstacles_from_scenario(scenario):
    out = []
    for k, o in enumerate(scenario.get("obstacles") or []):
        if not isinstance(o, dict):
            continue
        shape = str(o.get("shape", "rectangle"))
        cx, cy = _pair(o.get("centre_m"), (0.0, 0.0))
        hx, hy = _pair(o.get("half_extent_m"), (1.0, 1.0))  # scenario defaults
        out.append({
            "id": str(o.get("id", k)), "shape": shape, "cx": cx, "cy": cy, "hx": hx, "hy": hy,
            "radius": float(o.get("radius_m", 1.0)), "influence": float(o.get("influence_m", 1.0)),
        })
    return out


def read_scenario(path):
    """Parsed scenario.yaml as a dict ({} if absent). Needs PyYAML for anything
    but the top-level scalar keys `name:` and `kind:`."""
    if not os.path.exists(path):
        return {}
    text = _read_text(path)
    try:
        import yaml  # optional
    except ImportError:
        yaml = None
    if yaml is not None:
        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise RunError(f"{path}: malformed YAML: {e}") from None
        if doc is None:
            return {}
        if not isinstance(doc, dict):
            raise RunError(f"{path}: malformed scenario: the top level is not a mapping")
        return doc
    doc = {}
    for key in ("name", "kind"):
        m = re.search(rf"^{key}:\s*['\"]?([^'\"#\n]*?)['\"]?\s*(#.*)?$", text, re.MULTILINE)
        if m:
            doc[key] = m.group(1).strip()
    return doc


def read_json(path, required=False):
    if not os.path.exists(path):
        if required:
            raise RunError(f"{path}: missing")
        return {}
    text = _read_text(path)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise RunError(f"{path}: malformed JSON: {e}") from None
    if not isinstance(doc, dict):
        raise RunError(f"{path}: malformed: the top level is not a JSON object")
    return doc


def get_number(doc, *keys):
    """doc[k0][k1]... as a finite float, or None."""
    for k in keys:
        if not isinstance(doc, dict) or k not in doc:
            return None
        doc = doc[k]
    if isinstance(doc, bool) or not isinstance(doc, (int, float)):
        return None
    return float(doc) if math.isfinite(doc) else None


# ---------------------------------------------------------------------------
# The run, reshaped for plotting
# ---------------------------------------------------------------------------

class Run:
    """All of a run directory that the plots use.

    Per-sample, per-robot quantities are (n_times, n_robots) arrays with NaN
    where a robot has no row (it left, or had not started).
    """

    def __init__(self, run_dir):
        self.dir = run_dir
        if not os.path.isdir(run_dir):
            raise RunError(f"{run_dir}: not a directory")
        traj_path = os.path.join(run_dir, "trajectory.csv")
        if not os.path.isfile(traj_path):
            raise RunError(f"{run_dir} is not a run directory (it has no trajectory.csv)")
        self.status = read_json(os.path.join(run_dir, "status.json"))
        self.metrics = read_json(os.path.join(run_dir, "metrics.json"))
        self.scenario = read_scenario(os.path.join(run_dir, "scenario.yaml"))
        self.events = read_events(os.path.join(run_dir, "events.csv"))
        obs_path = os.path.join(run_dir, "obstacles.csv")
        if os.path.exists(obs_path):
            self.obstacles = read_obstacles_csv(obs_path)
        else:
            self.obstacles = obstacles_from_scenario(self.scenario,
                                                     os.path.join(run_dir, "scenario.yaml"))

        cols = read_trajectory(traj_path)
        self.times, t_index = np.unique(cols["time_s"], return_inverse=True)
        ids, r_index = np.unique(cols["robot_id"].astype(np.int64), return_inverse=True)
        self.robot_ids = [int(i) for i in ids]
        shape = (len(self.times), len(self.robot_ids))
        flat = t_index * shape[1] + r_index
        if len(np.unique(flat)) != len(flat):
            raise RunError(f"{traj_path}: malformed data: a robot has two rows for one time")
        self.present = np.zeros(shape, dtype=bool)
        self.present.flat[flat] = True
        self.grid = {}
        for name, values in cols.items():
            if name in ("time_s", "robot_id"):
                continue
            a = np.full(shape, np.nan)
            a.flat[flat] = values
            self.grid[name] = a
        self.n_active = self.present.sum(axis=1)
        self.has_robot = bool(np.any(np.isfinite(cols["x_m"])))

        name = self.scenario.get("name") or self.metrics.get("scenario")
        self.name = str(name) if name else os.path.basename(os.path.normpath(run_dir))
        kind = self.scenario.get("kind")
        if kind not in KINDS:
            kind = "integrated" if self.has_robot else "navigation"
        self.kind = kind

        self.alpha_m = get_number(self.metrics, "formation", "alpha_m")
        if self.alpha_m is None:
            self.alpha_m = get_number(self.scenario, "formation", "alpha_m")
        self.predicted_radius_m = get_number(self.metrics, "formation", "predicted_radius_m")
        self.final_n = get_number(self.metrics, "formation", "active_robots")
        if self.final_n is None:
            self.final_n = float(self.n_active[-1])

        # Saturation limits of the robots (scenario `robot:` section; the
        # simulator's defaults are the paper's 4.5 m/s and 4.5 rad/s).
        self.v_limit_mps = get_number(self.scenario, "robot", "max_speed_mps") or DEFAULT_V_LIMIT_MPS
        self.omega_limit_radps = (get_number(self.scenario, "robot", "max_turn_rate_radps")
                                  or DEFAULT_OMEGA_LIMIT_RADPS)
        self.polar_origin = (0.0, 0.0)
        tracking = self.scenario.get("tracking")
        if isinstance(tracking, dict):
            self.polar_origin = _pair(tracking.get("origin_m"), self.polar_origin)

    @property
    def failed(self):
        return self.status.get("status") == "failed"

    def column(self, name):
        return self.grid[name]

    def left_events(self):
        return [e for e in self.events if e["event"] == "robot_left"]

    def colour(self, robot_index):
        return ROBOT_COLOURS[robot_index % len(ROBOT_COLOURS)]

    def predicted_radius_for(self, n):
        """Force-balance radius r*(n) for n agents, derived from the metrics'
        r* for the final team size: k_sk r^3 (r^2 - alpha^2) = k_r q^2 S(n) / 4
        with S(n) = sum_j csc(pi j / n); the gains cancel in the ratio."""
        r_f, a, n_f = self.predicted_radius_m, self.alpha_m, self.final_n
        if r_f is None or a is None or n is None or n < 2:
            return None
        n, n_f = int(n), int(n_f)
        if n == n_f:
            return r_f
        if n_f < 2 or r_f <= a:
            return None
        k = r_f ** 3 * (r_f * r_f - a * a) / _csc_sum(n_f)
        rhs = k * _csc_sum(n)
        g = lambda r: r ** 3 * (r * r - a * a) - rhs  # noqa: E731
        lo, hi = a, max(2.0 * a, 1.0)
        while g(hi) < 0.0:
            hi *= 2.0
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if g(mid) < 0.0:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


def _csc_sum(n):
    return sum(1.0 / math.sin(math.pi * j / n) for j in range(1, n))


ROBOT_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                 "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")


# ---------------------------------------------------------------------------
# Numerics for plotting
# ---------------------------------------------------------------------------

def stride_indices(n, max_points):
    """Indices 0..n-1 thinned to about max_points, always keeping the last."""
    if n <= max_points:
        return np.arange(n)
    step = int(math.ceil(n / max_points))
    idx = np.arange(0, n, step)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def minmax_indices(values, max_points):
    """Indices into `values` (1-D) thinned to at most about max_points by
    keeping the minimum and the maximum of each of max_points/2 bins, so that
    spikes and chattering stay visible; first and last always kept."""
    n = len(values)
    if n <= max_points:
        return np.arange(n)
    bins = max(max_points // 2, 1)
    k = int(math.ceil(n / bins))
    padded = np.empty(bins * k)
    padded[:n] = values
    padded[n:] = values[-1]
    v = padded.reshape(bins, k)
    base = np.arange(bins) * k
    with np.errstate(invalid="ignore"):
        lo = base + np.argmin(v, axis=1)
        hi = base + np.argmax(v, axis=1)
    idx = np.unique(np.concatenate(([0, n - 1], lo, hi)))
    return idx[idx < n]


def valid_rows(column):
    """Row indices where a (n_times,) column is finite."""
    return np.flatnonzero(np.isfinite(column))


def unwrap_nan(a):
    """np.unwrap over the finite entries of a 1-D array (NaNs kept in place)."""
    out = np.full_like(a, np.nan)
    ok = np.isfinite(a)
    if ok.any():
        out[ok] = np.unwrap(a[ok])
    return out


def wrap_angle(a):
    """Angles wrapped into (-pi, pi]."""
    return math.pi - np.mod(math.pi - a, 2 * math.pi)


def break_wraps(t, a):
    """Inserts NaN between consecutive samples of a wrapped angle series that
    jump by more than pi, so that no line is drawn across the +-pi seam."""
    jumps = np.flatnonzero(np.abs(np.diff(a)) > math.pi)
    if not len(jumps):
        return t, a
    return np.insert(t, jumps + 1, np.nan), np.insert(a, jumps + 1, np.nan)


def wrap_first(angle):
    """Shifts an unwrapped series by a multiple of 2*pi so that its first
    finite value lies in (-pi, pi]."""
    ok = np.isfinite(angle)
    if not ok.any():
        return angle
    a0 = angle[int(np.argmax(ok))]
    return angle - 2 * math.pi * math.ceil((a0 - math.pi) / (2 * math.pi))


def run_values(a):
    """The values of a 1-D array in order of appearance, consecutive repeats dropped."""
    a = np.asarray(a)
    if len(a) == 0:
        return []
    keep = np.concatenate(([True], a[1:] != a[:-1]))
    return [int(x) if float(x).is_integer() else float(x) for x in a[keep]]


def step_points(t, y):
    """Exact change points of a piecewise-constant signal for ax.step(where='post')."""
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if len(y) == 0:
        return t, y
    keep = np.concatenate(([True], y[1:] != y[:-1]))
    keep[-1] = True
    return t[keep], y[keep]


# ---------------------------------------------------------------------------
# Geometry
# ---------------------------------------------------------------------------

def influence_outline(ob, points_per_corner=16):
    """Outline (x, y arrays, closed) of the influence zone: the obstacle grown
    by influence_m, i.e. the set of points within influence_m of it (a
    rectangle with rounded corners, or a larger circle)."""
    r = ob["influence"]
    if ob["shape"] == "circle":
        a = np.linspace(0.0, 2 * math.pi, 97)
        R = ob["radius"] + r
        return ob["cx"] + R * np.cos(a), ob["cy"] + R * np.sin(a)
    hx, hy = ob["hx"], ob["hy"]
    xs, ys = [], []
    # corners counter-clockwise starting at the upper right
    for (sx, sy, a0) in ((1, 1, 0.0), (-1, 1, 0.5 * math.pi), (-1, -1, math.pi), (1, -1, 1.5 * math.pi)):
        a = np.linspace(a0, a0 + 0.5 * math.pi, points_per_corner)
        xs.append(ob["cx"] + sx * hx + r * np.cos(a))
        ys.append(ob["cy"] + sy * hy + r * np.sin(a))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return np.append(x, x[0]), np.append(y, y[0])


def obstacle_outline(ob):
    if ob["shape"] == "circle":
        a = np.linspace(0.0, 2 * math.pi, 97)
        return ob["cx"] + ob["radius"] * np.cos(a), ob["cy"] + ob["radius"] * np.sin(a)
    hx, hy = ob["hx"], ob["hy"]
    x = ob["cx"] + np.array([hx, -hx, -hx, hx, hx])
    y = ob["cy"] + np.array([hy, hy, -hy, -hy, hy])
    return x, y


def draw_obstacles(ax, obstacles, label=True):
    """Filled obstacles with their influence zone dashed; returns legend handles."""
    handles = []
    for k, ob in enumerate(obstacles):
        x, y = obstacle_outline(ob)
        h = ax.fill(x, y, facecolor="0.55", edgecolor="0.25", linewidth=1.0, zorder=1,
                    label="obstacle" if (label and k == 0) else None)
        zx, zy = influence_outline(ob)
        z = ax.plot(zx, zy, linestyle="--", color="0.35", linewidth=1.0, zorder=1,
                    label="influence zone" if (label and k == 0) else None)
        ax.annotate(f"obstacle {ob['id']}", (ob["cx"], ob["cy"]), ha="center", va="center",
                    fontsize=8, color="white", zorder=2)
        if k == 0:
            handles = [h[0], z[0]]
    return handles


def polygon_order(xs, ys, cx, cy):
    """Indices of the points sorted by angle about (cx, cy)."""
    return np.argsort(np.arctan2(ys - cy, xs - cx))


def extent(x, y):
    """Larger side of the bounding box of the finite points (1 if there are none)."""
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return 1.0
    return max(float(np.ptp(x[ok])), float(np.ptp(y[ok])), 1e-3)


def equal_aspect(ax, xs, ys, margin=0.08):
    """Equal aspect with limits covering all finite xs/ys plus a margin."""
    xs = np.concatenate([np.ravel(x) for x in xs]) if xs else np.array([])
    ys = np.concatenate([np.ravel(y) for y in ys]) if ys else np.array([])
    ok = np.isfinite(xs) & np.isfinite(ys)
    ax.set_aspect("equal", adjustable="datalim")
    if not ok.any():
        return
    x0, x1 = xs[ok].min(), xs[ok].max()
    y0, y1 = ys[ok].min(), ys[ok].max()
    span = max(x1 - x0, y1 - y0, 1e-3)
    m = margin * span
    ax.set_xlim(x0 - m, x1 + m)
    ax.set_ylim(y0 - m, y1 + m)


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------

def _current_umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def save_atomically(fig, path, dpi):
    """Renders fig to a temporary file next to path, then os.replace()s it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            # zlib level 4: a little faster to encode than PIL's default 6, files ~2% larger
            fig.savefig(f, format="png", dpi=dpi, pil_kwargs={"compress_level": 4})
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
