"""Independent model of spec/PATHS.md: `trajectory.kind: "waypoints"`.

Written from PATHS.md and MODEL.md's reference section alone, not from the C++,
so that it can serve as a golden check.  Uses NumPy and SciPy from Debian
(/usr/bin/python3): the splines are SciPy's CubicSpline with bc_type
"natural" or "periodic", as the page allows.

    knots(traj)                      -> [t_0, ..., t_m]
    Path(traj).position(t)           -> (x, y)
    reference(traj, n, ts, robot)    -> columns t, x_ref ... wheel_left_ref
    warnings(columns, robot, ts)     -> [{"field", "message"}, ...]
    validate(traj)                   -> None, or raises Invalid(field, message)

`traj` is a dict: points, and optional times, speed, interpolation, closed,
duration (PATHS.md's field table and defaults).
"""

import bisect
import math

import numpy as np
from scipy.interpolate import CubicSpline

DEFAULT_SPEED = 0.2          # m/s
MAX_POINTS = 10000
MAX_COORD = 1e6              # m
MIN_GAP = 1e-9               # m
MAX_TIME = 1e6               # s
MAX_SPEED = 1000.0           # m/s
ZERO_STEP = 1e-12            # m: a shorter step keeps the previous heading


class Invalid(ValueError):
    def __init__(self, field, message):
        super().__init__(message)
        self.field = field


def _closed(traj):
    return bool(traj.get("closed", False))


def validate(traj):
    """Raise Invalid(field, ...) for the first field outside PATHS.md's rules."""
    pts = traj.get("points")
    closed = _closed(traj)
    lo = 3 if closed else 2
    if not isinstance(pts, list) or not (lo <= len(pts) <= MAX_POINTS):
        raise Invalid("trajectory.points", "need %d .. %d points" % (lo, MAX_POINTS))
    for i, p in enumerate(pts):
        f = "trajectory.points[%d]" % i
        if len(p) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                  and abs(v) <= MAX_COORD for v in p):
            raise Invalid(f, "bad point")
        if i > 0 and math.dist(p, pts[i - 1]) < MIN_GAP:
            raise Invalid(f, "too close to the point before")
    if closed and math.dist(pts[-1], pts[0]) < MIN_GAP:
        raise Invalid("trajectory.points[%d]" % (len(pts) - 1), "too close to the first point")
    speed = traj.get("speed", DEFAULT_SPEED)
    if not (math.isfinite(speed) and 0 < speed <= MAX_SPEED):
        raise Invalid("trajectory.speed", "speed out of (0, 1000]")
    if traj.get("interpolation", "cubic") not in ("cubic", "linear"):
        raise Invalid("trajectory.interpolation", "cubic or linear")
    times = traj.get("times")
    if times is not None:
        want = len(pts) + (1 if closed else 0)
        if len(times) != want:
            raise Invalid("trajectory.times", "need %d times" % want)
        for i, t in enumerate(times):
            f = "trajectory.times[%d]" % i
            if not (isinstance(t, (int, float)) and math.isfinite(t)):
                raise Invalid(f, "not finite")
            if i == 0 and t != 0:
                raise Invalid(f, "times[0] must be 0")
            if i > 0 and not t > times[i - 1]:
                raise Invalid(f, "not increasing")
            if t > MAX_TIME:
                raise Invalid(f, "above 1e6")


def knots(traj):
    """t_0 .. t_m: the given times, or chord length over speed (PATHS.md)."""
    if traj.get("times") is not None:
        return [float(t) for t in traj["times"]]
    pts = traj["points"]
    seq = list(pts) + ([pts[0]] if _closed(traj) else [])
    speed = float(traj.get("speed", DEFAULT_SPEED))
    t = [0.0]
    for i in range(1, len(seq)):
        t.append(t[-1] + math.dist(seq[i], seq[i - 1]) / speed)
    return t


class Path(object):
    """x_r(t), y_r(t) of PATHS.md's "Interpolation" and "Past the end"."""

    def __init__(self, traj):
        validate(traj)
        pts = traj["points"]
        self.closed = _closed(traj)
        self.t = knots(traj)
        seq = list(pts) + ([pts[0]] if self.closed else [])
        self.X = [float(p[0]) for p in seq]
        self.Y = [float(p[1]) for p in seq]
        self.linear = traj.get("interpolation", "cubic") == "linear"
        if not self.linear:
            bc = "periodic" if self.closed else "natural"
            tk = np.array(self.t)
            self.sx = CubicSpline(tk, np.array(self.X), bc_type=bc)
            self.sy = CubicSpline(tk, np.array(self.Y), bc_type=bc)

    @property
    def end(self):
        return self.t[-1]

    def _interp(self, t):
        if self.linear:
            # the segment that starts at or before t (the last knot: the last segment)
            i = min(max(bisect.bisect_right(self.t, t) - 1, 0), len(self.t) - 2)
            t0, t1 = self.t[i], self.t[i + 1]
            f = (t - t0) / (t1 - t0)
            return (self.X[i] + f * (self.X[i + 1] - self.X[i]),
                    self.Y[i] + f * (self.Y[i + 1] - self.Y[i]))
        return (float(self.sx(t)), float(self.sy(t)))

    def position(self, t):
        if self.closed:
            return self._interp(math.fmod(t, self.end))
        if t > self.end:
            return (self.X[-1], self.Y[-1])   # rests at the last point
        return self._interp(t)


def reference(traj, n, ts, robot):
    """MODEL.md's finite differences over p_k = path(k*ts), k = 0 .. n+1, with
    PATHS.md's zero-step heading rule; columns for k = 0 .. n-1."""
    path = Path(traj)
    r = float(robot.get("wheel_radius", 0.075))
    L = float(robot.get("track_width", 0.39))
    pts = [path.position(k * ts) for k in range(n + 2)]
    steps = [(pts[k + 1][0] - pts[k][0], pts[k + 1][1] - pts[k][1]) for k in range(n + 1)]
    moving = [math.hypot(dx, dy) > ZERO_STEP for dx, dy in steps]
    th = []
    for k, (dx, dy) in enumerate(steps):
        if not moving[k]:
            if k > 0:
                th.append(th[-1])
            else:   # at rest at the start: the first non-zero step's heading
                j = next((j for j in range(len(steps)) if moving[j]), None)
                th.append(math.atan2(steps[j][1], steps[j][0]) if j is not None else 0.0)
            continue
        raw = math.atan2(dy, dx)
        if k == 0:
            th.append(raw)
        else:
            d = raw - th[-1]
            d -= 2 * math.pi * math.floor((d + math.pi) / (2 * math.pi))   # into [-pi, pi)
            th.append(th[-1] + d)
    cols = {c: [] for c in ("t", "x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref",
                            "wheel_right_ref", "wheel_left_ref")}
    for k in range(n):
        v = math.hypot(*steps[k]) / ts
        w = (th[k + 1] - th[k]) / ts
        cols["t"].append(k * ts)
        cols["x_ref"].append(pts[k][0])
        cols["y_ref"].append(pts[k][1])
        cols["theta_ref"].append(th[k])
        cols["v_ref"].append(v)
        cols["omega_ref"].append(w)
        cols["wheel_right_ref"].append((v + w * L / 2) / r)
        cols["wheel_left_ref"].append((v - w * L / 2) / r)
    return cols


def samples_for(traj, ts, horizon=0):
    """N = round(duration / Ts) (duration defaults to the last knot), plus a horizon."""
    duration = traj.get("duration", knots(traj)[-1])
    return int(math.floor(duration / ts + 0.5)) + horizon


def warnings(cols, robot, ts, n):
    """PATHS.md's two feasibility warnings over the run's n samples, as (kind, largest value)."""
    limit = float(robot.get("max_wheel_speed", 13.33))
    out = []
    wheels = [abs(v) for v in cols["wheel_right_ref"][:n] + cols["wheel_left_ref"][:n]]
    if wheels and max(wheels) > limit:
        out.append(("wheel", max(wheels)))
    turns = [abs(w) * ts for w in cols["omega_ref"][:n]]
    if turns and max(turns) > math.pi / 2:
        out.append(("turn", max(turns)))
    return out
