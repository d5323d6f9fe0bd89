"""Independent reference implementation of the simulation in spec/MODEL.md
and of the baseline controllers and scorecard in spec/BASELINES.md.

Plain Python 3 standard library only.  Written from MODEL.md and BASELINES.md
(the numerical contracts), not from the C++ sources, so that it can serve as a
golden check.

    columns, mse = simulate(config_dict, weights=None, torques=None)
    result = run(config_dict, weights=None, torques=None)
        # {"samples": columns, "mse": ..., "metrics": {...}, "outcome": ...}

`config_dict` is a partial configuration; it is deep-merged over DEFAULTS.
`controller.kind` picks the law: "cdnc" (17 weights), "kanayama" (5 gains) or
"ramsete" (4 gains).  At most one of `weights` (closed loop) or `torques`
(list of [tau_right, tau_left] pairs, open loop) may be given; with neither,
a baseline kind runs on its default gains (the cdnc kind needs one of them).
"""

import copy
import math

DEFAULTS = {
    "robot": {
        "wheel_radius": 0.075,
        "track_width": 0.39,
        "mass": 10.0,
        "inertia": 0.34,
        "max_wheel_speed": 13.33,
    },
    "sample_time": 0.4,
    "substeps": 10,
    "trajectory": {
        "kind": "paper",
        "duration": 120.0,
        "radius": 1.0,
        "amplitude": 1.0,
        "period": 60.0,
    },
    "initial_pose": {"x": 0.2, "y": 0.0, "theta": 0.0},
    "disturbance": {"amplitude": 0.01, "frequency": 2.0},
    "controller": {"kind": "cdnc", "torque_limit": 3.0},
    "scorecard": {"settle_time": 10.0},
}

# BASELINES.md: parameter count and default gains of each kind
PARAMETER_COUNT = {"cdnc": 17, "kanayama": 5, "ramsete": 4}
DEFAULT_GAINS = {
    "kanayama": [1.0, 4.0, 2.0, 2.5, 2.5],   # k_x k_y k_theta k_v k_omega
    "ramsete": [2.0, 0.7, 2.5, 2.5],          # b zeta k_v k_omega
}

# the default search box of each kind (MODEL.md for cdnc, BASELINES.md for the others)
BOXES = {
    "cdnc": ([-3.0] * 15 + [0.0, 0.0], [3.0] * 15 + [0.99, 0.99]),
    "kanayama": ([0.0, 0.0, 0.0, 0.0, 0.0], [10.0, 20.0, 10.0, 5.0, 5.0]),
    "ramsete": ([0.0, 0.0, 0.0, 0.0], [10.0, 1.0, 5.0, 5.0]),
}

METRIC_KEYS = ["mse", "rms_position", "max_position", "rms_heading",
               "iae_position", "effort", "saturated", "wheel_limited"]

SETTLE_TOL = 1e-9   # BASELINES.md: k*Ts >= settle_time - 1e-9
WHEEL_TOL = 1e-9    # BASELINES.md: |omega_wheel| >= max_wheel_speed - 1e-9

COLUMNS = [
    "t", "x", "y", "theta", "v", "omega", "wheel_right", "wheel_left",
    "tau_right", "tau_left", "x_ref", "y_ref", "theta_ref", "e_x", "e_y",
    "e_theta", "cost",
]

TWO_PI = 2.0 * math.pi


def deep_merge(base, override):
    out = copy.deepcopy(base)
    for key, value in (override or {}).items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def wrap(a):
    """Wrap an angle into (-pi, pi]."""
    a = math.fmod(a, TWO_PI)          # (-2pi, 2pi)
    if a > math.pi:
        a -= TWO_PI
    elif a <= -math.pi:
        a += TWO_PI
    return a


def round_half_away(x):
    return int(math.floor(x + 0.5)) if x >= 0 else -int(math.floor(-x + 0.5))


def path_point(traj, t):
    kind = traj["kind"]
    if kind == "paper":
        return (1.5 * math.cos(math.pi * t / 60.0) - math.cos(5.0 * math.pi * t / 60.0),
                1.5 * math.sin(math.pi * t / 60.0) - math.sin(4.0 * math.pi * t / 60.0))
    if kind == "circle":
        R, P = float(traj["radius"]), float(traj["period"])
        a = TWO_PI * t / P
        return (R * math.cos(a), R * math.sin(a))
    if kind == "figure_eight":
        A, P = float(traj["amplitude"]), float(traj["period"])
        a = TWO_PI * t / P
        return (A * math.sin(a), A * math.sin(a) * math.cos(a))
    raise ValueError("unknown trajectory kind %r" % kind)


def reference(cfg, n):
    """Reference for k = 0 .. n-1: x_r, y_r, theta_r (unwrapped), v_r, omega_r,
    and the reference wheel speeds."""
    ts = float(cfg["sample_time"])
    r = float(cfg["robot"]["wheel_radius"])
    L = float(cfg["robot"]["track_width"])
    traj = cfg["trajectory"]
    if traj["kind"] == "waypoints":  # PATHS.md's reference, from its own model (SciPy's splines)
        import waypoints_model
        own = {k: v for k, v in traj.items() if k not in ("radius", "amplitude", "period")}
        cols = waypoints_model.reference(own, n, ts, cfg["robot"])
        return [{"x": cols["x_ref"][k], "y": cols["y_ref"][k], "theta": cols["theta_ref"][k],
                 "v": cols["v_ref"][k], "omega": cols["omega_ref"][k],
                 "wrr": cols["wheel_right_ref"][k], "wrl": cols["wheel_left_ref"][k]} for k in range(n)]
    # theta_r(k) needs p_{k+1}; omega_r(n-1) needs theta_r(n) -> points 0..n+1
    pts = [path_point(traj, k * ts) for k in range(n + 2)]
    th = []
    for k in range(n + 1):
        dx = pts[k + 1][0] - pts[k][0]
        dy = pts[k + 1][1] - pts[k][1]
        raw = math.atan2(dy, dx)
        if k == 0:
            th.append(raw)
        else:
            prev = th[-1]
            th.append(prev + wrap(raw - prev))  # each step within (-pi, pi]
    ref = []
    for k in range(n):
        dx = pts[k + 1][0] - pts[k][0]
        dy = pts[k + 1][1] - pts[k][1]
        vr = math.hypot(dx, dy) / ts
        wr = (th[k + 1] - th[k]) / ts
        ref.append({
            "x": pts[k][0], "y": pts[k][1], "theta": th[k], "v": vr, "omega": wr,
            "wrr": (vr + wr * L / 2.0) / r,
            "wrl": (vr - wr * L / 2.0) / r,
        })
    return ref


class Plant(object):
    def __init__(self, cfg):
        rb = cfg["robot"]
        self.r = float(rb["wheel_radius"])
        self.L = float(rb["track_width"])
        self.m = float(rb["mass"])
        self.I = float(rb["inertia"])
        self.wmax = float(rb["max_wheel_speed"])
        self.A = float(cfg["disturbance"]["amplitude"])
        self.f = float(cfg["disturbance"]["frequency"])
        self.ts = float(cfg["sample_time"])
        self.sub = int(cfg["substeps"])

    def deriv(self, t, s, tr, tl):
        x, y, th, v, w = s
        d = self.A * math.sin(self.f * t)
        return (
            (v + d) * math.cos(th),
            (v + d) * math.sin(th),
            w + d,
            (tr + tl) / (self.m * self.r),
            self.L * (tr - tl) / (2.0 * self.r * self.I),
        )

    def wheels(self, v, w):
        return ((v + w * self.L / 2.0) / self.r, (v - w * self.L / 2.0) / self.r)

    def clamp(self, s):
        x, y, th, v, w = s
        wr, wl = self.wheels(v, w)
        wr = min(max(wr, -self.wmax), self.wmax)
        wl = min(max(wl, -self.wmax), self.wmax)
        v = self.r * (wr + wl) / 2.0
        w = self.r * (wr - wl) / self.L
        return (x, y, th, v, w)

    def step(self, s, t0, tr, tl):
        """Advance one sample [t0, t0+Ts) with torques held."""
        h = self.ts / self.sub
        for j in range(self.sub):
            t = t0 + j * h
            k1 = self.deriv(t, s, tr, tl)
            s2 = tuple(a + 0.5 * h * b for a, b in zip(s, k1))
            k2 = self.deriv(t + 0.5 * h, s2, tr, tl)
            s3 = tuple(a + 0.5 * h * b for a, b in zip(s, k2))
            k3 = self.deriv(t + 0.5 * h, s3, tr, tl)
            s4 = tuple(a + h * b for a, b in zip(s, k3))
            k4 = self.deriv(t + h, s4, tr, tl)
            s = tuple(a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))
            s = self.clamp(s)
        return s


def sinc(x):
    """sin(x)/x with sinc(0) = 1 (BASELINES.md)."""
    return 1.0 if x == 0.0 else math.sin(x) / x


def dynamic_inversion(rb, vc, wc, v, w, kv, kw):
    """BASELINES.md: velocity command -> torques (before the clamp)."""
    m, I = float(rb["mass"]), float(rb["inertia"])
    r, L = float(rb["wheel_radius"]), float(rb["track_width"])
    a = kv * (vc - v)
    al = kw * (wc - w)
    tr = (m * r * a + 2.0 * r * I * al / L) / 2.0
    tl = (m * r * a - 2.0 * r * I * al / L) / 2.0
    return tr, tl


def kanayama(gains, ex, ey, eth, vr, wr):
    kx, ky, kth = gains[0], gains[1], gains[2]
    vc = vr * math.cos(eth) + kx * ex
    wc = wr + vr * (ky * ey + kth * math.sin(eth))
    return vc, wc


def ramsete(gains, ex, ey, eth, vr, wr):
    b, zeta = gains[0], gains[1]
    k = 2.0 * zeta * math.sqrt(wr * wr + b * vr * vr)
    vc = vr * math.cos(eth) + k * ex
    wc = wr + k * eth + b * vr * sinc(eth) * ey
    return vc, wc


def scorecard(cfg, cols, requested=None):
    """BASELINES.md scorecard over the samples taken.  `requested` holds the
    (tau_right, tau_left) pairs before the clamp, one a sample.  Without it
    (a run document from elsewhere, e.g. an online tune), a sample counts as
    saturated when an applied torque sits on the limit: a request beyond the
    limit is clamped onto it, and a request of exactly the limit is the only
    (measure-zero) way to land there without one."""
    ts = float(cfg["sample_time"])
    settle = float(cfg["scorecard"]["settle_time"])
    lim = float(cfg["controller"]["torque_limit"])
    wmax = float(cfg["robot"]["max_wheel_speed"])
    n = len(cols["t"])
    if n == 0:
        return dict((k, None) for k in METRIC_KEYS)
    ep = [math.sqrt((cols["x_ref"][k] - cols["x"][k]) ** 2
                    + (cols["y_ref"][k] - cols["y"][k]) ** 2) for k in range(n)]
    settled = [k for k in range(n) if k * ts >= settle - SETTLE_TOL]
    out = {"mse": sum(cols["cost"]) / n}
    if settled:
        out["rms_position"] = math.sqrt(sum(ep[k] ** 2 for k in settled) / len(settled))
        out["max_position"] = max(ep[k] for k in settled)
        out["rms_heading"] = math.sqrt(sum(cols["e_theta"][k] ** 2 for k in settled)
                                       / len(settled))
    else:
        out["rms_position"] = out["max_position"] = out["rms_heading"] = None
    out["iae_position"] = sum(e * ts for e in ep)
    out["effort"] = sum(cols["tau_right"][k] ** 2 + cols["tau_left"][k] ** 2
                        for k in range(n)) / n
    if requested is not None:
        sat = [abs(a) > lim or abs(b) > lim for (a, b) in requested]
    else:
        sat = [abs(a) >= lim or abs(b) >= lim
               for (a, b) in zip(cols["tau_right"], cols["tau_left"])]
    out["saturated"] = sum(1 for q in sat if q) / float(n)
    out["wheel_limited"] = sum(
        1 for k in range(n)
        if abs(cols["wheel_right"][k]) >= wmax - WHEEL_TOL
        or abs(cols["wheel_left"][k]) >= wmax - WHEEL_TOL) / float(n)
    return out


def run(config_dict=None, weights=None, torques=None):
    """Full run: {"samples", "mse", "metrics", "outcome"}."""
    return run_with_requests(config_dict, weights, torques)[0]


def run_with_requests(config_dict=None, weights=None, torques=None):
    """run(), and the (tau_right, tau_left) pairs asked for before the clamp."""
    cfg = deep_merge(DEFAULTS, config_dict or {})
    kind = cfg["controller"]["kind"]
    if kind not in PARAMETER_COUNT:
        raise ValueError("unknown controller.kind %r" % kind)
    if weights is not None and torques is not None:
        raise ValueError("give at most one of weights or torques")
    if weights is None and torques is None:
        if kind == "cdnc":
            raise ValueError("the cdnc kind needs weights or torques")
        weights = DEFAULT_GAINS[kind]
    ts = float(cfg["sample_time"])
    given = (config_dict or {}).get("trajectory", {})
    if cfg["trajectory"]["kind"] == "waypoints" and "duration" not in given:
        import waypoints_model  # PATHS.md: the default duration is the last knot
        cfg["trajectory"]["duration"] = waypoints_model.knots(given)[-1]
    n = round_half_away(float(cfg["trajectory"]["duration"]) / ts)
    if torques is not None:
        if len(torques) > n:
            raise ValueError("more torque pairs than samples")
        n_run = len(torques)
    else:
        if len(weights) != PARAMETER_COUNT[kind]:
            raise ValueError("need %d weights for %s" % (PARAMETER_COUNT[kind], kind))
        n_run = n
    ref = reference(cfg, n)
    plant = Plant(cfg)
    lim = float(cfg["controller"]["torque_limit"])
    ip = cfg["initial_pose"]
    s = (float(ip["x"]), float(ip["y"]), float(ip["theta"]), 0.0, 0.0)

    if weights is not None:
        gains = [float(w) for w in weights]
        if kind == "cdnc":
            (v11, v12, v13, v24, v25, v26, v37, v38, v39,
             w11, w12, w13, w21, w22, w23, M1, M2) = gains

    cols = dict((c, []) for c in COLUMNS)
    requested = []
    ex_p = ey_p = eth_p = 0.0
    tr_p = tl_p = 0.0
    total = 0.0
    outcome = "completed"
    for k in range(n_run):
        t = k * ts
        x, y, th, v, w = s
        if not all(math.isfinite(q) for q in s):
            outcome = "diverged"
            break
        rf = ref[k]
        dx, dy = rf["x"] - x, rf["y"] - y
        c, sn = math.cos(th), math.sin(th)
        ex = dx * c + dy * sn
        ey = dy * c - dx * sn
        eth = wrap(rf["theta"] - th)
        wR, wL = plant.wheels(v, w)
        cost = (ex * ex + ey * ey + eth * eth
                + (rf["wrr"] - wR) ** 2 + (rf["wrl"] - wL) ** 2)
        if torques is not None:
            tr, tl = float(torques[k][0]), float(torques[k][1])
        elif kind == "cdnc":
            nx = ex * v11 + (ex + ex_p) * v12 + (ex - ex_p) * v13
            ny = ey * v24 + (ey + ey_p) * v25 + (ey - ey_p) * v26
            nt = eth * v37 + (eth + eth_p) * v38 + (eth - eth_p) * v39
            ox, oy, ot = math.tanh(nx / 2.0), math.tanh(ny / 2.0), math.tanh(nt / 2.0)
            net1 = ox * w11 + oy * w12 + ot * w13
            net2 = ox * w21 + oy * w22 + ot * w23
            tr = net1 + M1 * tr_p
            tl = net2 + M2 * tl_p
        else:
            law = kanayama if kind == "kanayama" else ramsete
            vc, wc = law(gains, ex, ey, eth, rf["v"], rf["omega"])
            tr, tl = dynamic_inversion(cfg["robot"], vc, wc, v, w, gains[-2], gains[-1])
        requested.append((tr, tl))
        tr = min(max(tr, -lim), lim)
        tl = min(max(tl, -lim), lim)
        row = {
            "t": t, "x": x, "y": y, "theta": th, "v": v, "omega": w,
            "wheel_right": wR, "wheel_left": wL, "tau_right": tr, "tau_left": tl,
            "x_ref": rf["x"], "y_ref": rf["y"], "theta_ref": rf["theta"],
            "e_x": ex, "e_y": ey, "e_theta": eth, "cost": cost,
        }
        for cname in COLUMNS:
            cols[cname].append(row[cname])
        total += cost
        ex_p, ey_p, eth_p, tr_p, tl_p = ex, ey, eth, tr, tl
        s = plant.step(s, t, tr, tl)
    m = len(cols["t"])
    mse = total / m if m else float("nan")
    return ({"samples": cols, "mse": mse, "metrics": scorecard(cfg, cols, requested),
             "outcome": outcome}, requested)


def simulate(config_dict=None, weights=None, torques=None):
    """MODEL.md run: (columns, mse).  Kept for check_simulate.py."""
    if (weights is None) == (torques is None) and \
            (config_dict or {}).get("controller", {}).get("kind", "cdnc") == "cdnc":
        raise ValueError("give exactly one of weights or torques")
    out = run(config_dict, weights=weights, torques=torques)
    return out["samples"], out["mse"]


if __name__ == "__main__":
    import json
    import sys
    req = json.load(sys.stdin)
    w = req.pop("weights", None)
    tq = req.pop("torques", None)
    json.dump(run(req, weights=w, torques=tq), sys.stdout)
